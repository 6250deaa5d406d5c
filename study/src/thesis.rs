//! The thesis's own numbers beside the study's: Tables 5.1–5.10 and A.1–A.6 of the source,
//! transcribed into `data/thesis_tables.csv` (one value a row, with its table, experiment,
//! output, metric, system, moved axis, target and axis; empty where the thesis prints "-",
//! a settling time that is not defined because the response never leaves the band).

use crate::records::{Experiment, Key, find_row};
use crate::systems::Subject;
use crate::{Actuators, StudyResult};
use flexjoint_runtime::lti::Output;

/// The transcription, compiled in.
pub const TABLES_CSV: &str = include_str!("../data/thesis_tables.csv");

/// A step metric of the thesis's tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Metric {
    Rmse,
    Overshoot,
    SettlingTime,
}

impl Metric {
    pub fn name(self) -> &'static str {
        match self {
            Metric::Rmse => "rmse",
            Metric::Overshoot => "overshoot",
            Metric::SettlingTime => "settling_time",
        }
    }

    fn from_name(s: &str) -> Option<Metric> {
        [Metric::Rmse, Metric::Overshoot, Metric::SettlingTime]
            .into_iter()
            .find(|m| m.name() == s)
    }

    /// The metric of a row: `None` for a settling time that is not defined.
    pub fn of(self, row: &crate::Row) -> Option<f64> {
        match self {
            Metric::Rmse => Some(row.metrics.rmse),
            Metric::Overshoot => Some(row.metrics.overshoot),
            Metric::SettlingTime => row.metrics.settling_time,
        }
    }
}

/// One cell of the thesis's tables.
#[derive(Debug, Clone, PartialEq)]
pub struct ThesisValue {
    /// "5.1", …, "A.6".
    pub table: String,
    pub experiment: Experiment,
    pub output: Output,
    pub metric: Metric,
    pub system: Subject,
    pub moved_axis: usize,
    pub target: f64,
    pub axis: usize,
    /// `None` where the thesis prints "-".
    pub value: Option<f64>,
}

fn output_of(name: &str) -> Option<Output> {
    crate::OUTPUTS.into_iter().find(|o| crate::output_name(*o) == name)
}

fn experiment_of(name: &str) -> Option<Experiment> {
    [Experiment::Lti, Experiment::Lpv, Experiment::Nonlinear]
        .into_iter()
        .find(|e| e.name() == name)
}

/// Every value of the transcription, in its order. A line that does not parse would be a
/// defect of the data file, which `thesis_tables_parse_whole` guards.
pub fn values() -> Vec<ThesisValue> {
    TABLES_CSV
        .lines()
        .skip(1)
        .filter_map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            let [table, experiment, output, metric, system, moved, target, axis, value] = f[..] else {
                return None;
            };
            Some(ThesisValue {
                table: table.to_string(),
                experiment: experiment_of(experiment)?,
                output: output_of(output)?,
                metric: Metric::from_name(metric)?,
                system: Subject::from_name(system)?,
                moved_axis: moved.parse().ok()?,
                target: target.parse().ok()?,
                axis: axis.parse().ok()?,
                value: if value.is_empty() {
                    None
                } else {
                    Some(value.parse().ok()?)
                },
            })
        })
        .collect()
}

/// The thesis's value of one cell, if it has one.
#[allow(clippy::too_many_arguments)]
pub fn value(
    values: &[ThesisValue],
    experiment: Experiment,
    output: Output,
    metric: Metric,
    system: Subject,
    moved_axis: usize,
    target: f64,
    axis: usize,
) -> Option<f64> {
    values
        .iter()
        .find(|v| {
            v.experiment == experiment
                && v.output == output
                && v.metric == metric
                && v.system == system
                && v.moved_axis == moved_axis
                && v.target == target
                && v.axis == axis
        })
        .and_then(|v| v.value)
}

/// One cell of the thesis beside the study's values in each actuator setting.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub thesis: ThesisValue,
    /// The study's value (`None`: not run, or a settling time not defined).
    pub ideal: Option<f64>,
    pub limited: Option<f64>,
    /// Whether the study ran the cell in each setting (a `None` above is then "not defined").
    pub ran: [bool; 2],
}

impl Comparison {
    /// flexjoint (ideal actuators) / thesis, where both are defined.
    pub fn ratio_ideal(&self) -> Option<f64> {
        match (self.ideal, self.thesis.value) {
            (Some(a), Some(b)) if b != 0.0 => Some(a / b),
            _ => None,
        }
    }
}

/// Every cell of the thesis's tables that the study's experiments produced.
pub fn comparison(r: &StudyResult) -> Vec<Comparison> {
    values()
        .into_iter()
        .filter_map(|v| {
            let key = |actuators| Key {
                actuators,
                experiment: v.experiment,
                output: v.output,
                system: v.system,
                moved_axis: v.moved_axis,
                target: v.target,
                axis: v.axis,
            };
            let ideal = find_row(&r.rows, key(Actuators::Ideal));
            let limited = find_row(&r.rows, key(Actuators::Limited));
            (ideal.is_some() || limited.is_some()).then(|| Comparison {
                ideal: ideal.and_then(|row| v.metric.of(row)),
                limited: limited.and_then(|row| v.metric.of(row)),
                ran: [ideal.is_some(), limited.is_some()],
                thesis: v,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_tables_parse_whole() {
        let v = values();
        assert_eq!(v.len(), TABLES_CSV.lines().count() - 1, "every line parses");
        assert_eq!(v.len(), 12 * 120 + 36 + 3 * 30);
        // Spot checks against the source's text (Tables 5.1, 5.8, 5.9, 5.10).
        let q = |t: &str, m: Metric, s: &str, moved, target, axis| {
            v.iter()
                .find(|x| {
                    x.table == t
                        && x.metric == m
                        && x.system == Subject::from_name(s).unwrap()
                        && x.moved_axis == moved
                        && x.target == target
                        && x.axis == axis
                })
                .unwrap()
                .value
        };
        assert_eq!(q("5.1", Metric::Rmse, "original", 2, 1.0, 1), Some(0.0141));
        assert_eq!(q("5.8", Metric::Rmse, "lpv_simplified", 1, 1.0, 2), Some(0.0091));
        assert_eq!(q("5.9", Metric::Overshoot, "decentralized", 1, 1.0, 2), Some(0.8984));
        assert_eq!(q("5.10", Metric::SettlingTime, "lpv_inverted", 1, 3.0, 2), None);
        assert_eq!(q("5.7", Metric::SettlingTime, "simplified", 1, 1.0, 1), Some(1.4705));
    }
}
