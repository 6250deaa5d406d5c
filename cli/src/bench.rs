//! `flexjoint bench`: ns per call of every generated function and of the numeric reference,
//! on the same random states, in one run.

use flexjoint_codegen::RobotModel;
use flexjoint_generated::ElasticDynamics;
use flexjoint_runtime::control::Law;
use flexjoint_runtime::decouple::{Decoupler, Kind, Realization};
use flexjoint_runtime::linear::Tf2;
use flexjoint_runtime::outer::chain_control;
use flexjoint_runtime::plant::State;
use flexjoint_runtime::{crba, rnea};
use serde_json::{Map, Value, json};
use std::hint::black_box;
use std::time::Instant;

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

fn states<const N: usize>() -> Vec<[[f64; N]; 4]> {
    let mut rng = flexjoint_runtime::sample::XorShift::new(0x2545_F491_4F6C_DD1Du64, -2.0, 2.0);
    (0..STATES).map(|_| std::array::from_fn(|_| rng.array())).collect()
}

fn entry(t: (f64, f64, f64)) -> Value {
    json!({"ns_median": t.0, "ns_min": t.1, "ns_max": t.2})
}

/// A named function of the state index, to time.
type Timed<'a> = (&'static str, Box<dyn FnMut(usize) + 'a>);

/// The generated closed form of joints (1, 2) at q, as a run-time-length object.
type TransferFn = fn(&[f64]) -> Option<flexjoint_generated::TransferCoefficients>;

fn run<R: ElasticDynamics<N> + Default, const N: usize>(model: &RobotModel, seconds: f64, pair: TransferFn) -> Value {
    let gains = [24.0, 50.0, 35.0, 10.0];
    let yd = [[0.1; N]; 5];
    let s = states::<N>();
    let xs: Vec<State<N>> = s
        .iter()
        .map(|v| State {
            q: v[0],
            qd: v[1],
            theta: std::array::from_fn(|i| v[0][i] + 0.005 * v[2][i]),
            thetad: v[3],
        })
        .collect();
    let mut fns: Vec<Timed<'_>> = vec![
        (
            "M",
            Box::new(|k| sink(black_box(R::default().mass_matrix(black_box(&s[k][0]))))),
        ),
        (
            "C",
            Box::new(|k| sink(black_box(R::default().coriolis_matrix(black_box(&s[k][0]), &s[k][1])))),
        ),
        (
            "g",
            Box::new(|k| sink(black_box(R::default().gravity_torque(black_box(&s[k][0]))))),
        ),
        (
            "n",
            Box::new(|k| sink(black_box(R::default().nonlinear_effects(black_box(&s[k][0]), &s[k][1])))),
        ),
        (
            "christoffel",
            Box::new(|k| sink(black_box(R::default().christoffel(black_box(&s[k][0]))))),
        ),
        (
            "M_dot",
            Box::new(|k| sink(black_box(R::default().mass_matrix_dot(black_box(&s[k][0]), &s[k][1])))),
        ),
        (
            "M_ddot",
            Box::new(|k| {
                sink(black_box(R::default().mass_matrix_ddot(
                    black_box(&s[k][0]),
                    &s[k][1],
                    &s[k][2],
                )))
            }),
        ),
        (
            "n_dot",
            Box::new(|k| {
                sink(black_box(R::default().nonlinear_effects_dot(
                    black_box(&s[k][0]),
                    &s[k][1],
                    &s[k][2],
                )))
            }),
        ),
        (
            "n_ddot",
            Box::new(|k| {
                sink(black_box(R::default().nonlinear_effects_ddot(
                    black_box(&s[k][0]),
                    &s[k][1],
                    &s[k][2],
                    &s[k][3],
                )))
            }),
        ),
    ];
    for (name, law) in [
        ("fl_elastic", Law::Elastic),
        ("fl_direct_damped", Law::DirectDamped),
        ("fl_relative_damped", Law::RelativeDamped),
        ("fl_ejm", Law::Ejm),
    ] {
        let (g, xs) = (&gains[..law.relative_degree()], &xs);
        fns.push((
            name,
            Box::new(move |k| {
                let x = black_box(&xs[k]);
                sink(black_box(
                    law.torque(
                        &R::default(),
                        x,
                        |qdd, q3| chain_control(g, &yd, &[x.q, x.qd, *qdd, *q3]),
                        false,
                    )
                    .ok(),
                ));
            }),
        ));
    }
    let mut out = Map::new();
    let budget = seconds / (fns.len() + 6) as f64;
    for (name, f) in fns.iter_mut() {
        out.insert(name.to_string(), entry(time(budget, f)));
    }
    out.insert(
        "transfer_coefficients".into(),
        entry(time(budget, |k| sink(black_box(pair(black_box(&s[k][0][..])))))),
    );
    let mut decouplers = Map::new();
    if N == 2
        && let Some(tf) = pair(&[0.0; N]).map(|c| Tf2::from_coefficients(&c))
    {
        {
            for kind in ["static", "svd", "ideal", "simplified", "inverted"] {
                if let Ok(d) = Decoupler::design(Kind::parse(kind).unwrap_or(Kind::Ideal), &tf) {
                    let mut r = Realization::new(d);
                    let t = time(budget / 5.0, |k| {
                        let c = [s[k][0][0], s[k][0][1]];
                        let u = r.output(black_box(c));
                        r.advance(c, 1e-3);
                        sink(black_box(u));
                    });
                    decouplers.insert(format!("{kind}_step"), entry(t));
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
    json!({"robot": model.name, "dof": N, "states": STATES, "repetitions": REPS, "functions": out, "decouplers": decouplers, "numeric": numeric})
}

pub fn bench(model: &RobotModel, seconds: f64) -> Result<Value, String> {
    model.require_transmissions()?;
    if !(seconds > 0.0 && seconds <= 3600.0) {
        return Err(format!("--seconds {seconds}: a time budget in (0, 3600] s"));
    }
    macro_rules! one {
        ($robot:ident, $n:expr) => {
            if model.name == stringify!($robot) {
                flexjoint_cli::check_current(model, flexjoint_generated::$robot::MODEL_FINGERPRINT)?;
                fn pair(q: &[f64]) -> Option<flexjoint_generated::TransferCoefficients> {
                    let qa: [f64; $n] = std::array::from_fn(|k| q[k]);
                    flexjoint_generated::$robot::transfer_pair(&qa, 0, 1, false)
                }
                return Ok(run::<flexjoint_generated::$robot::Robot, $n>(
                    model, seconds, pair,
                ));
            }
        };
    }
    flexjoint_generated::for_each_builtin_robot!(one);
    Err(format!("robot '{}' has no built-in generated code to time", model.name))
}

/// A short human-readable table.
pub fn table(v: &Value) -> String {
    let mut s = format!(
        "robot {} ({} joints), ns per call (median [min, max] of {} repetitions)\n",
        v["robot"].as_str().unwrap_or("?"),
        v["dof"],
        v["repetitions"]
    );
    for section in ["functions", "decouplers", "numeric"] {
        if let Some(m) = v[section].as_object() {
            for (k, e) in m {
                s += &format!(
                    "  {section:10} {k:22} {:10.1} [{:.1}, {:.1}]\n",
                    e["ns_median"].as_f64().unwrap_or(f64::NAN),
                    e["ns_min"].as_f64().unwrap_or(f64::NAN),
                    e["ns_max"].as_f64().unwrap_or(f64::NAN)
                );
            }
        }
    }
    s
}
