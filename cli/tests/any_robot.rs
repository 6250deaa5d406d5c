//! Any description, every command: a copy of a built-in robot in a folder of the user's
//! runs on the run-time backend and gives the built-in's results; a 6-axis robot is studied
//! by joint pair.

mod common;
use common::{copy_description, flexjoint};
use serde_json::Value;

fn numbers(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(numbers).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap()],
        Value::Object(m) => m.values().flat_map(numbers).collect(),
        _ => vec![],
    }
}

fn rel(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(f64::MIN_POSITIVE);
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
}

fn json(args: &[&str], backend: &str) -> Value {
    let (ok, out, err) = flexjoint(args);
    assert!(ok, "{args:?}: {err}");
    assert!(err.contains(&format!("backend: {backend}")), "{args:?}: {err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["backend"], backend, "{args:?}");
    v
}

#[test]
fn a_users_copy_of_a_built_in_gives_its_results_on_the_run_time_backend() {
    let tmp = tempfile::tempdir().unwrap();
    let mine = copy_description("scara2", tmp.path(), "myarm");
    let mine = mine.to_str().unwrap();
    let state = [
        "--q", "0.4,-1.1", "--qd", "0.7,-0.2", "--qdd", "1.5,0.3", "--q3", "-2,4",
    ];
    let mut cmds: Vec<Vec<&str>> = vec![
        [&["eval"][..], &state].concat(),
        vec!["tf", "--q0", "0.4,-1.1", "--output", "theta", "--omega", "0.1,1,10,100"],
    ];
    for law in ["ejm", "elastic"] {
        cmds.push(vec![
            "fl",
            "--law",
            law,
            "--q",
            "0.4,-1.1",
            "--qd",
            "0.7,-0.2",
            "--theta",
            "0.41,-1.09",
            "--v",
            "3,-1",
        ]);
    }
    for cmd in cmds {
        let with = |robot: &str| -> Vec<String> {
            let mut v: Vec<String> = vec![cmd[0].into(), "--robot".into(), robot.into()];
            v.extend(cmd[1..].iter().map(|s| s.to_string()));
            v
        };
        let (a, b) = (with("scara2"), with(mine));
        let built_in = json(&a.iter().map(String::as_str).collect::<Vec<_>>(), "compiled");
        let user = json(&b.iter().map(String::as_str).collect::<Vec<_>>(), "runtime");
        let (a, b) = (numbers(&user), numbers(&built_in));
        assert!(!b.is_empty());
        let e = rel(&a, &b);
        assert!(e <= 1e-12, "{cmd:?}: {e:e}");
    }
}

fn metrics(dir: &std::path::Path) -> Vec<(String, Vec<f64>)> {
    std::fs::read_to_string(dir.join("metrics.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<&str>>())
        // The thesis's loop (the industrial one repeats some nonlinear keys).
        .filter(|cells| cells[1] == "thesis")
        .map(|cells| {
            // actuators, experiment, output, system, moved_axis, target, axis, reference.
            let key = [&cells[..1], &cells[2..9]].concat().join(",");
            let vals = cells[9..]
                .iter()
                .map(|c| c.parse::<f64>().unwrap_or(f64::NAN))
                .collect();
            (key, vals)
        })
        .collect()
}

#[test]
fn a_users_folder_is_studied_like_the_built_in() {
    let tmp = tempfile::tempdir().unwrap();
    let mine = copy_description("scara2", tmp.path(), "myarm");
    let (a, b) = (tmp.path().join("mine"), tmp.path().join("builtin"));
    let (ok, _, err) = flexjoint(&[
        "study",
        "--robot",
        mine.to_str().unwrap(),
        "--quick",
        "--out",
        a.to_str().unwrap(),
    ]);
    assert!(ok && err.contains("backend: runtime"), "{err}");
    let (ok, _, err) = flexjoint(&["study", "--robot", "scara2", "--quick", "--out", b.to_str().unwrap()]);
    assert!(ok && err.contains("backend: compiled"), "{err}");
    let (ma, mb) = (metrics(&a), metrics(&b));
    assert_eq!(ma.len(), mb.len());
    // Each figure relative to the largest of its column within its run (same experiment,
    // output, system, moved axis, target): the stationary axis's round-off (1e-13) is
    // compared against the moved axis, not against itself.
    let group = |k: &str| k.split(',').take(5).collect::<Vec<_>>().join(",");
    let scale = |k: &str, col: usize| {
        mb.iter()
            .filter(|(kb, _)| group(kb) == group(k))
            .map(|(_, v)| v[col])
            .filter(|v| v.is_finite())
            .fold(0.0f64, |m, v| m.max(v.abs()))
    };
    let mut worst = 0.0f64;
    for ((ka, va), (kb, vb)) in ma.iter().zip(&mb) {
        assert_eq!(ka, kb);
        for (col, (x, y)) in va.iter().zip(vb).enumerate() {
            if !(x.is_finite() && y.is_finite()) {
                assert_eq!(x.to_bits(), y.to_bits(), "{ka}");
                continue;
            }
            if x == y {
                continue;
            }
            let floor = 1e-9 * scale(kb, col);
            if y.abs() < floor {
                // A cancellation residual (the decoupled systems' stationary axis): its digits
                // are round-off of the operation order; both backends must be at the floor.
                assert!(x.abs() < floor, "{ka}: {x} vs {y} (floor {floor:e})");
                continue;
            }
            let e = (x - y).abs() / y.abs();
            worst = worst.max(e);
            assert!(e <= 1e-12, "{ka}: {x} vs {y}");
        }
    }
    eprintln!("worst relative difference of the study metrics: {worst:e}");
}

#[test]
fn a_six_axis_robot_is_studied_by_joint_pair() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("ur5-23");
    let (ok, _, err) = flexjoint(&[
        "study",
        "--robot",
        "ur5",
        "--pair",
        "2,3",
        "--quick",
        "--no-limits",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    // With ideal actuators (the limits would saturate, which breaks any linear relation),
    // the LTI structural relation holds on the pair: ideal, simplified and inverted keep the
    // stationary axis still (≤ 1e-6 of the moved axis's RMSE), on every output.
    let m = metrics(&out);
    let mut checked = 0;
    for (key, vals) in &m {
        let c: Vec<&str> = key.split(',').collect();
        let (actuators, experiment, output, system, moved, target, axis) = (c[0], c[1], c[2], c[3], c[4], c[5], c[6]);
        assert_eq!(actuators, "ideal", "--no-limits runs the ideal setting alone");
        if experiment != "lti" || !["ideal", "simplified", "inverted"].contains(&system) || axis == moved {
            continue;
        }
        let moved_rmse = m
            .iter()
            .find(|(k, _)| {
                *k == format!("{actuators},{experiment},{output},{system},{moved},{target},{moved},{target}")
            })
            .map(|(_, v)| v[0])
            .unwrap_or_else(|| panic!("no moved-axis row for {key}"));
        assert!(vals[0] <= 1e-6 * moved_rmse, "{key}: {} vs {moved_rmse}", vals[0]);
        checked += 1;
    }
    assert!(checked >= 12, "only {checked} stationary rows");
}

/// A vertical arm's pair study runs on its gravity stiffness: the LPV decouplers that divide
/// by G_ii (simplified, inverted, ideal) have a right-half-plane pole where a link stands
/// above its joint, so their runs are listed as not run, the study goes on, and the gain
/// schedule lists the poses without a stable design.
#[test]
fn a_vertical_arm_is_studied_on_its_gravity_stiffness() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("rr");
    let (ok, _, err) = flexjoint(&[
        "study",
        "--robot",
        "rr_vertical",
        "--quick",
        "--actuators",
        "ideal",
        "--loop",
        "thesis",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let report = std::fs::read_to_string(out.join("report.html")).unwrap();
    for kind in ["Simplified(V1)", "Inverted"] {
        let line = format!("not run: the LPV {kind} decoupler is not realizable at q = [");
        assert!(report.contains(&line), "{line}");
    }
    let schedule = std::fs::read_to_string(out.join("tables/schedule.csv")).unwrap();
    let rows: Vec<Vec<&str>> = schedule.lines().skip(1).map(|l| l.split(',').collect()).collect();
    let without: Vec<_> = rows.iter().filter(|r| r[3].is_empty()).collect();
    let with: Vec<_> = rows.iter().filter(|r| !r[3].is_empty()).collect();
    assert!(!without.is_empty() && !with.is_empty(), "{schedule}");
    assert!(without.iter().all(|r| r.last() == Some(&"false")), "{schedule}");
    // The pose the loops were designed at (q₂ = 0, ∂g/∂q = 0 there) has its gains.
    assert!(with.iter().any(|r| r[0] == "original" && r[1] == "0"), "{schedule}");
    // The LTI experiment on the model with ∂g/∂q: the decentralized and decoupled runs exist.
    let m = metrics(&out);
    assert!(
        m.iter().any(|(k, _)| k.contains(",lti,q,simplified,")),
        "no LTI simplified rows"
    );
}
