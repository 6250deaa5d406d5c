//! `flexjoint bench`: ns per call of every generated function and of the numeric reference,
//! on the same random states, in one run.

use crate::CliError;
use crate::args::RobotArg;
use crate::console::{self, note};
use crate::format::{Format, FormatArgs, choice, emit, units_under};
use crate::robot::{Backend, BackendChoice, RobotCommand, dispatch};
use clap::Args;
use flexjoint_codegen::RobotModel;
use flexjoint_generated::{ElasticDynamics, QuantityKind, RigidDynamics};
use flexjoint_runtime::control::Law;
use flexjoint_runtime::decouple::{Decoupler, Realization};
use flexjoint_runtime::lti::Tf2;
use flexjoint_runtime::outer::chain_control;
use flexjoint_runtime::plant::State;
use flexjoint_runtime::program::InterpretedElastic;
use flexjoint_runtime::{crba, rnea};
use serde_json::{Map, Value, json};
use std::hint::black_box;
use std::time::Instant;

/// The flags of `bench`.
#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    #[command(flatten)]
    pub robot: RobotArg,
    /// Total time budget [s], in (0, 3600].
    #[arg(long, default_value_t = 10.0, allow_hyphen_values = true, value_parser = crate::numbers::bench_seconds)]
    pub seconds: f64,
    /// Which backend: auto (compiled code for an unchanged built-in robot, else runtime), compiled, runtime.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    #[command(flatten)]
    pub format: FormatArgs,
}

pub fn run(a: &BenchArgs) -> Result<(), CliError> {
    let format = a.format.resolve(Format::Table)?;
    let model = a.robot.load()?;
    if cfg!(debug_assertions) {
        note("warning: a debug build; time with `cargo run --release -p flexjoint-cli -- bench ...`");
    }
    let mut v = bench(&model, a.backend, a.seconds)?;
    if format == Format::Table {
        return console::print(&table(&v));
    }
    v["inputs"] = json!({"robot": model.name, "seconds": a.seconds, "backend": choice(&a.backend)});
    v["units"] = json!({"seconds": "s", "dof": "1", "states": "1", "repetitions": "1", "rounds": "1"});
    for (field, unit) in [
        ("functions", "ns per call"),
        ("runtime", "ns per call"),
        ("decouplers", "ns per call"),
        ("numeric", "ns per call"),
        ("runtime_ratio", "1 (run-time / compiled)"),
        ("shared_ratio", "1 (one pass / apart)"),
        ("runtime_operations", "1 (operations per call)"),
    ] {
        units_under(&mut v, field, unit);
    }
    emit(&v, format, a.format.pretty)
}

const STATES: usize = 64;

/// Consumes a result so the optimizer cannot drop the work.
fn sink<T>(x: T) {
    black_box(x);
}
const REPS: usize = 15;

/// (median, min, max) ns per call of `f(state index)`, within about `budget` seconds.
fn time(budget: f64, mut f: impl FnMut(usize)) -> (f64, f64, f64) {
    // Calibrate: calls per repetition so that one repetition takes about budget / REPS.
    let mut calls = STATES;
    loop {
        let t = Instant::now();
        for k in 0..calls {
            f(k % STATES);
        }
        let el = t.elapsed().as_secs_f64();
        if el > budget / REPS as f64 / 4.0 || calls > 1 << 26 {
            calls = ((calls as f64) * (budget / REPS as f64) / el.max(1e-9)).max(STATES as f64) as usize;
            break;
        }
        calls *= 4;
    }
    let mut ns: Vec<f64> = (0..REPS)
        .map(|_| {
            let t = Instant::now();
            for k in 0..calls {
                f(k % STATES);
            }
            t.elapsed().as_secs_f64() * 1e9 / calls as f64
        })
        .collect();
    ns.sort_by(f64::total_cmp);
    (ns[REPS / 2], ns[0], ns[REPS - 1])
}

fn states<const N: usize>() -> Vec<[[f64; N]; 5]> {
    let mut rng = flexjoint_runtime::sample::XorShift::new(0x2545_F491_4F6C_DD1Du64, -2.0, 2.0);
    (0..STATES).map(|_| std::array::from_fn(|_| rng.array())).collect()
}

fn entry(t: (f64, f64, f64)) -> Value {
    json!({"ns_median": t.0, "ns_min": t.1, "ns_max": t.2})
}

/// A named function of the state index, to time.
type Timed<'a> = (&'static str, Box<dyn FnMut(usize) + 'a>);

/// The functions of `robot` to time, on the states `s` (and `xs` for the laws).
fn functions<'a, R: ElasticDynamics<N>, const N: usize>(
    robot: &'a R,
    s: &'a [[[f64; N]; 5]],
    xs: &'a [State<N>],
) -> Vec<Timed<'a>> {
    let gains = [24.0, 50.0, 35.0, 10.0];
    let yd = [[0.1; N]; 5];
    // Every quantity of the table, through the one entry point (for generated code a
    // direct call to the emitted function and a copy of its outputs).
    let mut fns: Vec<Timed<'_>> = QuantityKind::ALL
        .iter()
        .filter(|kind| robot.provides(**kind))
        .map(|&kind| -> Timed<'a> {
            let mut out = vec![0.0; kind.outputs(N)];
            (
                kind.symbol(),
                Box::new(move |k| {
                    let args: [&[f64; N]; 5] = std::array::from_fn(|o| &s[k][o]);
                    sink(black_box(robot.evaluate(
                        kind,
                        black_box(&args[..kind.arguments()]),
                        &mut out,
                    )));
                    sink(black_box(&out));
                }),
            )
        })
        .collect();
    for (name, law) in [
        ("fl_elastic", Law::Elastic),
        ("fl_direct_damped", Law::DirectDamped),
        ("fl_relative_damped", Law::RelativeDamped),
        ("fl_ejm", Law::Ejm),
    ] {
        let g = gains[..law.relative_degree()].to_vec();
        fns.push((
            name,
            Box::new(move |k| {
                let x = black_box(&xs[k]);
                sink(black_box(
                    law.torque(
                        robot,
                        x,
                        |qdd, q3| chain_control(&g, &yd, &[x.q, x.qd, *qdd, *q3]),
                        false,
                    )
                    .ok(),
                ));
            }),
        ));
    }
    // M and n in one pass (shared kinematics) against the two calls a simulator would make.
    fns.push((
        "M_and_n",
        Box::new(move |k| {
            sink(black_box(
                robot.mass_matrix_and_bias(black_box(&s[k][0]), black_box(&s[k][1])),
            ))
        }),
    ));
    fns.push((
        "M_then_n",
        Box::new(move |k| {
            let q = black_box(&s[k][0]);
            sink(black_box((
                robot.mass_matrix(q),
                robot.nonlinear_effects(q, black_box(&s[k][1])),
            )));
        }),
    ));
    // The laws' three stages in one staged program against the three calls apart (the
    // trait's default), at fixed q̈, q⁽³⁾, q⁽⁴⁾: what sharing the stages saves.
    fns.push((
        "law_stages",
        Box::new(move |k| {
            let v = black_box(&s[k]);
            sink(black_box(
                robot
                    .law_stages(&v[0], &v[1], |_, _| Ok(v[2]), |_, _, _| Ok((v[3], v[4])))
                    .ok(),
            ))
        }),
    ));
    fns.push((
        "law_stages_apart",
        Box::new(move |k| {
            let v = black_box(&s[k]);
            sink(black_box(
                flexjoint_generated::stages::law_stages_apart(
                    robot,
                    &v[0],
                    &v[1],
                    |_, _| Ok(v[2]),
                    |_, _, _| Ok((v[3], v[4])),
                )
                .ok(),
            ))
        }),
    ));
    // The floor every q-dependent function pays: sin and cos of every joint (libm's sincos,
    // as the generated code calls it).
    fns.push((
        "sin_cos_all",
        Box::new(move |k| sink(black_box(black_box(&s[k][0]).map(flexjoint_generated::math::sin_cos)))),
    ));
    fns.push((
        "transfer_coefficients",
        Box::new(move |k| sink(black_box(robot.transfer_pair(black_box(&s[k][0]), 0, 1, false)))),
    ));
    fns
}

fn law_states<const N: usize>(s: &[[[f64; N]; 5]]) -> Vec<State<N>> {
    s.iter()
        .map(|v| State {
            q: v[0],
            qd: v[1],
            theta: std::array::from_fn(|i| v[0][i] + 0.005 * v[2][i]),
            thetad: v[3],
        })
        .collect()
}

/// Median of three timing rounds.
const ROUNDS: usize = 3;

/// Entry points sharing work, each against its parts apart (names in [`functions`]).
const SHARED: [(&str, &str); 2] = [("M_and_n", "M_then_n"), ("law_stages", "law_stages_apart")];

/// Interleaved rounds of each [`SHARED`] pair.
const PAIR_ROUNDS: usize = 9;

fn time_all<R: ElasticDynamics<N>, const N: usize>(
    robot: &R,
    runtime: Option<&InterpretedElastic<N>>,
    model: &RobotModel,
    seconds: f64,
) -> Value {
    let s = states::<N>();
    let xs = law_states(&s);
    let mut main = functions(robot, &s, &xs);
    let mut alt = runtime.map(|rt| functions(rt, &s, &xs));
    let slots = main.len() * if alt.is_some() { 2 } else { 1 } + 9 + 2 * SHARED.len();
    let budget = seconds / slots as f64;
    let mut out = Map::new();
    let mut rt_out = Map::new();
    let mut ratios = Map::new();
    // Interleaved: each round times the compiled function, then the run-time one.
    for (k, (name, f)) in main.iter_mut().enumerate() {
        let mut c = Vec::new();
        let mut r = Vec::new();
        for _ in 0..ROUNDS {
            c.push(time(budget / ROUNDS as f64, &mut *f));
            if let Some(alt) = alt.as_mut() {
                r.push(time(budget / ROUNDS as f64, &mut alt[k].1));
            }
        }
        out.insert(name.to_string(), entry(median_round(&c)));
        if !r.is_empty() {
            rt_out.insert(name.to_string(), entry(median_round(&r)));
            let mut q: Vec<f64> = c.iter().zip(&r).map(|(a, b)| b.0 / a.0).collect();
            q.sort_by(f64::total_cmp);
            ratios.insert(
                name.to_string(),
                json!({"median": q[q.len() / 2], "min": q[0], "max": q[q.len() - 1]}),
            );
        }
    }
    // One pass against its parts apart, interleaved round by round (alternating which goes
    // first): the ratio a change of sharing rests on, free of the machine's drift.
    let mut shared = Map::new();
    for (one, apart) in SHARED {
        let find = |n: &str| main.iter().position(|(name, _)| *name == n);
        let (Some(a), Some(b)) = (find(one), find(apart)) else {
            continue;
        };
        let mut q = Vec::with_capacity(PAIR_ROUNDS);
        for round in 0..PAIR_ROUNDS {
            let per = 2.0 * budget / PAIR_ROUNDS as f64;
            let (ta, tb) = if round % 2 == 0 {
                let ta = time(per / 2.0, &mut main[a].1);
                (ta, time(per / 2.0, &mut main[b].1))
            } else {
                let tb = time(per / 2.0, &mut main[b].1);
                (time(per / 2.0, &mut main[a].1), tb)
            };
            q.push(ta.0 / tb.0);
        }
        q.sort_by(f64::total_cmp);
        shared.insert(
            format!("{one} / {apart}"),
            json!({"median": q[q.len() / 2], "min": q[0], "max": q[q.len() - 1]}),
        );
    }
    let mut decouplers = Map::new();
    if N == 2
        && let Some(tf) = robot
            .transfer_pair(&[0.0; N], 0, 1, false)
            .map(|c| Tf2::from_coefficients(&c))
    {
        {
            // The study's five decouplers, at the source's design frequencies.
            use flexjoint_runtime::decouple::{STATIC_OMEGA0, SVD_OMEGA0};
            let kinds = flexjoint_study::systems::System::ALL.map(|s| s.kind(STATIC_OMEGA0, SVD_OMEGA0));
            for kind in kinds.into_iter().flatten() {
                let kind_name = kind.name();
                if let Ok(d) = Decoupler::design(kind, &tf) {
                    let mut r = Realization::new(d);
                    let t = time(budget / 5.0, |k| {
                        let c = [s[k][0][0], s[k][0][1]];
                        // As a controller runs it (the study's sampled loop): u once.
                        let u = r.output(black_box(c));
                        r.advance_applied(c, u, 1e-3);
                        sink(black_box(u));
                    });
                    decouplers.insert(format!("{kind_name}_step"), entry(t));
                    // The LPV cycle: D(q) from its closed form (the dynamic decouplers; static
                    // and SVD: re-designed from G(s, q)'s), the realization refreshed and
                    // stepped; the closed form alone; and the numeric re-design alone.
                    let numeric = |k: usize| {
                        let g = robot.transfer_pair(black_box(&s[k][0]), 0, 1, false)?;
                        Decoupler::formulas(kind, &Tf2::from_coefficients(&g)).ok()
                    };
                    let closed = |k: usize| {
                        let c = robot.decoupler_pair(black_box(&s[k][0]), 0, 1, kind.structure()?)?;
                        Decoupler::from_closed_form(&c).ok()
                    };
                    let has_closed_form = closed(0).is_some();
                    let t = time(budget / 5.0, |k| sink(black_box(numeric(k))));
                    decouplers.insert(format!("lpv_{kind_name}_redesign"), entry(t));
                    if has_closed_form {
                        let t = time(budget / 5.0, |k| sink(black_box(closed(k))));
                        decouplers.insert(format!("lpv_{kind_name}_closed_form"), entry(t));
                    }
                    let t = time(budget / 5.0, |k| {
                        let coefficients = kind
                            .structure()
                            .and_then(|st| robot.decoupler_pair(black_box(&s[k][0]), 0, 1, st));
                        match coefficients {
                            Some(c) => sink(f64::from(u8::from(r.refresh_closed_form(&c).is_ok()))),
                            None => {
                                if let Some(d) = numeric(k) {
                                    r.refresh(&d);
                                }
                            }
                        }
                        let c = [s[k][1][0], s[k][1][1]];
                        // As a controller runs it (the study's sampled loop): u once.
                        let u = r.output(black_box(c));
                        r.advance_applied(c, u, 1e-3);
                        sink(black_box(u));
                    });
                    decouplers.insert(format!("lpv_{kind_name}_cycle"), entry(t));
                }
            }
        }
    }
    let mut cd = crba::CrbaData::new(model);
    let mut rd = rnea::RneaData::new(model);
    let zero = [0.0; N];
    let numeric = json!({
        "crba": entry(time(budget, |k| sink(black_box(crba::crba(model, &mut cd, black_box(&s[k][0]))[(0, 0)])))),
        "rnea": entry(time(budget, |k| sink(black_box(rnea::rnea(model, &mut rd, black_box(&s[k][0]), &s[k][1], &s[k][2])[0])))),
        "rnea_nle": entry(time(budget, |k| sink(black_box(rnea::rnea(model, &mut rd, black_box(&s[k][0]), &s[k][1], &zero)[0])))),
        "rnea_gravity": entry(time(budget, |k| sink(black_box(rnea::rnea(model, &mut rd, black_box(&s[k][0]), &zero, &zero)[0])))),
    });
    let mut v = json!({"robot": model.name, "dof": N, "states": STATES, "repetitions": REPS, "rounds": ROUNDS, "functions": out, "shared_ratio": shared, "decouplers": decouplers, "numeric": numeric});
    if runtime.is_some() {
        v["runtime"] = Value::Object(rt_out);
        v["runtime_ratio"] = Value::Object(ratios);
    }
    v
}

/// The median round (by its median).
fn median_round(r: &[(f64, f64, f64)]) -> (f64, f64, f64) {
    let mut v = r.to_vec();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v[v.len() / 2]
}

struct BenchCommand<'a> {
    model: &'a RobotModel,
    seconds: f64,
}

impl RobotCommand for BenchCommand<'_> {
    type Output = Value;
    fn elastic<R: ElasticDynamics<N>, const N: usize>(self, robot: &R, backend: Backend) -> Result<Value, CliError> {
        // A built-in robot is timed side by side with its run-time backend.
        let rt = match backend {
            Backend::Compiled => Some(InterpretedElastic::<N>::new(self.model)?),
            Backend::Runtime => None,
        };
        let mut v = time_all(robot, rt.as_ref(), self.model, self.seconds);
        if let Some(rt) = &rt {
            v["runtime_operations"] = rt
                .operations()
                .into_iter()
                .map(|(k, n)| (k.to_string(), json!(n)))
                .collect();
        }
        v["backend"] = backend.as_str().into();
        Ok(v)
    }
    fn rigid<R: RigidDynamics<N>, const N: usize>(self, robot: &R, _: Backend) -> Result<Value, CliError> {
        Err(CliError::NoTable {
            robot: robot.name().into(),
            needs: "bench times the laws too",
        })
    }
}

pub fn bench(model: &RobotModel, backend: BackendChoice, seconds: f64) -> Result<Value, CliError> {
    if !(seconds > 0.0 && seconds <= 3600.0) {
        return Err(CliError::Usage(format!(
            "--seconds {seconds}: a time budget in (0, 3600] s"
        )));
    }
    dispatch(model, backend, BenchCommand { model, seconds })
}

/// The timings as Markdown: one row per timed function, then the tape's operation counts.
pub fn table(v: &Value) -> String {
    let mut s = format!(
        "robot {} ({} joints), ns per call: median [min, max] of {} repetitions\n\n| section | function | median [ns] | min [ns] | max [ns] |\n|---|---|---|---|---|\n",
        v["robot"].as_str().unwrap_or("?"),
        v["dof"],
        v["repetitions"]
    );
    let f = |e: &Value, k: &str| e[k].as_f64().map_or("-".to_string(), |x| format!("{x:.1}"));
    for section in ["functions", "runtime", "decouplers", "numeric"] {
        if let Some(m) = v[section].as_object() {
            for (k, e) in m {
                s += &format!(
                    "| {section} | {k} | {} | {} | {} |\n",
                    f(e, "ns_median"),
                    f(e, "ns_min"),
                    f(e, "ns_max")
                );
            }
        }
    }
    if let Some(m) = v["shared_ratio"].as_object().filter(|m| !m.is_empty()) {
        s += &format!(
            "\none pass / apart, same run, {PAIR_ROUNDS} interleaved rounds: median [min, max] of the rounds' ratios\n\n| functions | median | min | max |\n|---|---|---|---|\n"
        );
        for (k, e) in m {
            let r = |key: &str| e[key].as_f64().map_or("-".to_string(), |x| format!("{x:.2}"));
            s += &format!("| {k} | {} | {} | {} |\n", r("median"), r("min"), r("max"));
        }
    }
    if let Some(m) = v["runtime_ratio"].as_object() {
        s += "\nrun-time / compiled, same run, interleaved: median [min, max] of the rounds' ratios\n\n| function | median | min | max |\n|---|---|---|---|\n";
        for (k, e) in m {
            let r = |key: &str| e[key].as_f64().map_or("-".to_string(), |x| format!("{x:.2}"));
            s += &format!("| {k} | {} | {} | {} |\n", r("median"), r("min"), r("max"));
        }
    }
    if let Some(m) = v["runtime_operations"].as_object() {
        s += "\nrun-time tape operations per call:";
        for (k, n) in m {
            s += &format!(" {k} {n},");
        }
        s.pop();
        s += "\n";
    }
    s
}
