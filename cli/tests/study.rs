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
        Some("experiment,output,system,moved_axis,target,axis,reference,rmse,overshoot,settling_time")
    );
    // Quick study: LTI 4 outputs × 6 systems × 2 moved axes × 1 target × 2 axes; LPV 6 × 2; nonlinear 4 × 2.
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 96 + 12 + 8);
    assert!(rows.iter().all(|r| r.len() == 10));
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

    let report = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(report.contains("<svg") && report.contains("<table>") && report.contains("Findings"));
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
    let table = std::fs::read_to_string(out.join("tables").join("nonlinear_rmse.csv")).unwrap();
    assert!(table.starts_with("n,Target,Decentralized,LPV Simplified,LPV Inverted,Feedback linearization\n"));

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
    assert!(!ok && stderr.contains("--period -1"), "{stderr}");
    let file = dir.path().join("file");
    std::fs::write(&file, "keep").unwrap();
    let (ok, _, stderr) = flexjoint(&["study", "--quick", "--out", file.to_str().unwrap()]);
    assert!(!ok && stderr.contains("not a folder"), "{stderr}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep");
}
