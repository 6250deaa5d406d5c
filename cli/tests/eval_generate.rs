//! `flexjoint eval` and `flexjoint generate` from the command line.

use serde_json::Value;

mod common;
use common::flexjoint;

fn eval(backend: &str) -> Value {
    let (ok, out, err) = flexjoint(&[
        "eval",
        "--robot",
        "ur5",
        "--q",
        "0.1,-0.4,0.8,0.3,-1.2,0.5",
        "--qd",
        "0.5,-0.3,0.2,1.0,-0.7,0.4",
        "--backend",
        backend,
    ]);
    assert!(ok, "{err}");
    serde_json::from_str(&out).expect("JSON")
}

fn numbers(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(numbers).collect(),
        // A complex number, {re, im}.
        Value::Object(o) => o.values().flat_map(numbers).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap()],
        other => panic!("not numeric: {other}"),
    }
}

#[test]
fn three_backends_agree_on_m_g_n() {
    let (gen_, sym, num) = (eval("generated"), eval("symbolic"), eval("numeric"));
    assert_eq!(gen_["joints"][0], "shoulder_pan_joint");
    for key in ["M", "g", "n"] {
        let (a, b, c) = (numbers(&gen_[key]), numbers(&sym[key]), numbers(&num[key]));
        let scale = c.iter().map(|x| x.abs()).fold(0.0, f64::max);
        for ((x, y), z) in a.iter().zip(&b).zip(&c) {
            assert!(
                (x - z).abs() <= 1e-10 * scale && (y - z).abs() <= 1e-10 * scale,
                "{key}: {x} {y} {z}"
            );
        }
    }
    for key in ["C", "christoffel", "M_dot", "M_ddot", "n_dot", "n_ddot"] {
        assert_eq!(numbers(&gen_[key]).len(), numbers(&sym[key]).len(), "{key}");
        assert!(num[key].is_null(), "numeric backend has no {key}");
    }
    assert_eq!(numbers(&gen_["christoffel"]).len(), 216);
}

/// Every quantity of the table, C(q, q̇) v and d²/dt² [M q̈ + n] included (`--v`, `--q4`):
/// the compiled and symbolic backends agree; C v is the printed C times v, and U is the
/// numeric reference's.
#[test]
fn eval_prints_the_whole_table() {
    let run = |backend: &str| -> Value {
        let (ok, out, err) = flexjoint(&[
            "eval",
            "--robot",
            "rr_vertical",
            "--q",
            "0.3,0.5",
            "--qd",
            "0.7,-0.2",
            "--qdd",
            "1,2",
            "--q3",
            "-1,0.5",
            "--q4",
            "3,-2",
            "--v",
            "0.4,-0.9",
            "--backend",
            backend,
        ]);
        assert!(ok, "{err}");
        serde_json::from_str(&out).unwrap()
    };
    let (gen_, sym, num) = (run("compiled"), run("symbolic"), run("numeric"));
    for key in [
        "M",
        "christoffel",
        "C",
        "g",
        "U",
        "n",
        "M_dot",
        "M_ddot",
        "n_dot",
        "n_ddot",
        "id_dot",
        "id_ddot",
        "C_v",
        "dg_dq",
    ] {
        let (a, b) = (numbers(&gen_[key]), numbers(&sym[key]));
        assert!(!a.is_empty() && a.len() == b.len(), "{key}: {a:?} {b:?}");
        let scale = a.iter().map(|x| x.abs()).fold(1.0, f64::max);
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() <= 1e-10 * scale, "{key}: compiled {x} vs symbolic {y}");
        }
    }
    let (c, cv) = (numbers(&gen_["C"]), numbers(&gen_["C_v"]));
    let v = [0.4, -0.9];
    for i in 0..2 {
        let by_c = c[2 * i] * v[0] + c[2 * i + 1] * v[1];
        assert!((cv[i] - by_c).abs() <= 1e-12 * by_c.abs().max(1.0), "C v {cv:?} vs C·v");
    }
    let (u, un) = (numbers(&gen_["U"]), numbers(&num["U"]));
    assert!(
        (u[0] - un[0]).abs() <= 1e-10 * un[0].abs().max(1.0),
        "U {u:?} vs numeric {un:?}"
    );
    assert!(num["C_v"].is_null() && num["dg_dq"].is_null());
}

#[test]
fn bad_numbers_and_counts_are_errors() {
    let (ok, _, err) = flexjoint(&["eval", "--robot", "scara2", "--q", "0.1,abc"]);
    assert!(!ok && err.contains("--q: `abc` is not a number"), "{err}");
    let (ok, _, err) = flexjoint(&["eval", "--robot", "scara2", "--q", "0.1"]);
    assert!(
        !ok && err.contains("--q has 1 value(s); expected 2 (one per joint; the robot has 2)"),
        "{err}"
    );
    let (ok, _, err) = flexjoint(&["eval", "--robot", "scara2", "--q", "0,0", "--backend", "magic"]);
    assert!(!ok && err.contains("invalid value 'magic' for '--backend"), "{err}");
}

#[test]
fn a_bare_urdf_runs_on_the_run_time_backend() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("pendulum.urdf");
    std::fs::write(
        &p,
        r#"<robot name="p"><link name="b"/><joint name="j" type="continuous"><parent link="b"/><child link="l"/><axis xyz="0 1 0"/></joint>
        <link name="l"><inertial><origin xyz="1 0 0"/><mass value="2"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link></robot>"#,
    )
    .unwrap();
    let (ok, out, err) = flexjoint(&["eval", "--urdf", p.to_str().unwrap(), "--q", "0.3"]);
    assert!(ok, "{err}");
    assert!(err.contains("backend: runtime"), "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["backend"], "runtime");
    // Point mass 2 kg at 1 m: M = 2, g = −m g₀ l cos q (rotation about +y lowers +x).
    assert!((numbers(&v["M"])[0] - 2.0).abs() < 1e-12);
    assert!((numbers(&v["g"])[0] + 2.0 * 9.81 * 0.3f64.cos()).abs() < 1e-12);
    let (ok, out, err) = flexjoint(&[
        "eval",
        "--urdf",
        p.to_str().unwrap(),
        "--q",
        "0.3",
        "--backend",
        "symbolic",
    ]);
    assert!(ok, "{err}");
    let s: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(numbers(&s["M"]), numbers(&v["M"]));
    let (ok, _, err) = flexjoint(&[
        "eval",
        "--urdf",
        p.to_str().unwrap(),
        "--q",
        "0.3",
        "--backend",
        "generated",
    ]);
    assert!(
        !ok && err.contains("has no compiled code (it is not a built-in robot)"),
        "{err}"
    );
}

#[test]
fn generate_writes_a_crate_and_refuses_to_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("scara2-dyn");
    let (ok, _, err) = flexjoint(&["generate", "--robot", "scara2", "--out", out.to_str().unwrap()]);
    assert!(ok, "{err}");
    let lib = std::fs::read_to_string(out.join("src/lib.rs")).unwrap();
    assert!(
        lib.contains("pub fn mass_matrix(q: &[f64; 2]) -> [[f64; 2]; 2]"),
        "{lib}"
    );
    assert!(out.join("Cargo.toml").is_file() && out.join("README.md").is_file());
    std::fs::write(out.join("mine.txt"), "user data").unwrap();
    let (ok, _, err) = flexjoint(&["generate", "--robot", "scara2", "--out", out.to_str().unwrap()]);
    assert!(!ok && err.contains("is not empty; pass --force"), "{err}");
    assert_eq!(std::fs::read_to_string(out.join("mine.txt")).unwrap(), "user data");
}

#[test]
fn fl_prints_tau_qdd_q3_and_simulate_writes_csv() {
    let (ok, out, err) = flexjoint(&[
        "fl",
        "--robot",
        "rr_vertical",
        "--law",
        "ejm",
        "--q",
        "0.1,-0.2",
        "--theta",
        "0.1,-0.19",
        "--v",
        "1,2",
    ]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(numbers(&v["q3"]), vec![1.0, 2.0], "degree-3 law: q3 is the commanded v");
    assert_eq!(numbers(&v["tau"]).len(), 2);
    let (ok, _, err) = flexjoint(&["fl", "--robot", "scara2", "--law", "magic", "--q", "0,0", "--v", "0,0"]);
    assert!(
        !ok && err.contains("invalid value 'magic' for '--law <LAW>'") && err.contains("direct-damped"),
        "{err}"
    );

    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("traj.csv");
    let c = csv.to_str().unwrap();
    let args = [
        "simulate",
        "--robot",
        "scara2",
        "--plant",
        "elastic",
        "--reference",
        "poly",
        "--target",
        "0.5,-0.3",
        "--t-end",
        "1.5",
        "--out",
        c,
    ];
    let (ok, _, err) = flexjoint(&args);
    assert!(ok, "{err}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t_s,q1_rad,q2_rad,qd1_rad_s,qd2_rad_s,theta1_rad,theta2_rad,thetad1_rad_s,thetad2_rad_s,tau1_Nm,tau2_Nm"
    );
    let last: Vec<f64> = lines.last().unwrap().split(',').map(|x| x.parse().unwrap()).collect();
    assert!(
        (last[0] - 1.5).abs() < 1e-9 && (last[1] - 0.5).abs() < 1e-3 && (last[2] + 0.3).abs() < 1e-3,
        "{last:?}"
    );
    let (ok, _, err) = flexjoint(&args);
    assert!(!ok && err.contains("exists; pass --force"), "{err}");
}

#[test]
fn tf_and_analyze_print_the_documented_shapes() {
    let (ok, out, err) = flexjoint(&[
        "tf", "--robot", "scara2", "--q0", "0.2,-0.4", "--output", "theta", "--omega", "1,10,100",
    ]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["den"][0].as_f64(), Some(1.0), "monic");
    assert_eq!(v["num"].as_array().unwrap().len(), 2);
    assert_eq!(v["freq"].as_array().unwrap().len(), 3);
    assert_eq!(v["freq"][1]["omega"].as_f64(), Some(10.0));
    assert_eq!(numbers(&v["freq"][0]["G"]).len(), 8);

    let (ok, out, err) = flexjoint(&[
        "analyze",
        "--robot",
        "scara2",
        "--q0",
        "0,0",
        "--decoupler",
        "ideal",
        "--points",
        "5",
    ]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let pts = v["points"].as_array().unwrap();
    assert_eq!(pts.len(), 5);
    for p in pts {
        assert!(
            p["rga_number"].as_f64().unwrap() < 1e-9,
            "ideal decoupling: RGA-number ≈ 0: {p}"
        );
    }
    let (ok, out, err) = flexjoint(&[
        "analyze",
        "--robot",
        "ur5",
        "--q0",
        "0,0.3,0.5,0,0,0",
        "--pair",
        "2,3",
        "--format",
        "csv",
        "--points",
        "3",
    ]);
    assert!(ok, "{err}");
    assert!(out.starts_with("quantity,index,value,unit\n"), "{out}");
    // Per point: ω, 4 complex RGA entries (re, im), the RGA-number, 2 radii, 2 ratios: 14 rows.
    assert_eq!(
        out.lines().filter(|l| l.starts_with("points.")).count(),
        3 * 14,
        "{out}"
    );

    let (ok, _, err) = flexjoint(&["tf", "--robot", "scara2", "--q0", "0,0", "--pair", "1,3"]);
    assert!(
        !ok && err.contains("--pair 1,3: two different joint numbers from 1 to 2"),
        "{err}"
    );
    let (ok, _, err) = flexjoint(&["analyze", "--robot", "scara2", "--q0", "0,0", "--decoupler", "magic"]);
    assert!(
        !ok && err.contains("invalid value 'magic' for '--decoupler <DECOUPLER>'") && err.contains("simplified4"),
        "{err}"
    );
}

#[test]
fn a_failed_generation_leaves_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    let desc = dir.path().join("broken");
    std::fs::create_dir_all(&desc).unwrap();
    std::fs::write(desc.join("robot.urdf"), "<robot name=\"b\"><link name=\"a\"/><joint name=\"j\" type=\"continuous\"><parent link=\"a\"/><child link=\"zz\"/></joint></robot>").unwrap();
    let out = dir.path().join("out");
    let (ok, _, err) = flexjoint(&[
        "generate",
        "--robot",
        desc.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("unknown link `zz`"), "{err}");
    assert!(!out.exists(), "no half-written crate");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name())
        .collect();
    assert_eq!(leftovers.len(), 1, "only the description folder remains: {leftovers:?}");
}

#[test]
fn a_changed_built_in_runs_on_the_run_time_backend() {
    // A folder named scara2 whose description differs from the one the built-in code came from.
    let dir = tempfile::tempdir().unwrap();
    let desc = dir.path().join("scara2");
    std::fs::create_dir_all(&desc).unwrap();
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../robot-descriptions/scara2");
    let urdf = std::fs::read_to_string(src.join("robot.urdf"))
        .unwrap()
        .replace(r#"<mass value="6.0"/>"#, r#"<mass value="6.5"/>"#);
    std::fs::write(desc.join("robot.urdf"), urdf).unwrap();
    std::fs::copy(src.join("transmissions.toml"), desc.join("transmissions.toml")).unwrap();
    let d = desc.to_str().unwrap();
    // Not an error: a user description, on the run-time backend.
    let (ok, out, err) = flexjoint(&["eval", "--robot", d, "--q", "0,0"]);
    assert!(ok && err.contains("backend: runtime"), "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    // m22 grows with the heavier link: 0.376 + 0.5·0.15² + the shift of the merged COM.
    assert!(numbers(&v["M"])[3] > 0.376 + 0.01, "{out}");
    let (ok, out, err) = flexjoint(&["eval", "--robot", d, "--q", "0,0", "--backend", "symbolic"]);
    assert!(ok, "{err}");
    let s: Value = serde_json::from_str(&out).unwrap();
    assert!(rel(&numbers(&s["M"]), &numbers(&v["M"])) < 1e-14);
    // Asking for the compiled code is refused: it was built from another version.
    let (ok, _, err) = flexjoint(&[
        "fl",
        "--robot",
        d,
        "--law",
        "elastic",
        "--q",
        "0,0",
        "--v",
        "0,0",
        "--backend",
        "compiled",
    ]);
    assert!(
        !ok && err.contains("was made from another version of this description"),
        "{err}"
    );
}

fn rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
}

#[test]
fn generate_check_and_diff_compare_the_committed_crate_with_the_description() {
    let dir = tempfile::tempdir().unwrap();
    let desc = common::copy_description("scara2", dir.path(), "my_arm");
    let out = dir.path().join("my-arm-dynamics");
    let (d, o) = (desc.to_str().unwrap(), out.to_str().unwrap());
    let (ok, _, err) = flexjoint(&["generate", "--robot", d, "--out", o]);
    assert!(ok, "{err}");
    // The regeneration command the crate prints works from its own folder.
    let manifest = std::fs::read_to_string(out.join("Cargo.toml")).unwrap();
    assert!(manifest.contains("--robot ../my_arm --out . --check"), "{manifest}");
    let run = common::flexjoint_in(&out, &["generate", "--robot", "../my_arm", "--out", ".", "--check"]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(run.stdout.is_empty(), "no diff when up to date");
    // An edit of the committed crate, and a changed description: both are differences.
    let lib = out.join("src/lib.rs");
    let text = std::fs::read_to_string(&lib).unwrap();
    std::fs::write(
        &lib,
        text.replacen("pub const DOF: usize = 2;", "pub const DOF: usize = 3;", 1),
    )
    .unwrap();
    let (ok, diff, err) = flexjoint(&["generate", "--robot", d, "--out", o, "--check"]);
    assert!(
        !ok && err.contains("src/lib.rs") && err.contains("regenerate with --force"),
        "{err}"
    );
    assert!(
        diff.contains("--- a/src/lib.rs")
            && diff.contains("+++ b/src/lib.rs")
            && diff.contains("-    pub const DOF: usize = 3;")
            && diff.contains("+    pub const DOF: usize = 2;"),
        "{diff}"
    );
    let (ok, diff2, err) = flexjoint(&["generate", "--robot", d, "--out", o, "--diff"]);
    assert!(ok && diff2 == diff, "--diff prints the same and does not fail: {err}");
    assert_eq!(
        std::fs::read_to_string(&lib).unwrap().matches("DOF: usize = 3").count(),
        1,
        "nothing written"
    );
    // With a dependency instead of the vendored interface, the vendored files would go.
    let (ok, diff, _) = flexjoint(&[
        "generate",
        "--robot",
        d,
        "--out",
        o,
        "--diff",
        "--support-dependency",
        "0.1",
    ]);
    assert!(ok && diff.contains("--- a/src/support/mod.rs\n+++ /dev/null"), "{diff}");
    // A mass edit of the description: the committed crate is stale, with the diff.
    std::fs::write(&lib, &text).unwrap();
    let (ok, _, err) = flexjoint(&["generate", "--robot", d, "--out", o, "--check"]);
    assert!(ok, "the restored crate is current again: {err}");
    let urdf = desc.join("robot.urdf");
    let edited = std::fs::read_to_string(&urdf)
        .unwrap()
        .replace(r#"<mass value="6.0"/>"#, r#"<mass value="6.5"/>"#);
    assert!(edited.contains(r#"<mass value="6.5"/>"#));
    std::fs::write(&urdf, edited).unwrap();
    let (ok, diff, err) = flexjoint(&["generate", "--robot", d, "--out", o, "--check"]);
    assert!(!ok && err.contains("src/lib.rs"), "{err}");
    assert!(
        diff.contains("MODEL_FINGERPRINT") && diff.lines().filter(|l| l.starts_with('+')).count() > 3,
        "{diff}"
    );
    // A missing crate: every file is new.
    let (ok, diff, _) = flexjoint(&[
        "generate",
        "--robot",
        d,
        "--out",
        dir.path().join("none").to_str().unwrap(),
        "--check",
    ]);
    assert!(!ok && diff.contains("--- /dev/null\n+++ b/Cargo.toml"), "{diff}");
    assert!(!dir.path().join("none").exists());
}
