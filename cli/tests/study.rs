//! `flexjoint study`: what it writes, and what it refuses.

mod common;
use common::flexjoint;

/// A CSV file's header and records (the csv crate: quoted fields stay whole).
fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

/// `metrics.csv`'s thesis-loop rows in the columns without the loop and estimation ones
/// (actuators, experiment, output, system, moved_axis, target, axis, reference, rmse, …,
/// t_window, robot), and its industrial-loop rows as written.
fn thesis_rows(path: &std::path::Path) -> (Vec<Vec<String>>, Vec<Vec<String>>) {
    let (header, rows) = read_csv(path);
    assert_eq!(
        header.join(","),
        "actuators,loop,experiment,output,system,moved_axis,target,axis,reference,rmse,overshoot,settling_time,peak_motor_torque,motor_torque_limit,saturated_fraction,overshoot_pct,rise_time,peak_time,t_window,estimation_rmse_q,estimation_rmse_qd,robot"
    );
    assert!(
        rows.iter()
            .all(|r| r.len() == 22 && ["thesis", "industrial"].contains(&r[1].as_str()))
    );
    let thesis = rows
        .iter()
        .filter(|r| r[1] == "thesis")
        .map(|r| [&r[..1], &r[2..19], &r[21..]].concat())
        .collect();
    let industrial = rows.into_iter().filter(|r| r[1] == "industrial").collect();
    (thesis, industrial)
}

#[test]
fn quick_study_writes_tables_figures_metrics_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study");
    let o = out.to_str().unwrap();
    let (ok, stdout, stderr) = flexjoint(&["study", "--quick", "--format", "table", "--out", o]);
    assert!(ok, "{stderr}");
    assert!(
        stdout.contains(
            "| actuators | axis n | target [rad] | Original [rad] | Static [rad] | SVD [rad] | Ideal [rad] | Simplified [rad] | Inverted [rad] |"
        ),
        "{stdout}"
    );
    assert!(stdout.contains("goal ≥ 5× and ≥ 10×: met"), "{stdout}");

    let (rows, industrial) = thesis_rows(&out.join("metrics.csv"));
    // Quick study, per setting: LTI 4 outputs × 6 systems × 2 moved axes × 1 target × 2 axes;
    // LPV 6 × 2; nonlinear 9 controllers × (a step on axis 1, a step on axis 2) × 2 axes.
    assert_eq!(rows.len(), 2 * (96 + 12 + 36));
    assert!(rows.iter().all(|r| r.len() == 19 && r[18] == "scara2"));
    for a in ["ideal", "limited"] {
        assert_eq!(rows.iter().filter(|r| r[0] == a).count(), 96 + 12 + 36, "{a}");
    }
    // The industrial loop: the loop comparison's 7 controllers, the same two steps, every
    // estimation error measured; feedback linearization diverges there without torque
    // limits (the report's ranking says so), every other controller runs.
    for a in ["ideal", "limited"] {
        let of: Vec<_> = industrial.iter().filter(|r| r[0] == a).collect();
        assert!(of.len() >= 6 * 4 && of.len() <= 7 * 4, "{a}: {}", of.len());
        for s in [
            "decentralized",
            "decentralized_ff",
            "lpv_simplified_ff",
            "lpv_inverted_ff",
        ] {
            assert_eq!(of.iter().filter(|r| r[4] == s).count(), 4, "{a} {s}");
        }
        assert!(
            of.iter()
                .all(|r| r[19].parse::<f64>().unwrap() > 0.0 && r[20].parse::<f64>().is_ok())
        );
    }
    // The stepinfo overshoot is ≥ 0 where there is a step, empty on a stationary axis.
    for r in &rows {
        match r[7].as_str() {
            "0" => assert!(r[14].is_empty(), "{r:?}"),
            _ => assert!(r[14].parse::<f64>().unwrap() >= 0.0, "{r:?}"),
        }
    }
    // Limited: every motor torque within its limit (the URDF's effort / k_r: 3 and 1.875 N m);
    // ideal: no limit (an empty cell) and nothing saturated.
    for r in &rows {
        let (peak, fraction): (f64, f64) = (r[11].parse().unwrap(), r[13].parse().unwrap());
        if r[0] == "limited" {
            let limit: f64 = r[12].parse().unwrap();
            assert!([3.0, 1.875].contains(&limit), "{r:?}");
            assert!(
                peak <= limit * (1.0 + 1e-12) && (0.0..=1.0).contains(&fraction),
                "{r:?}"
            );
        } else {
            assert!(r[12].is_empty() && fraction == 0.0, "{r:?}");
        }
    }
    assert!(
        rows.iter().any(|r| r[0] == "limited" && r[13] != "0"),
        "some run saturates"
    );
    for (experiment, systems) in [
        (
            "lti",
            &["original", "static", "svd", "ideal", "simplified", "inverted"][..],
        ),
        (
            "lpv",
            &["original", "static", "svd", "ideal", "simplified", "inverted"][..],
        ),
        (
            "nonlinear",
            &["decentralized", "lpv_simplified", "lpv_inverted", "fl"][..],
        ),
    ] {
        for s in systems {
            assert!(
                rows.iter().any(|r| r[1] == experiment && r[3] == *s),
                "{experiment} {s}"
            );
        }
    }
    // Exactly decoupled stationary axes never leave the band: an empty settling time.
    assert!(rows.iter().any(|r| r[0] == "ideal"
        && r[1] == "lti"
        && r[3] == "ideal"
        && r[7] == "0"
        && r[10].is_empty()));

    // The thesis side by side: every cell of its tables that the quick study produces (the
    // unit steps: 12 LTI tables × 24, Table 5.7's 36, Tables 5.8–5.10 × 6).
    let (header, cmp) = read_csv(&out.join("tables/thesis_comparison.csv"));
    assert_eq!(
        header.join(","),
        "table,experiment,output,metric,system,moved_axis,target,axis,thesis,flexjoint_ideal,flexjoint_limited,ratio_ideal"
    );
    assert_eq!(cmp.len(), 12 * 24 + 36 + 3 * 6);
    let cell = |table: &str, system: &str, moved: &str, axis: &str| {
        cmp.iter()
            .find(|r| r[0] == table && r[4] == system && r[5] == moved && r[6] == "1" && r[7] == axis)
            .unwrap_or_else(|| panic!("{table} {system} {moved} {axis}"))
    };
    // Table 5.8, the unit step: the stationary axis under decentralized control, 0.0797 rad.
    let c = cell("5.8", "decentralized", "1", "2");
    assert_eq!(c[3], "rmse");
    assert_eq!(c[8], "0.0797");
    let (ideal, ratio): (f64, f64) = (c[9].parse().unwrap(), c[11].parse().unwrap());
    assert!((ideal / 0.0797 - ratio).abs() < 1e-12, "{c:?}");
    assert!(!c[10].is_empty(), "the limited value is there too");
    // A thesis "-" (a settling time not defined) is an empty cell, and so is its ratio.
    let dash = cmp.iter().find(|r| r[0] == "5.3" && r[8].is_empty()).unwrap();
    assert!(dash[11].is_empty(), "{dash:?}");
    let (header, found) = read_csv(&out.join("tables/thesis_findings.csv"));
    assert_eq!(
        header.join(","),
        "finding,thesis_says,verdict_ideal,verdict_limited,measured_cause"
    );
    let ids: Vec<&str> = found.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(
        ids,
        [
            "lti_dynamic_decouplers_cancel",
            "static_decoupler_worsens_coupling",
            "svd_decoupler_reduces_coupling",
            "simplified_best_tradeoff_under_model_error",
            "lpv_model_close_to_lti_model",
            "nonlinear_lpv_decouplers_cut_coupling",
            "coupling_grows_with_step_decoupled_flat",
            "simplified_beats_inverted_on_nonlinear_plant",
            "feedback_linearization_too_costly",
        ]
    );
    let verdicts = ["reproduced", "partly", "not_reproduced", "inconclusive", "not_measured"];
    for r in &found {
        assert!(
            verdicts.contains(&r[2].as_str()) && verdicts.contains(&r[3].as_str()),
            "{r:?}"
        );
        assert!(!r[1].is_empty() && !r[4].is_empty(), "{r:?}");
    }
    assert_eq!(
        found[0][2], "reproduced",
        "the LTI cancellation reproduces with ideal actuators"
    );
    // The quick study has one step size: the step-size trend is not measured, and says why.
    assert_eq!(
        (found[6][2].as_str(), found[6][3].as_str()),
        ("not_measured", "not_measured")
    );
    // Four perturbed plants cannot settle the robustness claim.
    assert_eq!(
        (found[3][2].as_str(), found[3][3].as_str()),
        ("inconclusive", "inconclusive")
    );

    // Tables are numbers only but the names (the cost per cycle lives in controller_cost.csv).
    for name in [
        "nonlinear_rmse",
        "nonlinear_overshoot",
        "nonlinear_settling",
        "tracking",
    ] {
        let (_, rows) = read_csv(&out.join(format!("tables/{name}.csv")));
        for r in rows {
            let numeric = if name == "tracking" { &r[5..] } else { &r[1..] };
            for c in numeric {
                assert!(c.is_empty() || c.parse::<f64>().is_ok(), "{name}: {r:?}");
            }
        }
    }
    // The summary page: key numbers, the thesis, the findings, then the detail pages' links;
    // figures live on the detail pages as linked files, none inline.
    let report = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(report.contains("<table") && report.contains("Findings") && !report.contains("<svg"));
    let (key, thesis, findings, pages) = (
        report.find("id=\"key\"").unwrap(),
        report.find("id=\"thesis\"").unwrap(),
        report.find("id=\"findings\"").unwrap(),
        report.find("id=\"pages\"").unwrap(),
    );
    assert!(key < thesis && thesis < findings && findings < pages);
    assert!(report.contains("Against the thesis") && report.contains("href=\"tables/thesis_comparison.csv\""));
    assert!(report.contains("[holds]") && report.contains("href=\"metrics.csv\""));
    assert!(report.contains("A smoke run"), "--quick says so");
    let mut figures_linked = 0;
    for page in [
        "report-loops.html",
        "report-lti.html",
        "report-frequency.html",
        "report-lpv.html",
        "report-nonlinear.html",
        "report-tracking.html",
        "report-robustness.html",
    ] {
        assert!(report.contains(&format!("href=\"{page}\"")), "{page} linked");
        let html = std::fs::read_to_string(out.join(page)).unwrap();
        assert!(
            !html.contains("<svg") && !html.contains("src=\"http"),
            "{page}: self-contained, figures as files"
        );
        for src in html.split("<img src=\"").skip(1) {
            let file = &src[..src.find('"').unwrap()];
            assert!(out.join(file).is_file(), "{page}: {file} exists");
            figures_linked += 1;
        }
    }
    let on_disk = std::fs::read_dir(out.join("figures"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().extension().is_some_and(|x| x == "svg"))
        .count();
    assert_eq!(figures_linked, on_disk, "every figure on one page");
    for name in [
        "step_lti_q_axis1_ideal",
        "step_lti_q_axis1_limited",
        "bode_simplified_magnitude",
        "rga",
        "gershgorin",
        "lpv_bode_g",
        "step_lpv_limited",
        "step_nonlinear_ideal",
    ] {
        // A smoke run writes SVG only (the PNG renderer is tested in plots.rs).
        assert!(!out.join("figures").join(format!("{name}.png")).exists(), "{name}.png");
        let svg = std::fs::read_to_string(out.join("figures").join(format!("{name}.svg"))).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("<text"),
            "{name}.svg has its labels"
        );
    }
    // The robustness study rides along: 4 perturbed plants and the nominal one on --quick.
    let (header, runs) = read_csv(&out.join("robustness.csv"));
    assert_eq!(
        header.join(","),
        "actuators,sample,experiment,system,moved_axis,axis,rmse,overshoot,settling_time,outcome"
    );
    // Per sample and setting: LTI 6 systems × 2 moved axes × 2 axes, nonlinear 4 schemes × 2 axes.
    assert_eq!(runs.len(), 2 * 5 * (24 + 8));
    assert!(
        runs.iter()
            .all(|r| ["ok", "missed_spec", "diverged"].contains(&r[9].as_str()))
    );
    assert!(report.contains("Robustness under parameter error"));
    assert!(stdout.contains("inconclusive at 4 samples"), "{stdout}");
    for name in [
        "robustness_degradation_ideal",
        "robustness_overshoot_limited",
        "robustness_outcomes_ideal",
    ] {
        assert!(out.join("figures").join(format!("{name}.svg")).is_file(), "{name}");
    }
    let (header, tuning) = read_csv(&out.join("tables/tuning.csv"));
    assert_eq!(
        header.join(","),
        "actuators,output,system,axis,structure,kp,ki,kd,tau,b,position_kp,spec_overshoot_pct,spec_settling_s,design_overshoot_pct,design_settling_s,discrete_overshoot_pct,discrete_settling_s,phase_margin_deg,gain_margin_db,meets_linear,run_overshoot_pct,run_settling_s,meets_run,industrial_phase_margin_deg,industrial_gain_margin_db,phase_margin_lost_deg"
    );
    // Every loop's margins in the industrial loop, and what the delay took.
    assert!(
        tuning
            .iter()
            .all(|r| r[23].parse::<f64>().is_ok() && r[25].parse::<f64>().is_ok())
    );
    // Per setting: 48 loops and the 12 cascades' inner velocity loops.
    assert_eq!(tuning.len(), 2 * 60);
    assert_eq!(tuning.iter().filter(|r| r[4] == "inner velocity").count(), 2 * 12);
    // b is each loop's own setpoint weight (searched from 1, 0.8, 0.6, 0.4), not 1 everywhere.
    let bs: Vec<f64> = tuning.iter().map(|r| r[9].parse().unwrap()).collect();
    assert!(bs.iter().all(|b| [1.0, 0.8, 0.6, 0.4].contains(b)), "{bs:?}");
    assert!(bs.iter().any(|b| *b < 1.0), "{bs:?}");
    for r in &tuning {
        assert!(r[19] == "true" || r[19] == "false", "{r:?}");
        for v in &r[5..19] {
            assert!(v.is_empty() || v.parse::<f64>().is_ok(), "{v} in {r:?}");
        }
    }
    let (header, _) = read_csv(&out.join("tables/nonlinear_rmse.csv"));
    assert_eq!(
        header.join(","),
        "actuators,axis n,target [rad],Decentralized [rad],LPV Simplified [rad],LPV Inverted [rad],Feedback linearization [rad],Frozen Simplified [rad],Frozen Inverted [rad],Decentralized + FF [rad],LPV Simplified + FF [rad],LPV Inverted + FF [rad]"
    );
    let (_, axis2) = read_csv(&out.join("tables/nonlinear_axis2_rmse.csv"));
    assert_eq!(axis2.len(), 2 * 2);
    assert!(out.join("figures").join("step_nonlinear_axis2_limited.svg").is_file());
    assert!(stdout.contains("Nonlinear, step of axis 2 to 1.5 rad"), "{stdout}");

    // A second run refuses the non-empty folder and leaves it as it was.
    let metrics = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    let (ok, _, stderr) = flexjoint(&["study", "--quick", "--out", o]);
    assert!(
        !ok && stderr.contains("not empty") && stderr.contains("--force"),
        "{stderr}"
    );
    assert_eq!(std::fs::read_to_string(out.join("metrics.csv")).unwrap(), metrics);
    // One setting: --actuators limited (and --no-limits is ideal).
    let one = dir.path().join("one");
    let (ok, _, stderr) = flexjoint(&[
        "study",
        "--quick",
        "--samples",
        "0",
        "--actuators",
        "limited",
        "--out",
        one.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    let (rows, industrial) = thesis_rows(&one.join("metrics.csv"));
    assert!(rows.iter().chain(&industrial).all(|r| r[0] == "limited") && rows.len() == 96 + 12 + 36);
}

#[test]
fn study_refuses_robots_it_cannot_study_and_bad_periods() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("x");
    let o = o.to_str().unwrap();
    let (ok, _, stderr) = flexjoint(&["study", "--robot", "ur5", "--q", "0,0", "--out", o]);
    assert!(!ok && stderr.contains("--q") && stderr.contains('6'), "{stderr}");
    assert!(!dir.path().join("x").exists(), "a failed study leaves nothing behind");
    let (ok, _, stderr) = flexjoint(&["study", "--period=-1", "--out", o]);
    assert!(
        !ok && stderr.contains("invalid value '-1' for '--period <PERIOD>': a control period in [1e-5, 0.1] s"),
        "{stderr}"
    );
    let file = dir.path().join("file");
    std::fs::write(&file, "keep").unwrap();
    let (ok, _, stderr) = flexjoint(&["study", "--quick", "--out", file.to_str().unwrap()]);
    assert!(!ok && stderr.contains("not a folder"), "{stderr}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep");
}

#[test]
fn robustness_alone_writes_its_tables_within_the_ranges_asked() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("robust");
    let o = out.to_str().unwrap();
    let (ok, stdout, stderr) = flexjoint(&[
        "robustness",
        "--format",
        "table",
        "--quick",
        "--samples",
        "2",
        "--sweep-points",
        "2",
        "--vary",
        "mass,stiffness",
        "--range",
        "stiffness=0.3",
        "--out",
        o,
    ]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("mass ±10 %, stiffness ±30 %"), "{stdout}");
    let samples = std::fs::read_to_string(out.join("robustness_samples.csv")).unwrap();
    let mut lines = samples.lines();
    assert_eq!(lines.next(), Some("sample,parameter,nominal,value"));
    let mut seen = [false; 2];
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let (nominal, value): (f64, f64) = (f[2].parse().unwrap(), f[3].parse().unwrap());
        let range = if f[1].starts_with("stiffness:") {
            seen[1] = true;
            0.3
        } else {
            assert!(f[1].starts_with("mass:"), "only mass and stiffness vary: {l}");
            seen[0] = true;
            0.1
        };
        assert!((value / nominal - 1.0).abs() <= range + 1e-12, "{l}");
    }
    assert_eq!(seen, [true, true]);
    let sweeps = std::fs::read_to_string(out.join("robustness_sensitivity.csv")).unwrap();
    assert!(sweeps.starts_with("actuators,parameter,deviation,experiment,system,stationary_rmse,outcome\n"));
    // Two settings × two groups × two points × (6 systems + 4 schemes).
    assert_eq!(sweeps.lines().count(), 1 + 2 * 2 * 2 * 10);
    assert!(!out.join("report.html").exists() && !out.join("metrics.csv").exists());

    let (ok, _, stderr) = flexjoint(&["robustness", "--range", "stiffnes=0.3", "--out", o]);
    assert!(!ok && stderr.contains("--range stiffnes=0.3"), "{stderr}");
    let (ok, _, stderr) = flexjoint(&["robustness", "--range", "stiffness=1.5", "--out", o, "--force"]);
    assert!(!ok && stderr.contains("the range of stiffness"), "{stderr}");
}

#[test]
fn robustness_without_samples_is_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let (ok, _, stderr) = flexjoint(&["robustness", "--samples", "0", "--out", out.to_str().unwrap()]);
    assert!(
        !ok && stderr.contains("--samples 0: the robustness study has no sample to run"),
        "{stderr}"
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "nothing written");
}

/// `study` without `--pair` on ur5: every axis stepped in turn and all at once, on the LTI and
/// the nonlinear model; the CSV's own numbers show the LTI decoupling (ideal, inverted,
/// simplified ≤ 1e-6 of the moved axis) and the coupling without a decoupler.
#[test]
fn the_n_axis_study_steps_every_axis_of_a_six_axis_arm() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ur5");
    let o = out.to_str().unwrap();
    let started = std::time::Instant::now();
    let (ok, stdout, stderr) = flexjoint(&[
        "study",
        "--robot",
        "ur5",
        "--quick",
        "--actuators",
        "ideal",
        "--format",
        "table",
        "--out",
        o,
    ]);
    let seconds = started.elapsed().as_secs_f64();
    assert!(ok, "{stderr}");
    assert!(
        stdout.contains("**Which decoupler holds the stationary axes best"),
        "{stdout}"
    );
    assert!(
        stdout.contains("nonlinear, ideal actuators: **")
            || stdout.contains("nonlinear, ideal actuators: inconclusive"),
        "{stdout}"
    );
    let (header, rows) = read_csv(&out.join("metrics.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (exp, sys, moved, axis, rmse) = (
        col("experiment"),
        col("system"),
        col("moved_axis"),
        col("axis"),
        col("rmse"),
    );
    // Six single-axis steps and the coordinated move (0), six axes each, six systems, two
    // experiments, less the runs that failed (the report lists them).
    let moved_axes: std::collections::BTreeSet<&str> = rows.iter().map(|r| r[moved].as_str()).collect();
    assert_eq!(
        moved_axes.into_iter().collect::<Vec<_>>(),
        ["0", "1", "2", "3", "4", "5", "6"]
    );
    let rms = |e: &str, s: &str, m: usize, a: usize| -> Option<f64> {
        rows.iter()
            .find(|r| r[exp] == e && r[sys] == s && r[moved] == m.to_string() && r[axis] == a.to_string())
            .map(|r| r[rmse].parse().unwrap())
    };
    for s in ["ideal", "inverted", "simplified"] {
        for m in 1..=6 {
            let own = rms("lti", s, m, m).unwrap_or_else(|| panic!("{s} step on {m} missing"));
            for a in (1..=6).filter(|&a| a != m) {
                let r = rms("lti", s, m, a).unwrap() / own;
                assert!(r <= 1e-6, "{s}: axis {a} moved {r:e} of axis {m}");
            }
        }
    }
    let none = (2..=6)
        .map(|a| rms("lti", "original", 1, a).unwrap())
        .fold(0.0, f64::max)
        / rms("lti", "original", 1, 1).unwrap();
    assert!(none > 1e-3, "without a decoupler the arm is coupled: {none:e}");
    for t in [
        "axes_tuning",
        "axes_designs",
        "axes_holds_best",
        "axes_coupling",
        "axes_interaction",
    ] {
        assert!(out.join(format!("tables/{t}.csv")).is_file(), "{t}");
    }
    // The six systems, and on the nonlinear model LPV simplified (--quick leaves LPV inverted out).
    for (e, panels) in [("lti", 6), ("nonlinear", 7)] {
        let svg = std::fs::read_to_string(out.join(format!("figures/axes_coupling_{e}_ideal.svg"))).unwrap();
        roxmltree::Document::parse(&svg).unwrap_or_else(|err| panic!("{e}: {err}"));
        assert_eq!(svg.matches("<rect").count(), panels * 36, "{e}: a 6×6 map per system");
    }
    let svg = std::fs::read_to_string(out.join("figures/axes_interaction.svg")).unwrap();
    roxmltree::Document::parse(&svg).unwrap();
    assert!(
        svg.matches("<polyline").count() >= 2 * 4,
        "RGA and Gershgorin of the realizable systems"
    );
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("All 6 axes of ur5") && html.contains("Coupling by moved axis"));
    // The issue's bound for --quick; the whole study is measured in the README.
    assert!(seconds < 30.0, "--quick took {seconds:.1} s");
}
