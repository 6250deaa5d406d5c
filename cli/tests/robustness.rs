//! Hostile values from the command line: errors naming what is wrong, never a panic, never
//! unbounded memory, never a non-finite number printed as a result.

mod common;
use common::{copy_description, flexjoint, flexjoint_in};
use serde_json::Value;

fn refused(args: &[&str], expected: &str) {
    let (ok, out, err) = flexjoint(args);
    assert!(!ok, "{args:?} should fail; printed {out}");
    assert!(err.contains(expected), "{args:?}: expected `{expected}` in `{err}`");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn size_flags_are_bounded_before_anything_is_allocated() {
    for points in ["18446744073709551615", "1000000000"] {
        let (ok, _, err) = flexjoint(&["analyze", "--robot", "scara2", "--q0", "0,0", "--points", points]);
        assert!(!ok && !err.contains("panicked"), "{err}");
    }
    refused(
        &["analyze", "--robot", "scara2", "--q0", "0,0", "--points", "1000000000"],
        "'--points <POINTS>': at most 100000",
    );
    refused(
        &["analyze", "--robot", "scara2", "--q0", "0,0", "--omega-max", "inf"],
        "'--omega-max <OMEGA_MAX>': not a finite number",
    );
    let tmp = tempfile::tempdir().unwrap();
    for (t_end, expected) in [
        ("inf", "'--t-end <T_END>': not a finite number"),
        (
            "1e9",
            "--t-end 1000000000 s at --rate 1000 Hz is 1e12 control periods; at most 1e8 per run",
        ),
    ] {
        let o = flexjoint_in(
            tmp.path(),
            &[
                "simulate", "--robot", "scara2", "--plant", "ejm", "--t-end", t_end, "--out", "x.csv",
            ],
        );
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(expected), "{err}");
        assert!(!tmp.path().join("x.csv").exists());
    }
}

#[test]
fn overflowing_results_are_errors_naming_the_entry_and_the_inputs() {
    refused(
        &[
            "fl", "--robot", "scara2", "--law", "elastic", "--q", "0,0", "--qd", "1e160,0", "--v", "0,0",
        ],
        "is not finite (±∞ or NaN): the result overflows f64 arithmetic at --q 0,0 --qd 1e160,0",
    );
    refused(
        &["eval", "--robot", "scara2", "--q", "0,0", "--qd", "1e200,1e200"],
        "--qd 1e200,1e200",
    );
    refused(
        &[
            "eval",
            "--robot",
            "scara2",
            "--q",
            "0,0",
            "--qd",
            "1e200,1e200",
            "--backend",
            "symbolic",
        ],
        "is not finite",
    );
    // At 1e-310 rad/s G ~ 1/s overflows: the metrics are refused in the CSV too.
    refused(
        &[
            "analyze",
            "--robot",
            "scara2",
            "--q0",
            "0,0",
            "--omega-min",
            "1e-310",
            "--omega-max",
            "1e-300",
            "--points",
            "3",
            "--format",
            "csv",
        ],
        "ω = 1e-310 rad/s: a metric of G·D is not finite",
    );
    // G(j0) is a pole (no stiffness to ground): an error, not `null`.
    refused(
        &["tf", "--robot", "scara2", "--q0", "0,0", "--omega", "0"],
        "freq[0].G[0][0]",
    );
}

fn tf(output: &str, omegas: &str) -> Value {
    let (ok, out, err) = flexjoint(&[
        "tf", "--robot", "scara2", "--q0", "0.3,0.7", "--output", output, "--omega", omegas,
    ]);
    assert!(ok, "{err}");
    serde_json::from_str(&out).unwrap()
}

fn magnitudes(v: &Value) -> Vec<f64> {
    v["freq"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            let c = &f["G"][0][0];
            c["re"].as_f64().unwrap().hypot(c["im"].as_f64().unwrap())
        })
        .collect()
}

#[test]
fn extreme_frequencies_give_the_finite_values_of_the_power_law() {
    // Far below and above every pole and zero, |G| follows a power law in ω, so the middle
    // of three log-spaced points is the geometric mean of the outer two.
    let mut checked = 0;
    for output in ["q", "qd", "theta", "thetad"] {
        for omegas in ["1e-100,1e-150,1e-200", "1e10,1e20,1e30"] {
            let v = tf(output, omegas);
            let m = magnitudes(&v);
            if m.iter().any(|x| !x.is_finite() || *x == 0.0) {
                continue; // a true value below f64's range is reported as an error elsewhere
            }
            let mean = (m[0].ln() + m[2].ln()) / 2.0;
            assert!((m[1].ln() - mean).abs() < 1e-9, "{output} {omegas}: {m:?}");
            checked += 1;
        }
    }
    // Values below f64's range are skipped above; most cases must have been checked.
    assert!(checked >= 6, "only {checked} of 8 cases checked");
    // G_q ~ 1/s at low frequency: 1e200-ish at 1e-200 rad/s, finite, where the naive
    // quotient of the polynomials underflows to 0/0; s·G tends to a constant.
    let g = magnitudes(&tf("q", "1e-200"))[0];
    assert!(g.is_finite() && g > 1e150, "{g}");
    let v = magnitudes(&tf("qd", "1e-100,1e-200"));
    assert!((v[0] - v[1]).abs() <= 1e-12 * v[0] && v[0] > 0.0, "{v:?}");
}

#[test]
fn velocity_outputs_cancel_the_common_factor_s() {
    let den = |output: &str| -> Vec<f64> {
        tf(output, "1")["den"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let (q, qd) = (den("q"), den("qd"));
    assert_eq!(q.last(), Some(&0.0), "G_q has a pole at 0: {q:?}");
    assert_eq!(qd.len(), q.len() - 1, "{q:?} vs {qd:?}");
    assert_eq!(&q[..qd.len()], &qd[..]);
}

/// A chain of `n` joints with a table, written as a description folder.
fn chain(dir: &std::path::Path, n: usize) -> std::path::PathBuf {
    let d = dir.join(format!("chain{n}"));
    std::fs::create_dir_all(&d).unwrap();
    let mut u = String::from("<robot name=\"c\"><link name=\"l0\"/>\n");
    for k in 1..=n {
        u += &format!(
            "<joint name=\"j{k}\" type=\"continuous\"><parent link=\"l{}\"/><child link=\"l{k}\"/><origin xyz=\"0.1 0 0\" rpy=\"0.1 0.2 0\"/><axis xyz=\"0 0 1\"/></joint>\n<link name=\"l{k}\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\n",
            k - 1
        );
    }
    std::fs::write(d.join("robot.urdf"), u + "</robot>").unwrap();
    d
}

#[test]
fn generation_has_a_documented_limit_that_fails_before_memory_runs_out() {
    let tmp = tempfile::tempdir().unwrap();
    let d = chain(tmp.path(), 200);
    let dir = d.to_str().unwrap();
    refused(
        &[
            "generate",
            "--robot",
            dir,
            "--out",
            tmp.path().join("out").to_str().unwrap(),
        ],
        "has 200 joints; the symbolic derivation supports at most 24",
    );
    let q = vec!["0.1"; 200].join(",");
    refused(
        &["eval", "--robot", dir, "--q", &q, "--backend", "symbolic"],
        "at most 24",
    );
    let (ok, out, err) = flexjoint(&["eval", "--robot", dir, "--q", &q, "--backend", "numeric"]);
    assert!(ok, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["M"].as_array().unwrap().len(), 200);
}

#[test]
fn names_reach_the_generated_crate_only_escaped() {
    let tmp = tempfile::tempdir().unwrap();
    // A parent folder whose name tries to open a TOML table, and a joint whose name holds a
    // newline and Rust code.
    let parent = tmp.path().join("evil\n[dependencies]\nserde = \"1\"\n#");
    let d = copy_description("scara2", &parent, "myarm");
    let urdf = std::fs::read_to_string(d.join("robot.urdf")).unwrap();
    let evil = "joint1*/&#10;pub fn injected() {}&#10;/*";
    std::fs::write(
        d.join("robot.urdf"),
        urdf.replace("name=\"joint1\"", &format!("name=\"{evil}\"")),
    )
    .unwrap();
    let table = std::fs::read_to_string(d.join("transmissions.toml")).unwrap();
    std::fs::write(
        d.join("transmissions.toml"),
        table.replace("[joints.joint1]", "[joints.\"joint1*/\\npub fn injected() {}\\n/*\"]"),
    )
    .unwrap();
    let out = tmp.path().join("crate");
    let (ok, _, err) = flexjoint(&[
        "generate",
        "--robot",
        d.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let lib = std::fs::read_to_string(out.join("src/lib.rs")).unwrap();
    assert!(
        !lib.lines().any(|l| l.trim_start().starts_with("pub fn injected")),
        "injected code"
    );
    // The name stays whole only inside string literals; in comments `*/` is broken up.
    for l in lib.lines().filter(|l| l.contains("joint1*/")) {
        assert!(l.contains("\"joint1*/"), "a name closed a comment: {l}");
    }
    let cargo = std::fs::read_to_string(out.join("Cargo.toml")).unwrap();
    let manifest: toml::Table = toml::from_str(&cargo).unwrap();
    let deps = manifest["dependencies"].as_table().unwrap();
    assert_eq!(deps.keys().collect::<Vec<_>>(), ["libm"], "{cargo}");
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(!readme.lines().any(|l| l.starts_with("pub fn injected")));
}

#[test]
fn package_names_are_valid_or_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let d = copy_description("scara2", tmp.path(), "_arm");
    let out = tmp.path().join("c1");
    let (ok, _, err) = flexjoint(&[
        "generate",
        "--robot",
        d.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let cargo: toml::Table = toml::from_str(&std::fs::read_to_string(out.join("Cargo.toml")).unwrap()).unwrap();
    assert_eq!(cargo["package"]["name"].as_str(), Some("arm-dynamics"));

    let out2 = tmp.path().join("c2");
    let (ok, _, err) = flexjoint(&[
        "generate",
        "--robot",
        "scara2",
        "--out",
        out2.to_str().unwrap(),
        "--name",
        "my-scara",
        "--support-dependency",
        "0.1",
    ]);
    assert!(ok, "{err}");
    let cargo: toml::Table = toml::from_str(&std::fs::read_to_string(out2.join("Cargo.toml")).unwrap()).unwrap();
    assert_eq!(cargo["package"]["name"].as_str(), Some("my-scara"));
    assert_eq!(
        cargo["dependencies"]["flexjoint-generated"]["version"].as_str(),
        Some("0.1")
    );

    let o = tmp.path().join("c3").to_str().unwrap().to_string();
    refused(
        &["generate", "--robot", "scara2", "--out", &o, "--name", "bad name"],
        "choose one with --name",
    );
    refused(
        &["generate", "--robot", "scara2", "--out", &o, "--name", "fn"],
        "not a Rust keyword",
    );
    refused(
        &[
            "generate",
            "--robot",
            "scara2",
            "--out",
            &o,
            "--support-dependency",
            "path = \"x\" ]",
        ],
        "is not the body of a TOML inline table",
    );
    assert!(!tmp.path().join("c3").exists());
}

#[test]
fn an_overflowing_table_is_a_model_error_not_a_panic() {
    let tmp = tempfile::tempdir().unwrap();
    let d = copy_description("scara2", tmp.path(), "big");
    let t = std::fs::read_to_string(d.join("transmissions.toml")).unwrap();
    std::fs::write(
        d.join("transmissions.toml"),
        t.replacen("gear_ratio = 100.0", "gear_ratio = 1e200", 1),
    )
    .unwrap();
    refused(
        &[
            "generate",
            "--robot",
            d.to_str().unwrap(),
            "--out",
            tmp.path().join("o").to_str().unwrap(),
        ],
        "`gear_ratio` = 1e200: exceeds the supported magnitude",
    );
}
