//! The transmission table (`transmissions.toml`): gears, elasticity, damping and
//! friction per movable joint, in the units of docs/model.md §1.

use crate::error::{ErrorKind, LineIndex, ModelError};
use crate::urdf::MAX_MAGNITUDE;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use toml::Spanned;

/// One joint's transmission, physical units. Link side unless said otherwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transmission {
    /// k_r = motor angle / link angle.
    pub gear_ratio: f64,
    /// I_m [kg m²] at the motor shaft.
    pub rotor_inertia: f64,
    /// K [N m/rad], link side.
    pub stiffness: f64,
    /// D_ml [N m s/rad], acts on θ̇ − q̇.
    pub transmission_damping: f64,
    /// D_l [N m s/rad], acts on q̇.
    pub link_damping: f64,
    /// d_m [N m s/rad] at the motor shaft.
    pub motor_damping: f64,
    /// K_t [N m/A].
    pub torque_constant: f64,
    /// f_max [N m] at the motor shaft (5.2).
    pub friction_max: f64,
    /// ω_f [rad/s] at the motor shaft (5.2).
    pub friction_speed: f64,
    /// The largest motor torque [N m] at the motor shaft, when the table gives it (it
    /// overrides the URDF's effort / k_r; see [`crate::RobotModel::motor_torque_limits`]).
    pub torque_max: Option<f64>,
    /// The current loop's bandwidth [Hz], when the table gives it (the industrial loop's
    /// first-order torque lag; default [`DEFAULT_CURRENT_BANDWIDTH_HZ`]).
    pub current_bandwidth_hz: Option<f64>,
    /// Motor encoder counts per motor revolution, when the table gives it (default
    /// [`DEFAULT_ENCODER_COUNTS`]).
    pub encoder_counts: Option<f64>,
}

/// The current-loop bandwidth [Hz] of a joint whose table entry gives none (docs/loop.md).
pub const DEFAULT_CURRENT_BANDWIDTH_HZ: f64 = 1500.0;
/// The encoder counts per motor revolution of a joint whose table entry gives none: 2²⁰.
pub const DEFAULT_ENCODER_COUNTS: f64 = 1_048_576.0;

impl Transmission {
    /// ω_c = 2π × the current-loop bandwidth [rad/s].
    pub fn current_bandwidth(&self) -> f64 {
        2.0 * std::f64::consts::PI * self.current_bandwidth_hz.unwrap_or(DEFAULT_CURRENT_BANDWIDTH_HZ)
    }

    /// Encoder counts per motor revolution.
    pub fn encoder_resolution(&self) -> f64 {
        self.encoder_counts.unwrap_or(DEFAULT_ENCODER_COUNTS)
    }

    /// B = I_m k_r² (2.29): rotor inertia reflected to the link side.
    pub fn reflected_rotor_inertia(&self) -> f64 {
        self.rotor_inertia * self.gear_ratio * self.gear_ratio
    }

    /// D_m = d_m k_r²: motor damping reflected to the link side.
    pub fn reflected_motor_damping(&self) -> f64 {
        self.motor_damping * self.gear_ratio * self.gear_ratio
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTable {
    gravity: Option<Spanned<[f64; 3]>>,
    joints: BTreeMap<Spanned<String>, RawEntry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEntry {
    gear_ratio: Spanned<f64>,
    rotor_inertia: Spanned<f64>,
    stiffness: Spanned<f64>,
    transmission_damping: Spanned<f64>,
    link_damping: Spanned<f64>,
    motor_damping: Spanned<f64>,
    torque_constant: Spanned<f64>,
    friction_max: Spanned<f64>,
    friction_speed: Spanned<f64>,
    torque_max: Option<Spanned<f64>>,
    current_bandwidth_hz: Option<Spanned<f64>>,
    encoder_counts: Option<Spanned<f64>>,
}

/// A parsed, value-checked table; joint names are matched against the URDF in [`crate::model`].
#[derive(Debug, Clone)]
pub struct Table {
    pub gravity: Option<[f64; 3]>,
    /// (joint name, line of its entry, transmission), in file order of names (sorted).
    pub entries: Vec<(String, u32, Transmission)>,
}

/// What a table field's value must be, besides finite and at most 1e12 in magnitude.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    Positive,
    NonNegative,
}

impl Rule {
    /// The rule of a table field (`torque_max` included), `None` for an unknown name.
    pub fn of_field(field: &str) -> Option<Rule> {
        Some(match field {
            "gear_ratio"
            | "rotor_inertia"
            | "stiffness"
            | "torque_constant"
            | "friction_speed"
            | "torque_max"
            | "current_bandwidth_hz"
            | "encoder_counts" => Rule::Positive,
            "transmission_damping" | "link_damping" | "motor_damping" | "friction_max" => Rule::NonNegative,
            _ => return None,
        })
    }

    /// Why `value` is not a valid value under this rule, `None` when it is: the one check of
    /// the table's values, for the loader and for values set later (an FMU's parameters).
    pub fn violation(self, value: f64) -> Option<&'static str> {
        if !value.is_finite() {
            Some("must be finite")
        } else if value.abs() > MAX_MAGNITUDE {
            Some("exceeds the supported magnitude 1e12 (the reflected quantities would overflow)")
        } else {
            match self {
                Rule::Positive if value <= 0.0 => Some("must be positive"),
                Rule::NonNegative if value < 0.0 => Some("must not be negative"),
                _ => None,
            }
        }
    }
}

/// Parses and checks a transmission table.
pub fn parse(file: &Path, text: &str) -> Result<Table, ModelError> {
    let lines = LineIndex::new(text);
    let line_of = |byte: usize| lines.line(byte);
    let raw: RawTable = toml::from_str(text).map_err(|e| {
        let line = e.span().map(|s| line_of(s.start));
        let mut message = e.message().to_string();
        // The parser's duplicate-key message does not say which key; its span does.
        if let Some(key) = e.span().and_then(|s| text.get(s)).map(str::trim)
            && message.contains("duplicate")
            && !key.is_empty()
            && !message.contains(key)
        {
            message = format!("{message}: `{key}`");
        }
        ModelError::new(file, line, "", ErrorKind::Toml(message))
    })?;
    let gravity = match raw.gravity {
        None => None,
        Some(g) => {
            if let Some(v) = g
                .get_ref()
                .iter()
                .find(|v| !(v.is_finite() && v.abs() <= MAX_MAGNITUDE))
            {
                return Err(ModelError::new(
                    file,
                    Some(line_of(g.span().start)),
                    "gravity",
                    ErrorKind::BadParameter {
                        field: "gravity".into(),
                        value: *v,
                        reason: format!("must be finite, at most {MAX_MAGNITUDE:e} in magnitude"),
                    },
                ));
            }
            Some(*g.get_ref())
        }
    };
    let mut entries = Vec::new();
    for (name, e) in raw.joints {
        let item = format!("table entry '{}'", name.get_ref());
        let check = |field: &str, v: &Spanned<f64>| -> Result<f64, ModelError> {
            let value = *v.get_ref();
            // Every field has a rule (a unit test holds it); an unknown one would be checked
            // as NonNegative, never skipped.
            match Rule::of_field(field).unwrap_or(Rule::NonNegative).violation(value) {
                None => Ok(value),
                Some(r) => Err(ModelError::new(
                    file,
                    Some(line_of(v.span().start)),
                    item.clone(),
                    ErrorKind::BadParameter {
                        field: field.into(),
                        value,
                        reason: r.into(),
                    },
                )),
            }
        };
        let t = Transmission {
            gear_ratio: check("gear_ratio", &e.gear_ratio)?,
            rotor_inertia: check("rotor_inertia", &e.rotor_inertia)?,
            stiffness: check("stiffness", &e.stiffness)?,
            transmission_damping: check("transmission_damping", &e.transmission_damping)?,
            link_damping: check("link_damping", &e.link_damping)?,
            motor_damping: check("motor_damping", &e.motor_damping)?,
            torque_constant: check("torque_constant", &e.torque_constant)?,
            friction_max: check("friction_max", &e.friction_max)?,
            friction_speed: check("friction_speed", &e.friction_speed)?,
            torque_max: e.torque_max.as_ref().map(|v| check("torque_max", v)).transpose()?,
            current_bandwidth_hz: (e.current_bandwidth_hz.as_ref())
                .map(|v| check("current_bandwidth_hz", v))
                .transpose()?,
            encoder_counts: e
                .encoder_counts
                .as_ref()
                .map(|v| check("encoder_counts", v))
                .transpose()?,
        };
        let line = line_of(name.span().start);
        entries.push((name.into_inner(), line, t));
    }
    Ok(Table { gravity, entries })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_table_field_has_its_rule() {
        let text = "[joints.j]\ngear_ratio = 1.0\nrotor_inertia = 1.0\nstiffness = 1.0\ntransmission_damping = 0.0\nlink_damping = 0.0\nmotor_damping = 0.0\ntorque_constant = 1.0\nfriction_max = 0.0\nfriction_speed = 1.0\ntorque_max = 1.0\ncurrent_bandwidth_hz = 1.0\nencoder_counts = 1.0\n";
        let keys: Vec<&str> = text.lines().skip(1).filter_map(|l| l.split(" = ").next()).collect();
        assert_eq!(keys.len(), 12);
        assert!(parse(Path::new("t.toml"), text).is_ok());
        for key in keys {
            let rule = Rule::of_field(key).unwrap_or_else(|| panic!("{key} has no rule"));
            // The zero a NonNegative field takes is refused where the rule says Positive.
            let zero = text.replace(&format!("{key} = 1.0"), &format!("{key} = 0.0"));
            assert_eq!(
                parse(Path::new("t.toml"), &zero).is_err(),
                rule == Rule::Positive,
                "{key}"
            );
        }
        assert_eq!(Rule::Positive.violation(f64::NAN), Some("must be finite"));
        assert_eq!(Rule::NonNegative.violation(-1.0), Some("must not be negative"));
    }
}
