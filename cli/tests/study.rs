//! `flexjoint study`: what it writes, and what it refuses.

mod common;
use common::flexjoint;

#[test]
fn quick_study_writes_tables_figures_metrics_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study");
    let o = out.to_str().unwrap();
    let (ok, stdout, stderr) = flexjoint(&["study", "--quick", "--out", o]);
    assert!(ok, "{stderr}");
    assert!(
        stdout.contains("| n | Target | Original | Static | SVD | Ideal | Simplified | Inverted |"),
        "{stdout}"
    );
    assert!(stdout.contains("target ≥ 5× and ≥ 10×: met"), "{stdout}");

    let metrics = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    let mut lines = metrics.lines();
    assert_eq!(
        lines.next(),
        Some(
            "experiment,output,system,moved_axis,target,axis,reference,rmse,overshoot,settling_time,peak_motor_torque,motor_torque_limit,saturated_fraction,overshoot_pct,rise_time,peak_time,t_window,robot"
        )
    );
    // Quick study: LTI 4 outputs × 6 systems × 2 moved axes × 1 target × 2 axes; LPV 6 × 2;
    // nonlinear 6 controllers × (a step on axis 1, a step on axis 2) × 2 axes.
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 96 + 12 + 24);
    assert!(rows.iter().all(|r| r.len() == 18 && r[17] == "scara2"));
    // The stepinfo overshoot is ≥ 0 where there is a step, empty on a stationary axis.
    for r in &rows {
        match r[6] {
            "0" => assert!(r[13].is_empty(), "{r:?}"),
            _ => assert!(r[13].parse::<f64>().unwrap() >= 0.0, "{r:?}"),
        }
    }
    // Every motor torque stays within its limit (the URDF's effort / k_r: 3 and 1.875 N m).
    for r in &rows {
        let (peak, limit, fraction): (f64, f64, f64) =
            (r[10].parse().unwrap(), r[11].parse().unwrap(), r[12].parse().unwrap());
        assert!([3.0, 1.875].contains(&limit), "{r:?}");
        assert!(
            peak <= limit * (1.0 + 1e-12) && (0.0..=1.0).contains(&fraction),
            "{r:?}"
        );
    }
    assert!(rows.iter().any(|r| r[12] != "0"), "some run saturates");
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
                rows.iter().any(|r| r[0] == experiment && r[2] == *s),
                "{experiment} {s}"
            );
        }
    }
    // Exactly decoupled stationary axes never leave the band: an empty settling time.
    assert!(
        rows.iter()
            .any(|r| r[0] == "lti" && r[2] == "ideal" && r[6] == "0" && r[9].is_empty())
    );

    // Tables are numbers only (the cost per cycle lives in controller_cost.csv alone).
    for name in [
        "nonlinear_rmse",
        "nonlinear_overshoot",
        "nonlinear_settling",
        "tracking",
    ] {
        let text = std::fs::read_to_string(out.join(format!("tables/{name}.csv"))).unwrap();
        for line in text.lines().skip(1) {
            let cells: Vec<&str> = line.split(',').collect();
            let numeric = if name == "tracking" { &cells[3..] } else { &cells[..] };
            for c in numeric {
                assert!(c.is_empty() || c.parse::<f64>().is_ok(), "{name}: {line}");
            }
        }
    }
    let report = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(report.contains("<svg") && report.contains("<table>") && report.contains("Findings"));
    // Key numbers first, then the table of contents; the structural checks in one line.
    let (key, toc, findings) = (
        report.find("id=\"key\"").unwrap(),
        report.find("<nav>").unwrap(),
        report.find("id=\"findings\"").unwrap(),
    );
    assert!(key < toc && toc < findings);
    assert!(report.contains("Structural checks: with the limits inactive") && report.contains(": holds;"));
    assert!(report.contains("href=\"metrics.csv\"") && report.contains("href=\"tables/tuning.csv\""));
    assert!(!report.contains("src=\"http"), "the report is self-contained");
    for name in [
        "step_lti_q_axis1",
        "bode_simplified_magnitude",
        "rga",
        "gershgorin",
        "lpv_bode_g",
        "step_lpv",
        "step_nonlinear",
    ] {
        let png = std::fs::read(out.join("figures").join(format!("{name}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{name}.png");
        let svg = std::fs::read_to_string(out.join("figures").join(format!("{name}.svg"))).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("<text"),
            "{name}.svg has its labels"
        );
    }
    // The robustness study rides along: 4 perturbed plants and the nominal one on --quick.
    let runs = std::fs::read_to_string(out.join("robustness.csv")).unwrap();
    let mut lines = runs.lines();
    assert_eq!(
        lines.next(),
        Some("sample,experiment,system,moved_axis,axis,rmse,overshoot,settling_time,stable")
    );
    // Per sample: LTI 6 systems × 2 moved axes × 2 axes, nonlinear 4 schemes × 2 axes.
    assert_eq!(lines.count(), 5 * (24 + 8));
    assert!(report.contains("Robustness under parameter error"));
    assert!(stdout.contains("The thesis's claim (§5.5"), "{stdout}");
    for name in ["robustness_coupling", "robustness_overshoot", "robustness_unstable"] {
        assert!(out.join("figures").join(format!("{name}.svg")).is_file(), "{name}");
    }
    let tuning = std::fs::read_to_string(out.join("tables").join("tuning.csv")).unwrap();
    let mut lines = tuning.lines();
    assert_eq!(
        lines.next(),
        Some(
            "output,system,axis,structure,kp,ki,kd,tau,b,position_kp,spec_overshoot_pct,spec_settling_s,design_overshoot_pct,design_settling_s,discrete_overshoot_pct,discrete_settling_s,phase_margin_deg,gain_margin_db,meets"
        )
    );
    // 48 loops and the 12 cascades' inner velocity loops; numbers only but the names and `meets`.
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 60);
    for r in &rows {
        assert_eq!(r.len(), 19, "{r:?}");
        assert!(r[18] == "true" || r[18] == "false");
        for v in &r[4..18] {
            assert!(v.is_empty() || v.parse::<f64>().is_ok(), "{v} in {r:?}");
        }
    }
    assert_eq!(rows.iter().filter(|r| r[3] == "inner velocity").count(), 12);
    let table = std::fs::read_to_string(out.join("tables").join("nonlinear_rmse.csv")).unwrap();
    let header =
        "n,Target,Decentralized,LPV Simplified,LPV Inverted,Feedback linearization,Frozen Simplified,Frozen Inverted\n";
    assert!(table.starts_with(header), "{table}");
    let axis2 = std::fs::read_to_string(out.join("tables").join("nonlinear_axis2_rmse.csv")).unwrap();
    assert!(axis2.starts_with(header) && axis2.lines().count() == 3, "{axis2}");
    assert!(out.join("figures").join("step_nonlinear_axis2.svg").is_file());
    assert!(stdout.contains("Nonlinear, step of axis 2 to 1.5 rad"), "{stdout}");

    // A second run refuses the non-empty folder and leaves it as it was.
    let (ok, _, stderr) = flexjoint(&["study", "--quick", "--out", o]);
    assert!(
        !ok && stderr.contains("not empty") && stderr.contains("--force"),
        "{stderr}"
    );
    assert_eq!(std::fs::read_to_string(out.join("metrics.csv")).unwrap(), metrics);
}

#[test]
fn study_refuses_robots_it_cannot_study_and_bad_periods() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("x");
    let o = o.to_str().unwrap();
    let (ok, _, stderr) = flexjoint(&["study", "--robot", "ur5", "--out", o]);
    assert!(
        !ok && stderr.contains("robot 'ur5' has 6 joints: choose the two to study with --pair"),
        "{stderr}"
    );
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
    assert!(sweeps.starts_with("parameter,deviation,experiment,system,stationary_rmse,stable\n"));
    // Two groups × two points × (6 systems + 4 schemes).
    assert_eq!(sweeps.lines().count(), 1 + 2 * 2 * 10);
    assert!(!out.join("report.html").exists() && !out.join("metrics.csv").exists());

    let (ok, _, stderr) = flexjoint(&["robustness", "--range", "stiffnes=0.3", "--out", o]);
    assert!(!ok && stderr.contains("--range stiffnes=0.3"), "{stderr}");
    let (ok, _, stderr) = flexjoint(&["robustness", "--range", "stiffness=1.5", "--out", o, "--force"]);
    assert!(!ok && stderr.contains("the range of stiffness"), "{stderr}");
}
