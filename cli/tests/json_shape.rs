//! The JSON every command prints: compact by default, indented with --pretty, its inputs and
//! units echoed, complex numbers as {re, im}; and the command line's conventions (negative
//! numbers without `=`, `-` as stdout, warnings for configurations outside the URDF limits).

mod common;
use common::flexjoint;
use serde_json::Value;

fn json(args: &[&str]) -> (String, Value, String) {
    let (ok, out, err) = flexjoint(args);
    assert!(ok, "{args:?}: {err}");
    let v: Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{args:?}: {e}: {out}"));
    (out, v, err)
}

#[test]
fn every_json_command_echoes_its_inputs_and_units_compactly() {
    let cases: [&[&str]; 4] = [
        &["eval", "--robot", "scara2", "--q", "0.1,-0.2", "--qd", "0.3,0"],
        &[
            "fl", "--robot", "scara2", "--law", "ejm", "--q", "0.1,-0.2", "--v", "1,0",
        ],
        &["tf", "--robot", "scara2", "--q", "0,0.5", "--omega", "1,10"],
        &[
            "analyze",
            "--robot",
            "scara2",
            "--q",
            "0,0.5",
            "--decoupler",
            "simplified",
            "--points",
            "3",
        ],
    ];
    for args in cases {
        let (text, v, _) = json(args);
        assert_eq!(text.trim_end().lines().count(), 1, "{args:?}: compact, one line");
        assert_eq!(v["inputs"]["robot"], "scara2", "{args:?}");
        assert!(v["inputs"]["q"].is_array(), "{args:?}: {v}");
        assert!(v["units"].is_object(), "{args:?}");
        // --pretty: the same value, indented.
        let mut pretty: Vec<&str> = args.to_vec();
        pretty.push("--pretty");
        let (text, w, _) = json(&pretty);
        assert!(text.lines().count() > 5, "{args:?}");
        assert_eq!(v, w, "{args:?}");
    }
    // Complex numbers are objects {re, im}.
    let (_, v, _) = json(cases[2]);
    let g = &v["freq"][0]["G"][0][0];
    assert!(g["re"].is_f64() && g["im"].is_f64(), "{g}");
    let (_, v, _) = json(cases[3]);
    let l = &v["points"][0]["rga"][0][0];
    assert!(l["re"].is_f64() && l["im"].is_f64(), "{l}");
    // The eval echo is the state used: the velocity given, zeros for the rest.
    let (_, v, _) = json(cases[0]);
    assert_eq!(v["inputs"]["qd"], serde_json::json!([0.3, 0.0]));
    assert_eq!(v["inputs"]["q3"], serde_json::json!([0.0, 0.0]));
}

#[test]
fn negative_numbers_need_no_equals_sign_and_q0_is_an_alias_of_q() {
    let (_, v, _) = json(&[
        "analyze",
        "--robot",
        "scara2",
        "--q",
        "0,0",
        "--omega-min",
        "0.5",
        "--omega-max",
        "5",
        "--points",
        "2",
    ]);
    assert_eq!(v["points"].as_array().unwrap().len(), 2);
    // A negative value is parsed as a value, and refused for what it is.
    let (ok, _, err) = flexjoint(&["analyze", "--robot", "scara2", "--q", "0,0", "--omega-min", "-1"]);
    assert!(
        !ok && !err.contains("unexpected argument") && err.contains("'--omega-min <OMEGA_MIN>': must be > 0 rad/s"),
        "{err}"
    );
    let (_, a, _) = json(&["tf", "--robot", "scara2", "--q", "-0.5,0.25"]);
    let (_, b, _) = json(&["tf", "--robot", "scara2", "--q0", "-0.5,0.25"]);
    assert_eq!(a["den"], b["den"]);
    let (ok, _, err) = flexjoint(&[
        "simulate", "--robot", "scara2", "--plant", "ejm", "--t-end", "0.01", "--target", "-0.1,0.2", "--out", "-",
    ]);
    assert!(ok, "{err}");
}

#[test]
fn simulate_writes_to_stdout_for_a_dash_and_takes_a_period_or_a_rate() {
    let (ok, out, err) = flexjoint(&[
        "simulate", "--robot", "scara2", "--plant", "ejm", "--t-end", "0.01", "--out", "-",
    ]);
    assert!(ok, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert!(lines[0].starts_with("t_s,q1_rad,q2_rad,"), "{}", lines[0]);
    // 0.01 s at 1 kHz: 11 samples.
    assert_eq!(lines.len(), 12);
    assert!(!std::path::Path::new("-").exists(), "no file named -");
    let (ok, out, err) = flexjoint(&[
        "simulate", "--robot", "scara2", "--plant", "ejm", "--t-end", "0.01", "--period", "0.002", "--out", "-",
    ]);
    assert!(ok, "{err}");
    assert_eq!(out.lines().count(), 7, "0.01 s at 500 Hz");
    let (ok, _, err) = flexjoint(&[
        "simulate", "--robot", "scara2", "--plant", "ejm", "--period", "0.002", "--rate", "500", "--out", "-",
    ]);
    assert!(!ok && err.contains("--period") && err.contains("--rate"), "{err}");
}

/// `--controller open-loop`: the torques of `--torque`, held from t = 0. From rest on the rigid
/// plant q(t) = ½ M(0)⁻¹ τ t² + O(t⁴) (the velocity terms are O(t²) in q̈), with M(0) from
/// `flexjoint eval`.
#[test]
fn open_loop_simulation_applies_the_torques_it_is_given() {
    let (ok, out, err) = flexjoint(&[
        "simulate",
        "--robot",
        "scara2",
        "--plant",
        "rigid",
        "--controller",
        "open-loop",
        "--torque",
        "2,-1",
        "--t-end",
        "0.01",
        "--out",
        "-",
    ]);
    assert!(ok, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(
        lines[0],
        "t_s,q1_rad,q2_rad,qd1_rad_s,qd2_rad_s,theta1_rad,theta2_rad,thetad1_rad_s,thetad2_rad_s,tau1_Nm,tau2_Nm"
    );
    let last: Vec<f64> = lines.last().unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!((last[0], last[9], last[10]), (0.01, 2.0, -1.0), "the torques as given");
    let (_, m, _) = json(&["eval", "--robot", "scara2", "--q", "0,0"]);
    let m: Vec<Vec<f64>> = serde_json::from_value(m["M"].clone()).unwrap();
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let tau = [2.0, -1.0];
    let a = [
        (m[1][1] * tau[0] - m[0][1] * tau[1]) / det,
        (m[0][0] * tau[1] - m[1][0] * tau[0]) / det,
    ];
    for i in 0..2 {
        let expected = 0.5 * a[i] * 0.01f64.powi(2);
        assert!(
            (last[1 + i] - expected).abs() <= 1e-3 * expected.abs(),
            "q{} = {} against ½ (M⁻¹τ) t² = {expected}",
            i + 1,
            last[1 + i]
        );
    }
    let (ok, _, err) = flexjoint(&[
        "simulate", "--robot", "scara2", "--plant", "rigid", "--torque", "2,-1", "--out", "-",
    ]);
    assert!(!ok && err.contains("--controller open-loop"), "{err}");
    let (ok, _, err) = flexjoint(&[
        "simulate",
        "--robot",
        "scara2",
        "--plant",
        "rigid",
        "--controller",
        "open-loop",
        "--torque",
        "2",
        "--out",
        "-",
    ]);
    assert!(!ok && err.contains("--torque"), "{err}");
}

#[test]
fn a_configuration_outside_the_urdf_limits_is_warned_about() {
    // scara2's joint1 is limited to ±2.6 rad.
    let (_, _, err) = json(&["eval", "--robot", "scara2", "--q", "3,0"]);
    assert!(
        err.contains("warning: --q: joint 'joint1' = 3 is outside its URDF limits [-2.6, 2.6]"),
        "{err}"
    );
    let (_, _, err) = json(&["eval", "--robot", "scara2", "--q", "1,0"]);
    assert!(!err.contains("outside"), "{err}");
}
