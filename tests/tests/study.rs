//! The decoupling study's acceptance relations (issue 6), on the shortened study so that CI
//! guards them: LTI structure for every output, the nonlinear coupling reduction, tuned loops
//! that keep their specification once discrete, and each system's diagonal against G·D.

use flexjoint_generated::ElasticDynamics;
use flexjoint_runtime::lti::{C64, Output, Poly};
use flexjoint_study as study;
use flexjoint_study::loops::design_all;
use flexjoint_study::systems::{System, Transfers, decoupler, diagonal};
use flexjoint_study::{Actuators, Experiment, OUTPUTS, Row, RunCause, Scheme, StudyConfig, StudyResult, Subject};

type R = flexjoint_generated::scara2::Robot;

fn transfers() -> Transfers<'static> {
    flexjoint_study::Transfers::new(&flexjoint_generated::scara2::Robot).unwrap()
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

/// The row of one run's axis among `rows` (of one setting), which must be there.
fn find(
    rows: &[Row],
    e: Experiment,
    out: Output,
    s: impl Into<Subject>,
    moved: usize,
    target: f64,
    axis: usize,
) -> &Row {
    let s = s.into();
    rows.iter()
        .find(|r| {
            r.experiment == e
                && r.output == out
                && r.system == s
                && r.moved_axis == moved
                && r.target == target
                && r.axis == axis
        })
        .unwrap_or_else(|| panic!("no row {e:?} {out:?} {s:?} {moved} {target} {axis}"))
}

/// The rows of one actuator setting.
fn rows_of(r: &StudyResult, a: Actuators) -> Vec<Row> {
    r.rows.iter().filter(|x| x.actuators == a).cloned().collect()
}

#[test]
fn lti_decoupled_systems_hold_the_stationary_axis_for_every_output_with_the_limits_inactive() {
    let r = quick();
    let rows = &rows_of(r, Actuators::Ideal)[..];
    let traces: Vec<_> = r.traces.iter().filter(|t| t.actuators == Actuators::Ideal).collect();
    for out in OUTPUTS {
        for moved in 1..=2 {
            let other = 3 - moved;
            let get = |s: System, axis| find(rows, Experiment::Lti, out, s, moved, 1.0, axis).metrics;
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
                traces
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
    let cut = |rows: &[Row], c: Scheme| {
        let get = |c: Scheme| find(rows, Experiment::Nonlinear, Output::Q, c, 1, 1.0, 2).metrics;
        let (base, m) = (get(Scheme::Decentralized), get(c));
        (base.rmse / m.rmse, base.overshoot / m.overshoot)
    };
    let (limited, ideal) = (&rows_of(r, Actuators::Limited)[..], &rows_of(r, Actuators::Ideal)[..]);
    // Ideal actuators: both LPV decouplers cut at least 5× (RMSE) and 10× (overshoot).
    for c in [Scheme::LpvSimplified, Scheme::LpvInverted] {
        let (kr, ko) = cut(ideal, c);
        assert!(
            kr >= 5.0 && ko >= 10.0,
            "{c}, ideal actuators: RMSE {kr:.1}×, overshoot {ko:.1}× lower"
        );
    }
    // With the limits, conditioned saturation that keeps the command's direction keeps both
    // decouplers cutting: simplified 4× and 8× (it saturates a little), inverted at its goal,
    // although unlimited it would ask more than twice the moved motor's torque.
    let (kr, ko) = cut(limited, Scheme::LpvSimplified);
    assert!(
        kr >= 4.0 && ko >= 8.0,
        "simplified, limited: RMSE {kr:.1}×, overshoot {ko:.1}× lower"
    );
    let (kr, ko) = cut(limited, Scheme::LpvInverted);
    assert!(
        kr >= 5.0 && ko >= 10.0,
        "inverted, limited: RMSE {kr:.1}×, overshoot {ko:.1}×"
    );
    let moved = |rows: &[Row]| find(rows, Experiment::Nonlinear, Output::Q, Scheme::LpvInverted, 1, 1.0, 1).actuation;
    let (lim, free) = (moved(limited), moved(ideal));
    assert!(
        free.peak_motor_torque > 2.0 * lim.motor_torque_limit,
        "{free:?} vs {lim:?}"
    );
    assert!(lim.saturated_fraction > 0.0, "{lim:?}");
    // The moved axis still reaches its target under every controller.
    for c in Scheme::ALL {
        let m = r
            .find(Actuators::Limited, Experiment::Nonlinear, Output::Q, c, 1, 1.0, 1)
            .unwrap()
            .metrics;
        assert!(m.settling_time.is_some_and(|t| t < 4.0), "{c}: {m:?}");
    }
    assert_eq!(r.costs.len(), Scheme::ALL.len());
    assert!(r.costs.iter().all(|(_, ns)| ns.is_finite() && *ns > 0.0));
}

#[test]
fn every_run_keeps_its_motor_torques_within_the_limits() {
    let r = quick();
    let d = flexjoint_generated::scara2::DRIVE;
    // The URDF's efforts (300, 150 N m) over the gear ratios (100, 80).
    assert_eq!(d.motor_torque_limit, [3.0, 150.0 / 80.0]);
    let limited = &rows_of(r, Actuators::Limited)[..];
    assert!(limited.len() > 100);
    for row in limited {
        let a = row.actuation;
        assert_eq!(a.motor_torque_limit, d.motor_torque_limit[row.axis - 1], "{row:?}");
        assert!(a.peak_motor_torque <= a.motor_torque_limit * (1.0 + 1e-12), "{row:?}");
        assert!((0.0..=1.0).contains(&a.saturated_fraction), "{row:?}");
    }
    // The limits bind: some runs saturate, and without them some runs ask more.
    assert!(limited.iter().any(|x| x.actuation.saturated_fraction > 0.0));
    let ideal = &rows_of(r, Actuators::Ideal)[..];
    assert!(
        ideal
            .iter()
            .all(|x| x.actuation.motor_torque_limit.is_infinite() && x.actuation.saturated_fraction == 0.0)
    );
    assert!(
        ideal
            .iter()
            .any(|x| x.actuation.peak_motor_torque > 2.0 * d.motor_torque_limit[x.axis - 1])
    );
    // Runs whose torques stay below the limits are the ideal ones, to round-off: the clamp
    // changes nothing until it acts.
    let mut compared = 0;
    for x in ideal.iter().filter(|x| x.experiment == Experiment::Lti) {
        let twin = find(
            limited,
            x.experiment,
            x.output,
            x.system,
            x.moved_axis,
            x.target,
            x.axis,
        );
        let quiet = limited
            .iter()
            .filter(|y| {
                (y.experiment, y.output, y.system, y.moved_axis, y.target)
                    == (x.experiment, x.output, x.system, x.moved_axis, x.target)
            })
            .all(|y| y.actuation.saturated_fraction == 0.0);
        if quiet {
            assert_eq!(twin.metrics, x.metrics, "{x:?}");
            compared += 1;
        }
    }
    assert!(compared > 0, "no LTI run stayed below the limits: nothing compared");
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
            .find(
                Actuators::Ideal,
                Experiment::Lti,
                Output::Q,
                t.system,
                t.axis,
                1.0,
                t.axis,
            )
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
    // The stepinfo figures by hand: peak 1.1 over the final 1.0 at t = 1 s.
    let m = step_metrics(&t, &[0.0, 1.1, 0.95, 1.01, 1.0], 1.0, 0.0, 0.02);
    assert!((m.overshoot_pct.unwrap() - 10.0).abs() < 1e-9, "{m:?}");
    assert_eq!((m.peak_time, m.rise_time, m.window), (Some(1.0), Some(0.0), 4.0));
    // A stationary axis has no step: no stepinfo figures.
    let m = step_metrics(&t, &[0.0, 0.01, -0.015, 0.0, 0.0], 0.0, 0.0, 0.02);
    assert_eq!((m.overshoot_pct, m.rise_time, m.peak_time), (None, None, None));
}

#[test]
fn stepinfo_figures_match_the_second_and_first_order_formulas() {
    use flexjoint_runtime::metrics::step_metrics;
    // y = 1 − e^{−ζωt}(cos ω_d t + ζ/√(1−ζ²) sin ω_d t): overshoot 100 e^{−ζπ/√(1−ζ²)} %, at
    // t = π/ω_d; sampled finely over a long window (the final sample is the final value).
    let (zeta, w) = (0.3f64, 2.0f64);
    let wd = w * (1.0 - zeta * zeta).sqrt();
    let h = 1e-4;
    let t: Vec<f64> = (0..=400_000).map(|k| k as f64 * h).collect();
    let y: Vec<f64> = t
        .iter()
        .map(|&t| 1.0 - (-zeta * w * t).exp() * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin()))
        .collect();
    let m = step_metrics(&t, &y, 1.0, 0.0, 0.02);
    let os = 100.0 * (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp();
    assert!((m.overshoot_pct.unwrap() - os).abs() < 1e-4, "{m:?} vs {os}");
    assert!((m.peak_time.unwrap() - std::f64::consts::PI / wd).abs() <= h, "{m:?}");
    // A negative step of the same shape gives the same percentage.
    let neg: Vec<f64> = y.iter().map(|v| -2.0 * v).collect();
    let n = step_metrics(&t, &neg, -2.0, 0.0, 0.02);
    assert!((n.overshoot_pct.unwrap() - os).abs() < 1e-4, "{n:?}");
    // First order, y = 1 − e^{−t/τ}: 10–90 % rise time τ ln 9, no overshoot.
    let tau = 0.5;
    let y: Vec<f64> = t.iter().map(|&t| 1.0 - (-t / tau).exp()).collect();
    let m = step_metrics(&t, &y, 1.0, 0.0, 0.02);
    assert!((m.rise_time.unwrap() - tau * 9f64.ln()).abs() <= 2.0 * h, "{m:?}");
    assert!(m.overshoot_pct.unwrap() < 1e-6);
}

#[test]
fn lti_structure_holds_on_another_robot() {
    // rr_vertical: a vertical arm with other inertias and drives; the relation is structural.
    type V = flexjoint_generated::rr_vertical::Robot;
    let tr = flexjoint_study::Transfers::new(&flexjoint_generated::rr_vertical::Robot).unwrap();
    let cfg = StudyConfig {
        actuators: vec![Actuators::Ideal],
        ..StudyConfig::quick()
    };
    let designs = design_all(&tr, &cfg).unwrap();
    let mut r = StudyResult::default();
    study::lti::run(
        &V::default(),
        &cfg,
        Actuators::Ideal,
        &designs,
        &mut r,
        &mut |_, _, _| {},
    )
    .unwrap();
    for out in OUTPUTS {
        for moved in 1..=2 {
            for s in [System::Ideal, System::Simplified, System::Inverted] {
                let get = |axis| {
                    r.find(Actuators::Ideal, Experiment::Lti, out, s, moved, 1.0, axis)
                        .unwrap()
                        .metrics
                        .rmse
                };
                assert!(get(3 - moved) <= 1e-6 * get(moved), "{out:?} {s:?} step on {moved}");
            }
        }
    }
}

#[test]
fn a_diverging_run_is_reported_and_the_others_go_on() {
    // At 500 Hz the feedback-linearization loop (which cancels the ~100 rad/s elastic modes
    // through a 2 ms hold) diverges with unlimited torques; the decentralized and LPV runs
    // still complete.
    let cfg = StudyConfig {
        period: 2e-3,
        actuators: vec![Actuators::Ideal],
        ..StudyConfig::quick()
    };
    let designs = design_all(&transfers(), &cfg).unwrap();
    let mut r = StudyResult::default();
    study::sampled::run_nonlinear(
        &R::default(),
        &transfers(),
        &cfg,
        Actuators::Ideal,
        &designs,
        &mut r,
        &mut |_, _, _| {},
    )
    .unwrap();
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
            Actuators::Ideal,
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
        assert!(
            r.find(Actuators::Ideal, Experiment::Nonlinear, Output::Q, c, 1, 1.0, 2)
                .is_some(),
            "{c}"
        );
    }
}

#[test]
fn the_lpv_plant_is_the_linearized_model_at_the_current_configuration() {
    // ẋ of the LPV plant (5.6) at any state equals A(q) x + B τ_m of the state space built
    // independently from M(q) and the drives.
    use flexjoint_runtime::lti::StateSpace;
    use flexjoint_runtime::plant::{Input, Model, Plant, State};
    use flexjoint_study::sampled::{Reduced, ReducedModel};
    let mut plant = Plant::new(
        ReducedModel::new(R::default(), Reduced::Lpv),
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
    for a in Actuators::ALL {
        let s = r.scheduling(a);
        assert_eq!(s.len(), 2);
        for x in &s {
            assert_eq!(x.target, 1.5);
            // On M(q) alone (what the decouplers are designed from) scheduling wins clearly.
            let only = x.gain_mass_matrix_only().unwrap();
            assert!(only >= 2.0, "{a:?} {:?}: frozen / LPV on M(q) alone {only}", x.system);
            assert!(x.lpv.is_finite() && x.frozen.is_finite() && x.gain() > 0.0, "{x:?}");
        }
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
fn svd_decouples_near_its_design_frequency_with_channels_at_equal_bandwidth() {
    // The thesis's SVD finding in the frequency domain, where it is a property of D alone:
    // near ω₀ the matrix the loops see (Uᵀ G V) is nearly diagonal, far less than G is. Its
    // two channels run at the same crossover.
    let cfg = StudyConfig::quick();
    let designs = design_all(&transfers(), &cfg).unwrap();
    let svd = designs.get(Output::Q, System::Svd);
    assert_eq!(svd.rows[0].achieved.crossover, svd.rows[1].achieved.crossover);
    let f = quick().frequency.as_ref().unwrap();
    let k = (0..f.omegas.len())
        .min_by(|&a, &b| {
            (f.omegas[a] / cfg.svd_omega)
                .ln()
                .abs()
                .total_cmp(&(f.omegas[b] / cfg.svd_omega).ln().abs())
        })
        .unwrap();
    let zeta = |s: System| f.gershgorin.iter().find(|(x, _)| *x == s).unwrap().1[k];
    let (g, d) = (zeta(System::Original), zeta(System::Svd));
    for i in 0..2 {
        assert!(
            d[i] <= 0.5 * g[i],
            "row {}: ζ {} with SVD vs {} for G at ω₀",
            i + 1,
            d[i],
            g[i]
        );
    }
}

#[test]
fn a_loop_meets_its_spec_only_when_the_discrete_loop_that_runs_does() {
    use flexjoint_runtime::pid::AxisLoop;
    use flexjoint_study::loops::discrete_meets;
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
    let (r, cfg) = (quick(), StudyConfig::quick());
    let ideal = &rows_of(r, Actuators::Ideal)[..];
    for t in rows
        .iter()
        .filter(|t| t.system == System::Ideal && t.output == Output::Q)
    {
        let (os, st) = t.discrete.unwrap();
        let m = find(ideal, Experiment::Lti, Output::Q, System::Ideal, t.axis, 1.0, t.axis).metrics;
        assert!(
            (os - 100.0 * m.overshoot.max(0.0)).abs() <= 1e-6,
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

#[test]
fn lpv_static_and_svd_are_re_designed_along_q() {
    use flexjoint_runtime::decouple::Decoupler;
    use flexjoint_runtime::plant::State;
    use flexjoint_runtime::sim::Controller;
    use flexjoint_runtime::trajectory::Profiled;
    use flexjoint_study::sampled::DecoupledController;
    let (tr, cfg) = (transfers(), StudyConfig::quick());
    let designs = design_all(&tr, &cfg).unwrap();
    let q = [0.3, 1.7];
    for system in [System::Static, System::Svd] {
        let kind = system.kind(cfg.static_omega, cfg.svd_omega).unwrap();
        let d = designs.get(Output::Q, system);
        let reference = Profiled::steps([0.0; 2], [1.0, 0.0]);
        let mut c = DecoupledController::new(
            d.loops,
            d.decoupler,
            Some(kind),
            &tr,
            reference,
            cfg.period,
            [f64::INFINITY; 2],
        );
        c.control(0.0, &State::at_rest(q)).unwrap();
        let expected = Decoupler::formulas(kind, &tr.of(Output::Q, &q)).unwrap();
        assert_eq!(c.realization.design(), expected, "{system:?}");
        assert_ne!(expected, d.decoupler, "{system:?}: D(q) differs from D(0)");
    }
    // The LPV Bode data has every decoupled system along the trajectory, and the dynamic
    // decouplers keep G D diagonal at each configuration.
    let l = quick().lpv_frequency.as_ref().unwrap();
    assert_eq!(l.systems.len(), 5);
    for (s, along) in &l.systems {
        assert_eq!(along.len(), l.configurations.len(), "{s:?}");
        if matches!(s, System::Ideal | System::Simplified | System::Inverted) {
            for m in along.iter().flatten() {
                assert!(
                    m[0][1].norm() <= 1e-9 * m[0][0].norm() && m[1][0].norm() <= 1e-9 * m[1][1].norm(),
                    "{s:?}"
                );
            }
        }
    }
    // Figure 5.33: every system also ran on the LTI model.
    let gaps = quick().lpv_vs_lti(Actuators::Ideal);
    assert_eq!(gaps.len(), 6);
    assert!(gaps.iter().all(|(_, g)| g.is_finite() && *g > 0.0), "{gaps:?}");
}

#[test]
fn ramp_and_sine_references_are_tracked() {
    use flexjoint_runtime::trajectory::{Profile, Profiled, Reference};
    // The references' derivatives are their finite differences.
    for profile in [Profile::Ramp { duration: 2.0 }, Profile::Sine { period: 4.0 }] {
        let r = Profiled {
            at: [1.0, f64::INFINITY],
            to: [0.7, 0.0],
            profile,
        };
        for t in [1.3, 2.2, 4.1] {
            let h = 1e-6;
            let d = r.eval(t);
            let fd = (r.value(t + h)[0] - r.value(t - h)[0]) / (2.0 * h);
            assert!((d[1][0] - fd).abs() < 1e-6, "{profile:?} t={t}: {} vs {fd}", d[1][0]);
            assert_eq!(d[0][1], 0.0);
        }
    }
    let r = quick();
    let get = |e: Experiment, s: Subject, p: fn(&Profile) -> bool, axis: usize| {
        r.tracking
            .iter()
            .find(|x| x.experiment == e && x.system == s && p(&x.profile) && x.axis == axis)
            .unwrap_or_else(|| panic!("{e:?} {s:?} {axis}"))
    };
    let ramp = |p: &Profile| matches!(p, Profile::Ramp { .. });
    let sine = |p: &Profile| matches!(p, Profile::Sine { .. });
    // LTI, a gentle ramp: the exact decouplers keep axis 2 at round-off.
    for s in [System::Ideal, System::Simplified, System::Inverted] {
        let x = get(Experiment::Lti, s.into(), ramp, 2);
        assert!(x.rmse <= 1e-9, "{s:?}: {x:?}");
    }
    assert!(get(Experiment::Lti, System::Original.into(), ramp, 2).rmse > 1e-6);
    // Nonlinear sine: every controller gets the reference's positions only, so feedback
    // linearization has no feedforward either, and it lags as the PIDs do (with the
    // derivatives it would track about 7× better: the unequal information the study removed).
    let (fl, pid) = (
        get(Experiment::Nonlinear, Scheme::FeedbackLinearization.into(), sine, 1),
        get(Experiment::Nonlinear, Scheme::Decentralized.into(), sine, 1),
    );
    assert!(fl.rmse > 0.5 * pid.rmse && fl.rmse.is_finite(), "{fl:?} vs {pid:?}");
    assert!(r.tracking.iter().all(|x| x.rmse.is_finite() && x.max_error >= x.rmse));
}

#[test]
fn with_limited_actuators_no_dynamic_decoupler_leaves_the_stationary_axis_worse_than_the_original_loops() {
    // The saturating LTI unit steps of every output: conditioned, direction-keeping
    // saturation keeps each dynamic decoupler's stationary axis at most the original's.
    let limited = rows_of(quick(), Actuators::Limited);
    let mut saturating = 0;
    for out in OUTPUTS {
        for moved in 1..=2 {
            let other = 3 - moved;
            let get = |s: System| find(&limited, Experiment::Lti, out, s, moved, 1.0, other);
            let original = get(System::Original).metrics.rmse;
            for s in [System::Ideal, System::Simplified, System::Inverted] {
                let x = get(s);
                assert!(
                    x.metrics.rmse <= original * (1.0 + 1e-9),
                    "{out:?} {s:?} step of {moved}: {} vs original {original}",
                    x.metrics.rmse
                );
                let moved_row = find(&limited, Experiment::Lti, out, s, moved, 1.0, moved);
                saturating += usize::from(moved_row.actuation.saturated_fraction > 0.0);
            }
        }
    }
    assert!(
        saturating >= 6,
        "the limits bind in {saturating} runs: the check must see saturation"
    );
}

#[test]
fn every_sampled_controller_reads_the_sensor_not_the_plants_velocities() {
    use flexjoint_runtime::cabinet::{Cabinet, LoopModel};
    use flexjoint_runtime::plant::State;
    use flexjoint_runtime::trajectory::{PositionOnly, Profile, Profiled, Reference};
    let cfg = StudyConfig::quick();
    let thesis = || {
        let idle = |_t: f64, _x: &State<2>| Ok([0.0; 2]);
        let drive = *R::default().drive();
        let input = flexjoint_runtime::plant::Input::MotorTorque;
        let model = LoopModel::thesis(cfg.velocity_filter);
        Cabinet::new(idle, model, &drive, input, cfg.period, [1.0; 2], &State::zeros()).unwrap()
    };
    let mut s = thesis();
    // The plant moves fast but its positions do not change: the measured velocities are 0.
    let x = State {
        q: [0.3, -0.2],
        qd: [50.0, -40.0],
        theta: [0.31, -0.21],
        thetad: [60.0, 10.0],
    };
    for _ in 0..3 {
        let m = s.estimate(&x).0;
        assert_eq!((m.q, m.theta), (x.q, x.theta));
        assert_eq!((m.qd, m.thetad), ([0.0; 2], [0.0; 2]));
    }
    // A position ramp of 2 rad/s reaches 2 rad/s through the first-order filter.
    let mut s = thesis();
    let mut v = 0.0;
    for k in 0..200 {
        let t = k as f64 * cfg.period;
        let m = s.estimate(&State::at_rest([2.0 * t, 0.0])).0;
        v = m.qd[0];
    }
    assert!((v - 2.0).abs() < 1e-9, "{v}");
    // Every controller gets the reference's positions only.
    let r = PositionOnly(Profiled {
        at: [0.0, f64::INFINITY],
        to: [1.0, 0.0],
        profile: Profile::Sine { period: 4.0 },
    });
    let e = r.eval(0.7);
    assert!(e[0][0] != 0.0 && e[1..].iter().all(|d| *d == [0.0; 2]));
}
