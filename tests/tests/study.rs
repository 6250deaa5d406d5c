//! The decoupling study's acceptance relations (issue 6), on the shortened study so that CI
//! guards them: LTI structure for every output, the nonlinear coupling reduction, tuned loops
//! that keep their specification once discrete, and each system's diagonal against G·D.

use flexjoint_generated::ElasticDynamics;
use flexjoint_runtime::lti::{C64, Output, Poly};
use flexjoint_runtime::study::loops::design_all;
use flexjoint_runtime::study::systems::{System, Transfers, decoupler, diagonal};
use flexjoint_runtime::study::{self, Experiment, OUTPUTS, RunCause, Scheme, StudyConfig, StudyResult, Subject};

type R = flexjoint_generated::scara2::Robot;

fn transfers() -> Transfers<'static> {
    flexjoint_runtime::study::Transfers::new(&flexjoint_generated::scara2::Robot).unwrap()
}

fn quick() -> &'static StudyResult {
    static QUICK: std::sync::OnceLock<StudyResult> = std::sync::OnceLock::new();
    QUICK.get_or_init(|| study::run(&R::default(), &StudyConfig::quick(), &mut |_, _, _| {}).unwrap())
}

#[test]
fn each_systems_diagonal_is_the_diagonal_of_the_matrix_its_controller_sees() {
    // The tuned-on diagonals are built symbolically (with den cancelled for simplified); the
    // reference is G(jω)·D(jω) (Uᵀ G V for SVD) evaluated numerically.
    for out in [Output::Q, Output::Theta] {
        for q in [[0.0, 0.0], [0.4, -1.1], [-2.0, 2.5]] {
            let g = transfers().of(out, &q);
            for s in System::ALL {
                let d = decoupler(s, &g, 1.0, 10.0).unwrap();
                let diag = diagonal(s, &d, &g);
                for w in [0.05, 0.7, 9.0, 80.0, 600.0, 5000.0] {
                    let jw = C64::new(0.0, w);
                    let h = d.decoupled(&g, jw);
                    for i in 0..2 {
                        let (a, b) = (diag[i].eval(jw), h[i][i]);
                        assert!(
                            (a - b).norm() <= 1e-8 * b.norm(),
                            "{out:?} {s:?} q={q:?} ω={w} entry {i}: {a} vs {b}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn polynomial_division_recovers_quotient_and_remainder() {
    let b = Poly::new(&[2.0, -3.0, 0.5, 7.0]);
    let q = Poly::new(&[1.5, 0.0, -4.0]);
    let r = Poly::new(&[0.25, -1.0]);
    let (q2, r2) = b.mul(&q).add(&r).div_rem(&b);
    let close = |x: &Poly, y: &Poly| {
        x.coeffs().len() == y.coeffs().len() && x.coeffs().iter().zip(y.coeffs()).all(|(u, v)| (u - v).abs() < 1e-12)
    };
    assert!(close(&q2, &q), "{q2:?}");
    // The remainder comes back with the divisor's degree − 1 coefficients (leading zeros dropped).
    assert!(close(&r2, &r), "{r2:?}");
}

#[test]
fn lti_decoupled_systems_hold_the_stationary_axis_for_every_output() {
    let r = quick();
    for out in OUTPUTS {
        for moved in 1..=2 {
            let other = 3 - moved;
            let get = |s: System, axis| r.find(Experiment::Lti, out, s, moved, 1.0, axis).unwrap().metrics;
            for s in [System::Ideal, System::Simplified, System::Inverted] {
                let (m, c) = (get(s, moved), get(s, other));
                assert!(
                    c.rmse <= 1e-6 * m.rmse,
                    "{out:?} {s:?} step on {moved}: stationary RMSE {:e} vs {:e}",
                    c.rmse,
                    m.rmse
                );
            }
            let (m, c) = (get(System::Original, moved), get(System::Original, other));
            assert!(c.rmse > 1e-3 * m.rmse, "{out:?}: the original system is coupled");
            // Inverted reproduces ideal's moved axis (both tuned as the original: diag(G·D) = diag G).
            let trace = |s: System| {
                r.traces
                    .iter()
                    .find(|t| {
                        t.experiment == Experiment::Lti
                            && t.output == out
                            && t.system == Subject::System(s)
                            && t.moved_axis == moved
                    })
                    .unwrap()
            };
            let (a, b) = (trace(System::Ideal), trace(System::Inverted));
            let scale = a.y.iter().map(|v| v[moved - 1].abs()).fold(0.0, f64::max);
            let dev =
                a.y.iter()
                    .zip(&b.y)
                    .map(|(u, v)| (u[moved - 1] - v[moved - 1]).abs())
                    .fold(0.0, f64::max);
            assert!(
                dev <= 1e-9 * scale,
                "{out:?} step on {moved}: inverted vs ideal {dev:e}"
            );
            let o = trace(System::Original);
            let dev_o =
                a.y.iter()
                    .zip(&o.y)
                    .map(|(u, v)| (u[moved - 1] - v[moved - 1]).abs())
                    .fold(0.0, f64::max);
            assert!(
                dev_o > 1e-6 * scale,
                "{out:?}: the original's moved axis differs (it is coupled)"
            );
        }
    }
}

#[test]
fn nonlinear_lpv_decouplers_cut_the_stationary_axis_coupling() {
    let r = quick();
    let get = |c: Scheme| r.find(Experiment::Nonlinear, Output::Q, c, 1, 1.0, 2).unwrap().metrics;
    let base = get(Scheme::Decentralized);
    for c in [Scheme::LpvSimplified, Scheme::LpvInverted] {
        let m = get(c);
        let (kr, ko) = (base.rmse / m.rmse, base.overshoot / m.overshoot);
        assert!(kr >= 5.0 && ko >= 10.0, "{c}: RMSE {kr:.1}×, overshoot {ko:.1}× lower");
    }
    // The moved axis still reaches its target under every controller.
    for c in Scheme::ALL {
        let m = r.find(Experiment::Nonlinear, Output::Q, c, 1, 1.0, 1).unwrap().metrics;
        assert!(m.settling_time.is_some_and(|t| t < 4.0), "{c}: {m:?}");
    }
    assert_eq!(r.costs.len(), Scheme::ALL.len());
    assert!(r.costs.iter().all(|(_, ns)| ns.is_finite() && *ns > 0.0));
}

#[test]
fn tuned_position_loops_keep_their_specification_in_the_discrete_loop() {
    // Designed on the continuous loop with the sampling delay; checked on the exactly
    // discretized 1 kHz closed loop of the experiment (an independent simulation).
    let cfg = StudyConfig::quick();
    let designs = design_all(&transfers(), &cfg).unwrap();
    let r = quick();
    for t in designs
        .tuning_rows()
        .iter()
        .filter(|t| matches!(t.output, Output::Q | Output::Theta))
    {
        if t.system == System::Svd && t.output == Output::Q {
            continue; // equal-bandwidth channels: see the next test
        }
        assert!(t.meets, "{t:?}");
        if !matches!(t.system, System::Ideal | System::Inverted | System::Simplified) {
            continue; // the original, static and SVD systems stay coupled, which disturbs the moved axis too
        }
        let m = r
            .find(Experiment::Lti, Output::Q, t.system, t.axis, 1.0, t.axis)
            .unwrap()
            .metrics;
        let slack = 1.05;
        assert!(
            m.overshoot <= slack * 0.05 + 1e-3,
            "{:?} axis {}: overshoot {}",
            t.system,
            t.axis,
            m.overshoot
        );
        assert!(
            m.settling_time.is_some_and(|s| s <= slack * 3.0),
            "{:?} axis {}: {:?}",
            t.system,
            t.axis,
            m.settling_time
        );
    }
}

#[test]
fn step_metrics_match_a_hand_computation() {
    use flexjoint_runtime::metrics::step_metrics;
    let t = [0.0, 1.0, 2.0, 3.0, 4.0];
    // Overshoots to 1.1, lands inside ±2 % at t = 3 s.
    let m = step_metrics(&t, &[0.0, 1.1, 0.95, 1.01, 1.0], 1.0, 0.0, 0.02);
    assert!((m.overshoot - 0.1).abs() < 1e-12);
    assert_eq!(m.settling_time, Some(2.0));
    // Errors −1, 0.1, −0.05, 0.01, 0.
    let rmse = ((1.0 + 0.01 + 0.0025 + 0.0001) / 5.0f64).sqrt();
    assert!((m.rmse - rmse).abs() < 1e-12);
    // A zero reference inside its absolute band throughout: no settling time.
    assert_eq!(
        step_metrics(&t, &[0.0, 0.01, -0.015, 0.0, 0.0], 0.0, 0.0, 0.02).settling_time,
        None
    );
    // Still outside at the end: it does not settle within the record.
    assert_eq!(
        step_metrics(&t, &[0.0, 0.5, 0.8, 0.9, 0.95], 1.0, 0.0, 0.02).settling_time,
        Some(f64::INFINITY)
    );
    // Samples before the step time are ignored.
    let m = step_metrics(&t, &[5.0, 5.0, 1.0, 1.0, 1.0], 1.0, 2.0, 0.02);
    assert_eq!((m.rmse, m.overshoot, m.settling_time), (0.0, 0.0, None));
}

#[test]
fn lti_structure_holds_on_another_robot() {
    // rr_vertical: a vertical arm with other inertias and drives; the relation is structural.
    type V = flexjoint_generated::rr_vertical::Robot;
    let tr = flexjoint_runtime::study::Transfers::new(&flexjoint_generated::rr_vertical::Robot).unwrap();
    let cfg = StudyConfig::quick();
    let designs = design_all(&tr, &cfg).unwrap();
    let mut r = StudyResult::default();
    study::lti::run(&V::default(), &cfg, &designs, &mut r, &mut |_, _, _| {}).unwrap();
    for out in OUTPUTS {
        for moved in 1..=2 {
            for s in [System::Ideal, System::Simplified, System::Inverted] {
                let get = |axis| r.find(Experiment::Lti, out, s, moved, 1.0, axis).unwrap().metrics.rmse;
                assert!(get(3 - moved) <= 1e-6 * get(moved), "{out:?} {s:?} step on {moved}");
            }
        }
    }
}

#[test]
fn a_diverging_run_is_reported_and_the_others_go_on() {
    // At 500 Hz the feedback-linearization loop (which cancels the ~100 rad/s elastic modes
    // through a 2 ms hold) diverges; the decentralized and LPV runs still complete.
    let cfg = StudyConfig {
        period: 2e-3,
        ..StudyConfig::quick()
    };
    let designs = design_all(&transfers(), &cfg).unwrap();
    let mut r = StudyResult::default();
    study::sampled::run_nonlinear(&R::default(), &transfers(), &cfg, &designs, &mut r, &mut |_, _, _| {}).unwrap();
    assert!(
        r.failures
            .iter()
            .any(|f| f.subject == Subject::Scheme(Scheme::FeedbackLinearization)
                && matches!(&f.cause, RunCause::Simulation(e) if e.time > 0.0)
                && f.to_string().contains("Feedback linearization")),
        "{:?}",
        r.failures
    );
    assert!(
        r.find(
            Experiment::Nonlinear,
            Output::Q,
            Scheme::FeedbackLinearization,
            1,
            1.0,
            1
        )
        .is_none()
    );
    for c in [Scheme::Decentralized, Scheme::LpvSimplified, Scheme::LpvInverted] {
        assert!(r.find(Experiment::Nonlinear, Output::Q, c, 1, 1.0, 2).is_some(), "{c}");
    }
}

#[test]
fn the_lpv_plant_is_the_linearized_model_at_the_current_configuration() {
    // ẋ of the LPV plant (5.6) at any state equals A(q) x + B τ_m of the state space built
    // independently from M(q) and the drives.
    use flexjoint_runtime::dynamics::Generated;
    use flexjoint_runtime::lti::StateSpace;
    use flexjoint_runtime::plant::{Input, Model, Plant, State};
    use flexjoint_runtime::study::sampled::LpvModel;
    let mut plant = Plant::new(
        LpvModel(Generated::new(R::default())),
        *R::default().drive(),
        Model::Industrial,
    );
    plant.motor_friction = false;
    plant.input = Input::MotorTorque;
    let mut rng = flexjoint_tests::Rng::new(7);
    for _ in 0..20 {
        let v = |rng: &mut flexjoint_tests::Rng, s: f64| rng.array::<2>(-s, s);
        let x = State {
            q: v(&mut rng, 3.0),
            qd: v(&mut rng, 2.0),
            theta: v(&mut rng, 3.0),
            thetad: v(&mut rng, 2.0),
        };
        let u = v(&mut rng, 5.0);
        let d = plant.derivative(&x, &u).unwrap();
        let ss = StateSpace::of_drive(
            &flexjoint_generated::RigidDynamics::<2>::mass_matrix(&R::default(), &x.q),
            R::default().drive(),
        )
        .unwrap();
        let xv = nalgebra::DVector::from_iterator(8, x.q.iter().chain(&x.qd).chain(&x.theta).chain(&x.thetad).copied());
        let uv = nalgebra::DVector::from_column_slice(&u);
        let lin = &ss.a * xv + &ss.b * uv;
        let got: Vec<f64> =
            d.q.iter()
                .chain(&d.qd)
                .chain(&d.theta)
                .chain(&d.thetad)
                .copied()
                .collect();
        for (k, (a, b)) in got.iter().zip(lin.iter()).enumerate() {
            assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "entry {k}: {a} vs {b}");
        }
    }
}

#[test]
fn scheduling_the_decoupler_wins_on_a_step_of_axis_2_once_the_model_is_the_plant() {
    // A step of axis 2 moves M(q): the decouplers re-designed along q (LPV) against the same
    // decouplers frozen at q = 0, on the full industrial model and on M(q) alone.
    let r = quick();
    let s = r.scheduling();
    assert_eq!(s.len(), 2);
    for x in &s {
        assert_eq!(x.target, 1.5);
        // On M(q) alone (what the decouplers are designed from) scheduling wins clearly.
        let only = x.gain_mass_matrix_only().unwrap();
        assert!(only >= 2.0, "{:?}: frozen / LPV on M(q) alone {only}", x.system);
        // Both decouplers ran on both models: the comparison is measured, whatever it shows.
        assert!(x.lpv.is_finite() && x.frozen.is_finite() && x.gain() > 0.0, "{x:?}");
    }
    // Every controller ran the axis-2 step, and its moved axis ends within 5 % of the target.
    for c in Scheme::ALL {
        let t = r
            .traces
            .iter()
            .find(|t| t.experiment == Experiment::Nonlinear && t.system == Subject::Scheme(c) && t.moved_axis == 2)
            .unwrap();
        let end = t.y.last().unwrap()[1];
        assert!((end - 1.5).abs() <= 0.05 * 1.5, "{c}: axis 2 ends at {end}");
    }
}

#[test]
fn svd_channels_at_equal_bandwidth_reduce_the_coupling_as_the_thesis_finds() {
    // SVD's loops act on rotated channels; tuned to the same crossover, a joint step no longer
    // leaves the coupling of a slow channel: the stationary axis improves on the original's.
    let cfg = StudyConfig::quick();
    let designs = design_all(&transfers(), &cfg).unwrap();
    let svd = designs.get(Output::Q, System::Svd);
    assert_eq!(svd.rows[0].achieved.crossover, svd.rows[1].achieved.crossover);
    let r = quick();
    for moved in 1..=2 {
        let stationary = |s: System| {
            r.find(Experiment::Lti, Output::Q, s, moved, 1.0, 3 - moved)
                .unwrap()
                .metrics
                .rmse
        };
        let gain = stationary(System::Original) / stationary(System::Svd);
        assert!(
            gain >= 2.0,
            "step on {moved}: SVD cuts the stationary RMSE only {gain:.2}×"
        );
    }
}

#[test]
fn a_loop_meets_its_spec_only_when_the_discrete_loop_that_runs_does() {
    use flexjoint_runtime::pid::AxisLoop;
    use flexjoint_runtime::study::loops::discrete_meets;
    let cfg = StudyConfig::quick();
    let designs = design_all(&transfers(), &cfg).unwrap();
    let rows = designs.tuning_rows();
    assert_eq!(rows.len(), 48);
    let mut met = 0;
    for t in &rows {
        if t.meets {
            met += 1;
            assert!(discrete_meets(t.discrete, t.spec), "{t:?}");
            assert!(t.margins.phase_deg >= 45.0 && t.margins.gain_db >= 6.0, "{t:?}");
        }
        // The discrete figures are the loop's own diagonal's: simulated again they agree.
        if let (AxisLoop::Pid(g), Some((os, st))) = (t.design, t.discrete) {
            // The design's diagonal (velocity outputs: already s times the position one).
            let raw = designs.get(t.output, t.system).diagonal[t.axis - 1];
            let again =
                flexjoint_runtime::tune::discrete_step(&raw, AxisLoop::Pid(g), cfg.period, 3.0 * t.spec.settling_time)
                    .unwrap();
            assert_eq!(again, (os, st));
        }
    }
    // Nearly every loop meets its spec in the discrete loop (the few that do not are listed).
    assert!(met >= 46, "{met} of 48 loops meet their spec");
    // Independently: behind the ideal decoupler each loop sees exactly its diagonal, so the
    // single-loop figures are those of the coupled LTI experiment (a different realization).
    let r = quick();
    for t in rows
        .iter()
        .filter(|t| t.system == System::Ideal && t.output == Output::Q)
    {
        let (os, st) = t.discrete.unwrap();
        let m = r
            .find(Experiment::Lti, Output::Q, System::Ideal, t.axis, 1.0, t.axis)
            .unwrap()
            .metrics;
        assert!(
            (os - 100.0 * m.overshoot).abs() <= 1e-6,
            "axis {}: {os} vs {}",
            t.axis,
            100.0 * m.overshoot
        );
        assert!(
            (st - m.settling_time.unwrap()).abs() <= 1.01 * cfg.period,
            "axis {}: {st} vs {:?}",
            t.axis,
            m.settling_time
        );
    }
}
