//! The output convention (README, "Output formats"): every computing command's `--format
//! json` parses, echoes its inputs as typed values (arrays, numbers, the choices' lower-case
//! names) and has a `units` entry for every numeric field; no `null`; `--format csv` is the
//! long form with shortest round-trip numbers; `--format table` is Markdown; `--pretty`
//! outside JSON is refused (the walker below is this test's own, not the CLI's). And the
//! command line's conventions (negative numbers without `=`, `-` as stdout, warnings for
//! configurations outside the URDF limits).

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

/// Every numeric leaf as (path of object keys without array indices, value).
fn numeric_leaves(path: &str, v: &Value, out: &mut Vec<String>) {
    match v {
        Value::Array(items) => items.iter().for_each(|i| numeric_leaves(path, i, out)),
        Value::Object(fields) => {
            for (k, item) in fields {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                numeric_leaves(&p, item, out);
            }
        }
        Value::Number(_) => out.push(path.to_string()),
        _ => {}
    }
}

fn has_null(v: &Value) -> bool {
    match v {
        Value::Null => true,
        Value::Array(items) => items.iter().any(has_null),
        Value::Object(fields) => fields.values().any(has_null),
        _ => false,
    }
}

/// The convention on one JSON document; `choices` are (input, the text given).
fn check_document(args: &[&str], v: &Value, choices: &[(&str, &str)]) {
    let inputs = v["inputs"]
        .as_object()
        .unwrap_or_else(|| panic!("{args:?}: no inputs: {v}"));
    assert!(inputs.contains_key("robot"), "{args:?}");
    for (name, value) in inputs {
        if let Value::String(s) = value {
            // A list given on the command line is echoed as an array, not as its text.
            assert!(
                !(s.contains(',') && s.split(',').all(|w| w.trim().parse::<f64>().is_ok())),
                "{args:?}: input {name} echoed as text {s:?}"
            );
        }
    }
    for (name, given) in choices {
        assert_eq!(
            inputs[*name],
            Value::from(*given),
            "{args:?}: {name} as on the command line"
        );
    }
    assert!(!has_null(v), "{args:?}: a null in {v}");
    let units = v["units"].as_object().unwrap_or_else(|| panic!("{args:?}: no units"));
    let mut leaves = Vec::new();
    for (k, item) in v.as_object().unwrap() {
        match k.as_str() {
            "units" => {}
            // An input's unit is under its own name.
            "inputs" => numeric_leaves("", item, &mut leaves),
            _ => numeric_leaves(k, item, &mut leaves),
        }
    }
    assert!(!leaves.is_empty(), "{args:?}: no number at all");
    for leaf in leaves {
        let base = leaf.strip_suffix(".re").or(leaf.strip_suffix(".im")).unwrap_or(&leaf);
        let unit = units.get(base).and_then(Value::as_str).unwrap_or("");
        assert!(!unit.is_empty(), "{args:?}: no unit for {leaf} in {units:?}");
    }
}

fn run(args: &[&str]) -> String {
    let (ok, out, err) = flexjoint(args);
    assert!(ok, "{args:?}: {err}");
    out
}

fn with(args: &[&str], more: &[&str]) -> Vec<String> {
    args.iter().chain(more).map(|s| s.to_string()).collect()
}

fn run_owned(args: &[String]) -> String {
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    run(&refs)
}

/// JSON, CSV and table of one stdout command.
fn all_formats(args: &[&str], choices: &[(&str, &str)]) -> Value {
    let text = run_owned(&with(args, &["--format", "json"]));
    let v: Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{args:?}: {e}: {text}"));
    check_document(args, &v, choices);
    let csv = run_owned(&with(args, &["--format", "csv"]));
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("quantity,index,value,unit"), "{args:?}");
    let mut numbers = 0;
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    for row in reader.records() {
        let row = row.unwrap_or_else(|e| panic!("{args:?}: {e}"));
        if let Ok(x) = row[2].parse::<f64>() {
            numbers += 1;
            // Shortest round-trip: no trailing ".0", no "e0", and the text reads back.
            let t = &row[2];
            assert!(
                !t.ends_with(".0") && !t.contains("e0") && !t.contains("e-0"),
                "{args:?}: {t}"
            );
            assert!(!row[3].is_empty(), "{args:?}: {} has no unit", &row[0]);
            assert_eq!(x.to_string().parse::<f64>().unwrap(), x);
        }
    }
    assert!(numbers > 0, "{args:?}: a CSV without numbers");
    let table = run_owned(&with(args, &["--format", "table"]));
    assert!(table.contains("| ") && table.contains("|---|"), "{args:?}: {table}");
    let (ok, _, err) = flexjoint(
        &with(args, &["--format", "csv", "--pretty"])
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert!(!ok && err.contains("--pretty indents JSON"), "{args:?}: {err}");
    v
}

#[test]
fn eval_fl_tf_analyze_check_follow_the_convention() {
    let v = all_formats(&["eval", "--robot", "scara2", "--q", "0.1,-0.2", "--qd", "0.3,0"], &[]);
    assert_eq!(v["inputs"]["q"], serde_json::json!([0.1, -0.2]));
    // The numeric backend computes M, g, n and U: the rest is left out, not null.
    let v = all_formats(
        &["eval", "--robot", "scara2", "--q", "0.1,-0.2", "--backend", "numeric"],
        &[],
    );
    assert!(
        v.get("M").is_some() && v.get("C").is_none() && v.get("christoffel").is_none(),
        "{v}"
    );
    all_formats(
        &[
            "fl",
            "--robot",
            "scara2",
            "--law",
            "relative-damped",
            "--q",
            "0.1,-0.2",
            "--v",
            "1,0",
        ],
        &[("law", "relative-damped")],
    );
    let v = all_formats(
        &[
            "tf",
            "--robot",
            "ur5",
            "--q",
            "0,0.3,0.5,0,0,0",
            "--pair",
            "3,2",
            "--output",
            "qd",
            "--omega",
            "1,10",
        ],
        &[("output", "qd")],
    );
    assert_eq!(v["inputs"]["pair"], serde_json::json!([2, 3]));
    assert_eq!(v["inputs"]["omega"], serde_json::json!([1.0, 10.0]));
    let v = all_formats(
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
        &[("decoupler", "simplified"), ("output", "q")],
    );
    assert!(v["backend"].is_string(), "analyze says which backend ran: {v}");
    all_formats(&["check", "--robot", "scara4"], &[]);
}

#[test]
fn bench_follows_the_convention() {
    let v = all_formats(
        &["bench", "--robot", "scara2", "--seconds", "0.3"],
        &[("backend", "auto")],
    );
    assert!(v["functions"]["M"]["ns_median"].as_f64().unwrap() > 0.0, "{v}");
    // Each one-pass entry point against its parts apart, interleaved: a finite ratio.
    for pair in ["M_and_n / M_then_n", "law_stages / law_stages_apart"] {
        let r = &v["shared_ratio"][pair];
        let (lo, mid, hi) = (
            r["min"].as_f64().unwrap(),
            r["median"].as_f64().unwrap(),
            r["max"].as_f64().unwrap(),
        );
        assert!(lo > 0.0 && lo <= mid && mid <= hi && hi.is_finite(), "{pair}: {r}");
    }
}

#[test]
fn simulate_logs_in_every_format_within_the_actuator_limits() {
    let base = [
        "simulate",
        "--robot",
        "scara2",
        "--plant",
        "ejm",
        "--controller",
        "pd",
        "--reference",
        "step",
        "--t-end",
        "0.005",
        "--out",
        "-",
    ];
    let text = run_owned(&with(&base, &["--format", "json"]));
    let v: Value = serde_json::from_str(&text).unwrap();
    check_document(
        &base,
        &v,
        &[("plant", "industrial"), ("controller", "pd"), ("reference", "step")],
    );
    let samples = v["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 6);
    // The PD's step asks for more than the drives give; the log shows the clamped torque:
    // k_r × the URDF's effort / k_r = the effort (scara2: 300 and 150 N m).
    assert_eq!(samples[0]["tau1"], 300.0);
    assert_eq!(samples[0]["tau2"], 150.0);
    let csv = run_owned(&with(&base, &["--no-limits"]));
    let first: Vec<f64> = csv
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert!(first[9] > 300.0 && first[10] > 150.0, "--no-limits: {first:?}");
    let (ok, _, err) = flexjoint(
        &with(&base, &["--format", "json", "--pretty"])
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert!(!ok && err.contains("--pretty: simulate streams its log"), "{err}");
    let table = run_owned(&with(&base, &["--format", "table"]));
    assert!(table.starts_with("| t [s] | q1 [rad] |"), "{table}");
    assert_eq!(table.lines().count(), 2 + 6);
}

#[test]
fn study_and_robustness_print_a_summary_only_when_asked() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let o = out.to_str().unwrap();
    let (ok, stdout, err) = flexjoint(&["study", "--quick", "--samples", "0", "--out", o]);
    assert!(ok, "{err}");
    assert!(stdout.is_empty(), "no --format: nothing on stdout: {stdout}");
    // Progress: one line per stage when it ends, with its duration.
    assert!(
        err.lines()
            .any(|l| l.starts_with("tuning the loops: ") && l.ends_with(" s")),
        "{err}"
    );
    assert!(err.lines().last().unwrap().starts_with("wrote "), "{err}");
    let args = [
        "study",
        "--quick",
        "--samples",
        "0",
        "--out",
        o,
        "--force",
        "--format",
        "json",
    ];
    let v: Value = serde_json::from_str(&run(&args)).unwrap();
    check_document(&args, &v, &[]);
    assert!(!v["thesis_findings"].as_array().unwrap().is_empty(), "{v}");
    let table = run(&[
        "study",
        "--quick",
        "--samples",
        "0",
        "--out",
        o,
        "--force",
        "--format",
        "table",
    ]);
    assert!(table.contains("**Against the thesis**"), "{table}");
    let r = dir.path().join("r");
    let args = [
        "robustness",
        "--quick",
        "--samples",
        "2",
        "--out",
        r.to_str().unwrap(),
        "--format",
        "json",
    ];
    let v: Value = serde_json::from_str(&run(&args)).unwrap();
    check_document(&args, &v, &[]);
    assert!(!v["robustness"].as_array().unwrap().is_empty(), "{v}");
}
