//! `flexjoint fmu` checked by a real importer, fmpy: the FMU validates, simulates exactly as
//! `flexjoint simulate --controller open-loop` does, takes the table's values as parameters,
//! and answers an importer's mistakes with fmi2Error and a message, never an abort.

mod common;
use common::{copy_description, flexjoint, python_with};
use std::path::{Path, PathBuf};
use std::process::Command;

fn client() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fmu_client.py")
}

/// Columns by name (simulate's unit suffixes `_rad`, `_rad_s`, … dropped: the FMU's names),
/// from a CSV with a header row.
fn columns(csv: &str) -> Vec<(String, Vec<f64>)> {
    let mut lines = csv.lines();
    let header: Vec<String> = lines
        .next()
        .expect("a header")
        .split(',')
        .map(|h| h.split('_').next().unwrap_or(h).to_string())
        .collect();
    let mut cols: Vec<(String, Vec<f64>)> = header.into_iter().map(|h| (h, Vec::new())).collect();
    for line in lines {
        for (c, v) in cols.iter_mut().zip(line.split(',')) {
            c.1.push(v.parse().unwrap_or_else(|e| panic!("{v}: {e}")));
        }
    }
    cols
}

fn write_fmu(dir: &Path, robot: &str, plant: &str) -> PathBuf {
    let out = dir.join(format!("{}.fmu", robot.replace('/', "_")));
    let (ok, _, err) = flexjoint(&[
        "fmu",
        "--robot",
        robot,
        "--plant",
        plant,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    out
}

/// fmpy's simulation of `fmu`, as columns.
fn fmpy(python: &Path, fmu: &Path, stop: f64, interval: f64, start: &str) -> Vec<(String, Vec<f64>)> {
    let out = Command::new(python)
        .arg(client())
        .args([
            "simulate",
            fmu.to_str().unwrap(),
            &stop.to_string(),
            &interval.to_string(),
            start,
        ])
        .output()
        .expect("python runs");
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(out.status.success(), "fmpy: {stderr}");
    columns(&stdout)
}

/// The client's JSON for `mode` (`checks`, `warnings`) on `fmu`.
fn client_json(python: &Path, mode: &str, fmu: &Path) -> serde_json::Value {
    let out = Command::new(python)
        .arg(client())
        .args([mode, fmu.to_str().unwrap()])
        .output()
        .expect("python runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The largest difference over the column's largest magnitude, worst over the state columns.
fn worst_relative(fmu: &[(String, Vec<f64>)], cli: &[(String, Vec<f64>)], n: usize) -> f64 {
    let mut worst = 0.0f64;
    for stem in ["q", "qd", "theta", "thetad"] {
        for i in 1..=n {
            let name = format!("{stem}{i}");
            let a = &fmu
                .iter()
                .find(|c| c.0 == name)
                .unwrap_or_else(|| panic!("FMU has no {name}"))
                .1;
            let b = &cli
                .iter()
                .find(|c| c.0 == name)
                .unwrap_or_else(|| panic!("CSV has no {name}"))
                .1;
            assert_eq!(a.len(), b.len(), "{name}: samples");
            let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(f64::MIN_POSITIVE);
            let e = a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            worst = worst.max(e / scale);
        }
    }
    worst
}

fn simulate(robot: &str, plant: &str, torque: &str, period: f64) -> Vec<(String, Vec<f64>)> {
    let period = period.to_string();
    let (ok, out, err) = flexjoint(&[
        "simulate",
        "--robot",
        robot,
        "--plant",
        plant,
        "--controller",
        "open-loop",
        "--torque",
        torque,
        "--no-limits",
        "--t-end",
        "1",
        "--period",
        &period,
        "--out",
        "-",
    ]);
    assert!(ok, "{err}");
    columns(&out)
}

#[test]
fn fmpy_validates_the_fmu_and_simulates_it_as_simulate_does() {
    let Some(python) = python_with("fmpy") else { return };
    let dir = tempfile::tempdir().unwrap();
    // (robot, plant, torques, communication step = simulate's period, start values): the
    // FMU's RK4 steps equal simulate's (4 a period) — scara2 and the rigid rr_vertical at the
    // default 0.25 ms, ur5 (fastest mode 6.3e4 rad/s) at 25 µs set through the FMI.
    let cases = [
        ("scara2", "ejm", "1,0.5", 1e-3, r#"{"tau1": 1.0, "tau2": 0.5}"#),
        (
            "ur5",
            "ejm",
            "5,-3,2,1,0.5,-0.2",
            1e-4,
            r#"{"tau1": 5.0, "tau2": -3.0, "tau3": 2.0, "tau4": 1.0, "tau5": 0.5, "tau6": -0.2, "step_size": 2.5e-5}"#,
        ),
        ("rr_vertical", "rigid", "3,1", 1e-3, r#"{"tau1": 3.0, "tau2": 1.0}"#),
    ];
    for (robot, plant, torque, period, start) in cases {
        let fmu = write_fmu(dir.path(), robot, plant);
        let a = fmpy(&python, &fmu, 1.0, period, start);
        let b = simulate(robot, plant, torque, period);
        let n = torque.split(',').count();
        assert_eq!(a[0].0, "time");
        assert!(
            a[0].1.iter().zip(&b[0].1).all(|(x, y)| (x - y).abs() < 1e-12),
            "{robot}: sample times"
        );
        let moved = b.iter().find(|c| c.0 == "q1").unwrap().1.last().unwrap().abs();
        assert!(moved > 1e-3, "{robot}: the arm moves under the torques ({moved} rad)");
        let e = worst_relative(&a, &b, n);
        eprintln!(
            "{robot} {plant}: {} samples, FMU vs simulate worst relative difference {e:.1e}",
            b[0].1.len()
        );
        // The issue's bound is 1e-8; the same RK4 steps on the two backends differ by
        // round-off only (measured 1e-13 to 6e-12), while splitting scara2's millisecond in 5
        // steps instead of 4 already differs by 1.8e-8: 1e-10 tells the two apart.
        assert!(e <= 1e-10, "{robot} {plant}: {e:e}");
    }
}

#[test]
fn the_fmu_parameters_are_the_table_s_fields() {
    let Some(python) = python_with("fmpy") else { return };
    let dir = tempfile::tempdir().unwrap();
    let fmu = write_fmu(dir.path(), "scara2", "industrial");
    // The same change, once through the FMI and once in a copy of the table.
    let edited = copy_description("scara2", dir.path(), "stiffer");
    let table = edited.join("transmissions.toml");
    let text = std::fs::read_to_string(&table).unwrap();
    let changed = text.replacen("stiffness = 3.0e4", "stiffness = 6.0e4", 1).replacen(
        "friction_max = 0.08",
        "friction_max = 0.5",
        1,
    );
    assert_ne!(text, changed, "the table's fields as this test expects them");
    std::fs::write(&table, changed).unwrap();
    let a = fmpy(
        &python,
        &fmu,
        1.0,
        1e-3,
        r#"{"tau1": 1.0, "tau2": 0.5, "stiffness1": 6.0e4, "friction_max1": 0.5}"#,
    );
    let b = simulate(edited.to_str().unwrap(), "industrial", "1,0.5", 1e-3);
    let e = worst_relative(&a, &b, 2);
    assert!(e <= 1e-8, "{e:e}");
    // And the change matters: the unedited description moves differently.
    let c = simulate("scara2", "industrial", "1,0.5", 1e-3);
    assert!(worst_relative(&a, &c, 2) > 1e-4);
    // The table's gravity reaches a rigid plant too.
    let tilted = copy_description("rr_vertical", dir.path(), "tilted");
    let table = tilted.join("transmissions.toml");
    let text = std::fs::read_to_string(&table).unwrap();
    assert!(!text.contains("gravity"), "rr_vertical's table sets no gravity");
    std::fs::write(&table, format!("gravity = [0.0, -4.0, -3.0]\n{text}")).unwrap();
    let fmu = write_fmu(dir.path(), tilted.to_str().unwrap(), "rigid");
    let a = fmpy(&python, &fmu, 1.0, 1e-3, r#"{"tau1": 3.0, "tau2": 1.0}"#);
    let b = simulate(tilted.to_str().unwrap(), "rigid", "3,1", 1e-3);
    let e = worst_relative(&a, &b, 2);
    assert!(e <= 1e-10, "{e:e}");
    assert!(worst_relative(&a, &simulate("rr_vertical", "rigid", "3,1", 1e-3), 2) > 1e-3);
}

#[test]
fn an_importer_s_mistakes_are_fmi2_errors_with_a_message() {
    let Some(python) = python_with("fmpy") else { return };
    let dir = tempfile::tempdir().unwrap();
    let fmu = write_fmu(dir.path(), "scara2", "industrial");
    let v = client_json(&python, "checks", &fmu);
    for key in [
        "bad_stiffness",
        "nan_torque",
        "unknown_reference",
        "step_before_init",
        "fixed_after_init",
        "wrong_time",
        "diverge",
        "after_divergence",
    ] {
        assert_eq!(v[key], "error", "{key}: {v}");
    }
    assert_eq!(v["wrong_guid"], "refused");
    assert_eq!(v["retuned"], "ok");
    // A refused value leaves the parameter as it was (the table's 3.0e4).
    assert_eq!(v["stiffness1_after_refusal"], 3.0e4);
    // Exact restarts: a saved state, in memory or serialized, steps to the same bits.
    let r = &v["restart"];
    assert_eq!(r[0], r[1]);
    assert_eq!(r[0], r[2]);
    let messages: Vec<&str> = v["messages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m.as_str().unwrap())
        .collect();
    for expected in [
        "fmi2SetReal: stiffness1 = -1: must be positive",
        "fmi2SetReal: tau1 = NaN: must be finite",
        "fmi2GetReal: value reference 100000 is not a variable of this FMU",
        "fmi2SetReal: q1_start is a fixed parameter; it cannot be set after fmi2ExitInitializationMode",
        "fmi2DoStep: doStep at t = 0.5 s, but the FMU is at t = 0 s",
        "the GUID {00000000-0000-0000-0000-000000000000} is not this FMU's",
    ] {
        assert!(
            messages.iter().any(|m| m.contains(expected)),
            "no message '{expected}' in {messages:?}"
        );
    }
}

#[test]
fn the_fmu_archive_is_deterministic_and_written_safely() {
    let dir = tempfile::tempdir().unwrap();
    let a = write_fmu(dir.path(), "scara2", "ejm");
    let first = std::fs::read(&a).unwrap();
    let (ok, _, err) = flexjoint(&[
        "fmu",
        "--robot",
        "scara2",
        "--plant",
        "ejm",
        "--out",
        a.to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("exists; pass --force"), "{err}");
    let (ok, _, err) = flexjoint(&[
        "fmu",
        "--robot",
        "scara2",
        "--plant",
        "ejm",
        "--out",
        a.to_str().unwrap(),
        "--force",
    ]);
    assert!(ok, "{err}");
    assert_eq!(std::fs::read(&a).unwrap(), first, "the same inputs give the same bytes");
    // A zip: the end-of-central-directory record lists the five entries.
    let eocd = &first[first.len() - 22..];
    assert_eq!(&eocd[..4], &[0x50, 0x4b, 0x05, 0x06]);
    assert_eq!(u16::from_le_bytes([eocd[10], eocd[11]]), 5);
    // An elastic plant needs the table; a bare URDF gets a rigid FMU only.
    let bare = dir.path().join("bare");
    std::fs::create_dir(&bare).unwrap();
    std::fs::copy(
        copy_description("scara2", dir.path(), "s").join("robot.urdf"),
        bare.join("robot.urdf"),
    )
    .unwrap();
    let out = dir.path().join("bare.fmu");
    let (ok, _, err) = flexjoint(&[
        "fmu",
        "--robot",
        bare.to_str().unwrap(),
        "--plant",
        "elastic",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("no transmission table") && !out.exists(), "{err}");
    let (ok, _, err) = flexjoint(&[
        "fmu",
        "--robot",
        bare.to_str().unwrap(),
        "--plant",
        "rigid",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok && out.exists(), "{err}");
}

#[test]
fn the_loader_s_warnings_reach_the_importer_s_logger() {
    let Some(python) = python_with("fmpy") else { return };
    let dir = tempfile::tempdir().unwrap();
    // An inertia that breaks the triangle inequality (ixx > iyy + izz): kept, with a warning.
    let arm = copy_description("rr_vertical", dir.path(), "odd");
    let urdf = arm.join("robot.urdf");
    let text = std::fs::read_to_string(&urdf).unwrap();
    let odd = r#"<inertia ixx="0.002" ixy="0" ixz="0" iyy="0.09" iyz="0" izz="0.09"/>"#;
    assert!(text.contains(odd));
    std::fs::write(
        &urdf,
        text.replacen(
            odd,
            r#"<inertia ixx="0.3" ixy="0" ixz="0" iyy="0.09" iyz="0" izz="0.09"/>"#,
            1,
        ),
    )
    .unwrap();
    let fmu = write_fmu(dir.path(), arm.to_str().unwrap(), "elastic");
    let v = client_json(&python, "warnings", &fmu);
    let warned = v.as_array().unwrap().iter().any(|m| {
        m[0] == 1
            && m[1].as_str().unwrap().contains("robot.urdf:")
            && m[1].as_str().unwrap().contains("triangle inequality")
    });
    assert!(warned, "{v}");
}
