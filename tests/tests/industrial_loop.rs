//! The industrial loop (docs/loop.md): motor encoders, the observer, computation delay, the
//! current loop, and model feedforward. Each part against something written apart from it:
//! a filtered difference written here, the eigenvalues of the observer's error dynamics,
//! a quadrature of the current loop's lag, the encoder's grid, plant velocities poisoned.

use flexjoint_generated::{ElasticDynamics, RigidDynamics};
use flexjoint_runtime::cabinet::{Cabinet, LoopModel, Sensing, joint_observer, observer_poles};
use flexjoint_runtime::feedforward::inverse_dynamics;
use flexjoint_runtime::plant::{Input, Model, Plant, State};
use flexjoint_runtime::sim::{ControlError, Controller, SimConfig, simulate};
use flexjoint_runtime::trajectory::{Profile, Profiled, Reference};
use flexjoint_study::{Actuators, LoopSetting, Scheme, StudyConfig, Transfers};

type Scara = flexjoint_generated::scara2::Robot;
type Vertical = flexjoint_generated::rr_vertical::Robot;

/// A motor-side PD with gravity compensation at the measured q: what the tests put in a loop.
#[derive(Clone)]
struct Pd<R> {
    robot: R,
    target: [f64; 2],
    /// The velocities it was given, per sample.
    seen: Vec<[f64; 4]>,
}

impl<R: ElasticDynamics<2>> Controller<2> for Pd<R> {
    fn control(&mut self, _t: f64, x: &State<2>) -> Result<[f64; 2], ControlError> {
        self.seen.push([x.qd[0], x.qd[1], x.thetad[0], x.thetad[1]]);
        let g = self.robot.gravity_torque(&x.q);
        Ok(std::array::from_fn(|i| {
            g[i] + 800.0 * (self.target[i] - x.theta[i]) - 60.0 * x.thetad[i]
        }))
    }
}

fn pd<R>(robot: R) -> Pd<R> {
    Pd {
        robot,
        target: [0.3, -0.2],
        seen: Vec::new(),
    }
}

fn config(t_end: f64) -> SimConfig {
    SimConfig {
        t_end,
        ..SimConfig::default()
    }
}

fn link_inertia<R: RigidDynamics<2>>(r: &R) -> [f64; 2] {
    let m = r.mass_matrix(&[0.0; 2]);
    [m[0][0], m[1][1]]
}

#[test]
fn the_thesis_loop_is_the_filtered_difference_bit_for_bit_and_zero_delay_and_instant_torque_change_nothing() {
    let robot = Vertical::default();
    let drive = *robot.drive();
    let plant = Plant::new(&robot, drive, Model::Industrial);
    let (tau, h) = (2e-3, 1e-3);
    // The filtered difference written here: positions as they are, velocities
    // v_k = (τ v_{k−1} + (y_k − y_{k−1})) / (τ + h) from rest.
    let mut inner = pd(&robot);
    let mut last: Option<State<2>> = None;
    let mut v = ([0.0; 2], [0.0; 2]);
    let mut by_hand = |t: f64, x: &State<2>| {
        if let Some(p) = last {
            for i in 0..2 {
                v.0[i] = (tau * v.0[i] + (x.q[i] - p.q[i])) / (tau + h);
                v.1[i] = (tau * v.1[i] + (x.theta[i] - p.theta[i])) / (tau + h);
            }
        }
        last = Some(*x);
        let m = State {
            qd: v.0,
            thetad: v.1,
            ..*x
        };
        inner.control(t, &m)
    };
    let reference = simulate(&plant, State::zeros(), &mut by_hand, &config(2.0)).unwrap();
    let run = |model: LoopModel, drive: flexjoint_generated::Drive<2>| {
        let mut c = Cabinet::new(
            pd(&robot),
            model,
            &drive,
            Input::LinkTorque,
            h,
            link_inertia(&robot),
            &State::zeros(),
        )
        .unwrap();
        simulate(&plant, State::zeros(), &mut c, &config(2.0)).unwrap()
    };
    let thesis = run(LoopModel::thesis(tau), drive);
    assert_eq!(thesis.x, reference.x);
    assert_eq!(thesis.tau, reference.tau);
    // The industrial code path with link sensing, no delay and a current loop of infinite
    // bandwidth: the same run to the bit.
    let industrial_parts_off = LoopModel {
        sensing: Sensing::Link { noise: 0.0 },
        delay: 0,
        ..LoopModel::industrial(tau)
    };
    assert!(industrial_parts_off.current_loop);
    let instant = flexjoint_generated::Drive {
        current_bandwidth: [f64::INFINITY; 2],
        ..drive
    };
    let same = run(industrial_parts_off, instant);
    assert_eq!(same.x, reference.x);
    assert_eq!(same.tau, reference.tau);
}

#[test]
fn the_observer_places_its_poles_and_converges_on_the_nonlinear_plant_from_a_wrong_estimate() {
    let robot = Vertical::default();
    let drive = *robot.drive();
    let h = 1e-3;
    let m = link_inertia(&robot);
    // The error dynamics e⁺ = (I − L C) Φ e have the eigenvalues e^{p h}.
    for (i, mi) in m.iter().enumerate() {
        let o = joint_observer(&drive, i, *mi, h, observer_poles(150.0)).unwrap();
        let c = nalgebra::SVector::<f64, 5>::new(0.0, 0.0, 1.0, 0.0, 0.0);
        let closed = (nalgebra::SMatrix::<f64, 5, 5>::identity() - o.gain * c.transpose()) * o.phi;
        let mut got: Vec<f64> = closed.complex_eigenvalues().iter().map(|z| z.re).collect();
        got.sort_by(f64::total_cmp);
        let mut want: Vec<f64> = observer_poles(150.0).iter().map(|p| (p * h).exp()).collect();
        want.sort_by(f64::total_cmp);
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() < 1e-5, "joint {i}: eigenvalue {g} for {w}");
        }
        assert!(closed.complex_eigenvalues().iter().all(|z| z.im.abs() < 1e-4));
    }
    // On the nonlinear industrial plant (gravity, friction, Coriolis), holding a pose: the
    // estimate starts 0.05 rad off on every position.
    let plant = Plant::new(&robot, drive, Model::Industrial);
    let wrong = State {
        q: [0.05, -0.05],
        theta: [0.05, -0.05],
        ..State::zeros()
    };
    let hold = Pd {
        target: [0.0; 2],
        ..pd(&robot)
    };
    let mut c = Cabinet::new(
        hold,
        LoopModel::industrial(2e-3),
        &drive,
        Input::LinkTorque,
        h,
        m,
        &wrong,
    )
    .unwrap();
    let mut errors = Vec::new();
    let mut watch = |t: f64, x: &State<2>| {
        let u = c.control(t, x);
        errors.push(
            c.last_estimate()
                .map(|e| (e.q[0] - x.q[0]).abs().max((e.q[1] - x.q[1]).abs())),
        );
        u
    };
    let log = simulate(&plant, State::zeros(), &mut watch, &config(2.0)).unwrap();
    let initial = 0.05;
    // Documented (docs/loop.md): within 0.4 s the error is at most 1e-3 of its initial value
    // (measured: 2.4e-5 rad after 0.4 s, 8.5e-7 after 0.7 s, the floor of the encoder noise).
    let after: f64 = log
        .t
        .iter()
        .zip(&errors)
        .filter(|(t, _)| **t >= 0.4)
        .map(|(_, e)| e.unwrap())
        .fold(0.0, f64::max);
    assert!(after <= 1e-3 * initial, "estimation error {after:e} after 0.4 s");
    let before: f64 = errors[5].unwrap();
    assert!(
        before > 1e-2 * initial,
        "the test starts from a wrong estimate ({before:e})"
    );
}

#[test]
fn the_motor_encoder_reads_only_multiples_of_its_resolution() {
    let robot = Scara::default();
    let drive = *robot.drive();
    let quiet = LoopModel {
        sensing: Sensing::Motor { noise: 0.0 },
        ..LoopModel::industrial(2e-3)
    };
    let mut c = Cabinet::new(
        pd(&robot),
        quiet,
        &drive,
        Input::LinkTorque,
        1e-3,
        link_inertia(&robot),
        &State::zeros(),
    )
    .unwrap();
    let step = [0, 1].map(|i| 2.0 * std::f64::consts::PI / (drive.encoder_counts[i] * drive.gear_ratio[i]));
    assert_eq!(step, [c.resolution(0), c.resolution(1)]);
    for k in 0..200 {
        let theta = [0.123456789 * k as f64 / 7.0, -0.0371 * (k as f64).sin()];
        let (_, measured) = c.estimate(&State {
            theta,
            ..State::zeros()
        });
        for i in 0..2 {
            let counts = measured[i] / step[i];
            assert!((counts - counts.round()).abs() < 1e-6, "{counts}");
            assert!((measured[i] - theta[i]).abs() <= 0.5 * step[i] * (1.0 + 1e-9));
        }
    }
    // With noise (0.5 counts), still on the grid.
    let mut noisy = Cabinet::new(
        pd(&robot),
        LoopModel::industrial(2e-3),
        &drive,
        Input::LinkTorque,
        1e-3,
        link_inertia(&robot),
        &State::zeros(),
    )
    .unwrap();
    let (_, m) = noisy.estimate(&State {
        theta: [0.3, 0.2],
        ..State::zeros()
    });
    assert!(
        m.iter()
            .zip(&step)
            .all(|(v, s)| ((v / s) - (v / s).round()).abs() < 1e-6)
    );
}

#[test]
fn controllers_read_estimator_velocities_never_the_plants() {
    // The plant's velocities poisoned: a loop that passed them on would hand the controller
    // NaN; every setting must give the same outputs as with the true velocities.
    let robot = Scara::default();
    let drive = *robot.drive();
    for model in [LoopModel::thesis(2e-3), LoopModel::industrial(2e-3)] {
        let make = || {
            Cabinet::new(
                pd(&robot),
                model,
                &drive,
                Input::LinkTorque,
                1e-3,
                link_inertia(&robot),
                &State::zeros(),
            )
            .unwrap()
        };
        let (mut clean, mut poisoned) = (make(), make());
        for k in 0..50 {
            let t = k as f64 * 1e-3;
            let x = State {
                q: [0.01 * t, -0.02 * t],
                qd: [0.01, -0.02],
                theta: [0.011 * t, -0.019 * t],
                thetad: [0.011, -0.019],
            };
            let bad = State {
                qd: [f64::NAN; 2],
                thetad: [f64::NAN; 2],
                ..x
            };
            let (a, b) = (clean.control(t, &x).unwrap(), poisoned.control(t, &bad).unwrap());
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
        }
        assert!(poisoned.inner.seen.iter().flatten().all(|v| v.is_finite()));
    }
    // The study's controllers too, built by the study and put in its loops.
    let cfg = StudyConfig::smoke();
    let transfers = Transfers::new(&robot).unwrap();
    let designs = flexjoint_study::loops::design_all(&transfers, &cfg).unwrap();
    for scheme in Scheme::LOOP_COMPARISON {
        for setting in LoopSetting::ALL {
            let make = || {
                let inner = flexjoint_study::sampled::NonlinearController::new(
                    &robot,
                    scheme,
                    1,
                    1.0,
                    &designs,
                    &transfers,
                    &cfg,
                    Actuators::Ideal,
                )
                .unwrap();
                let input = inner.input();
                flexjoint_study::sampled::in_loop(inner, setting.model(&cfg), &robot, input, &cfg).unwrap()
            };
            let (mut clean, mut poisoned) = (make(), make());
            // Past the step at 1 s; NaN (a law's own divergence on this made-up motion) is
            // compared by its bits too.
            for k in 0..1500 {
                let t = k as f64 * 1e-3;
                let x = State {
                    q: [0.2 * t, -0.1 * t],
                    qd: [0.2, -0.1],
                    theta: [0.2 * t, -0.1 * t],
                    thetad: [0.2, -0.1],
                };
                let bad = State {
                    qd: [f64::NAN; 2],
                    thetad: [f64::NAN; 2],
                    ..x
                };
                let bits =
                    |r: Result<[f64; 2], ControlError>| r.map(|u| u.map(f64::to_bits)).map_err(|e| e.to_string());
                let (a, b) = (bits(clean.control(t, &x)), bits(poisoned.control(t, &bad)));
                assert_eq!(a, b, "{scheme} in the {} at {t} s", setting.name());
            }
        }
    }
}

#[test]
fn the_delay_applies_the_output_of_d_samples_ago_and_the_current_loop_its_lag_exactly() {
    let robot = Scara::default();
    let drive = flexjoint_generated::Drive {
        current_bandwidth: [2.0 * std::f64::consts::PI * 300.0; 2],
        ..*robot.drive()
    };
    let h = 1e-3;
    // An inner controller whose outputs are known: u_k = [sin k, k].
    let outputs = |k: usize| [(k as f64).sin(), k as f64];
    let counter = |delay: usize, current_loop: bool| {
        let mut k = 0;
        let inner = move |_t: f64, _x: &State<2>| {
            let u = outputs(k);
            k += 1;
            Ok(u)
        };
        let model = LoopModel {
            delay,
            current_loop,
            ..LoopModel::thesis(2e-3)
        };
        Cabinet::new(inner, model, &drive, Input::LinkTorque, h, [1.0; 2], &State::zeros()).unwrap()
    };
    let mut delayed = counter(3, false);
    for k in 0..20 {
        let u = delayed.control(k as f64 * h, &State::zeros()).unwrap();
        let want = if k < 3 { [0.0; 2] } else { outputs(k - 3) };
        assert_eq!(u, want, "sample {k}");
    }
    // The current loop: τ̇ = ω_c (r − τ) from τ = 0, r held per period; the plant gets the
    // period's mean, here against a midpoint quadrature of the ODE's own Euler integration.
    let mut lagged = counter(0, true);
    let (mut tau, n, w) = ([0.0f64; 2], 20_000, drive.current_bandwidth[0]);
    for k in 0..10 {
        let got = lagged.control(k as f64 * h, &State::zeros()).unwrap();
        let r = outputs(k);
        let mut mean = [0.0; 2];
        for _ in 0..n {
            for i in 0..2 {
                // Heun's step of τ̇ = ω (r − τ), then its midpoint into the mean.
                let ds = h / n as f64;
                let k1 = w * (r[i] - tau[i]);
                let k2 = w * (r[i] - (tau[i] + ds * k1));
                let next = tau[i] + 0.5 * ds * (k1 + k2);
                mean[i] += 0.5 * (tau[i] + next) / n as f64;
                tau[i] = next;
            }
        }
        for i in 0..2 {
            assert!(
                (got[i] - mean[i]).abs() <= 1e-8 * (1.0 + r[i].abs()),
                "{k}: {} vs {}",
                got[i],
                mean[i]
            );
        }
    }
}

#[test]
fn feedforward_alone_tracks_a_planned_move_on_the_exact_model() {
    // The 7th-order move of the study, open loop with the inverse-dynamics torque of the
    // model the plant integrates, against the study's decentralized loops on the same move.
    let robot = Vertical::default();
    let drive = *robot.drive();
    let reference = Profiled {
        at: [0.5, 0.5],
        to: [1.0, -0.5],
        profile: Profile::PointToPoint { duration: 1.0 },
    };
    let h = 1e-3;
    let cfg = StudyConfig::smoke();
    let transfers = Transfers::new(&robot).unwrap();
    let designs = flexjoint_study::loops::design_all(&transfers, &cfg).unwrap();
    let rmse = |log: &flexjoint_runtime::sim::Log<2>| {
        let e: f64 = log
            .t
            .iter()
            .zip(&log.x)
            .map(|(t, x)| {
                let r = reference.eval(*t)[0];
                (r[0] - x.q[0]).powi(2) + (r[1] - x.q[1]).powi(2)
            })
            .sum();
        (e / log.t.len() as f64).sqrt()
    };
    for model in [Model::Rigid, Model::Elastic, Model::DirectDamped] {
        let plant = Plant::new(&robot, drive, model);
        // At rest at the start under gravity: the feedforward holds it there.
        let start = match model {
            Model::Rigid => State::zeros(),
            _ => {
                let g = robot.gravity_torque(&[0.0; 2]);
                State {
                    theta: [g[0] / drive.stiffness[0], g[1] / drive.stiffness[1]],
                    ..State::zeros()
                }
            }
        };
        let mut ff = |t: f64, _x: &State<2>| Ok(inverse_dynamics(&robot, model, &reference.eval(t + 0.5 * h)));
        let alone = simulate(&plant, start, &mut ff, &config(2.5)).unwrap();
        let mut loops = flexjoint_study::sampled::NonlinearController::tracking(
            &robot,
            Scheme::Decentralized,
            reference,
            &designs,
            &transfers,
            &cfg,
            Actuators::Ideal,
        )
        .unwrap();
        let mut motor = Plant::new(&robot, drive, model);
        motor.input = loops.input();
        let pid = simulate(&motor, start, &mut loops, &config(2.5)).unwrap();
        let (a, b) = (rmse(&alone), rmse(&pid));
        assert!(
            a <= 1e-3 * b,
            "{model:?}: feedforward alone {a:e}, decentralized loops {b:e}"
        );
    }
}

#[test]
fn the_gain_schedule_returns_each_poses_loops_and_interpolates_between_them() {
    use flexjoint_runtime::pid::AxisLoop;
    use flexjoint_study::loops::{schedule_poses, scheduled_loops, schedules};
    let robot = Scara::default();
    let cfg = StudyConfig::smoke();
    let transfers = Transfers::new(&robot).unwrap();
    let all = schedules(&transfers, &cfg).unwrap();
    assert_eq!(all.len(), 2);
    let poses = schedule_poses();
    for s in &all {
        let table = s.table();
        assert_eq!(table.iter().map(|p| p.0).collect::<Vec<_>>(), poses);
        // Each pose's own loops, also 2π away.
        for (q2, loops) in &table[..table.len() - 1] {
            assert_eq!(scheduled_loops(&table, &[0.3, *q2]), Some(*loops));
            let again = scheduled_loops(&table, &[0.0, q2 + 2.0 * std::f64::consts::PI]).unwrap();
            for (a, b) in again.iter().zip(loops) {
                let (AxisLoop::Pid(a), AxisLoop::Pid(b)) = (a, b) else {
                    panic!("q loops are PIDs")
                };
                assert!((a.kp - b.kp).abs() <= 1e-9 * b.kp.abs());
            }
        }
        // Halfway between two poses: the mean of their gains.
        let (a, b) = (&table[2], &table[3]);
        let mid = scheduled_loops(&table, &[0.0, 0.5 * (a.0 + b.0)]).unwrap();
        for ((m, x), y) in mid.iter().zip(&a.1).zip(&b.1) {
            let (AxisLoop::Pid(m), AxisLoop::Pid(x), AxisLoop::Pid(y)) = (m, x, y) else {
                panic!("q loops are PIDs")
            };
            assert!((m.kp - 0.5 * (x.kp + y.kp)).abs() <= 1e-12 * x.kp.abs().max(y.kp.abs()));
            assert!((m.ki - 0.5 * (x.ki + y.ki)).abs() <= 1e-12 * x.ki.abs().max(y.ki.abs()));
        }
        // Each pose's loops are the study's tuner on G(s, q) at that pose: they differ where
        // the inertia does (scara2's M depends on q₂).
        let at = |k: usize| match table[k].1[0] {
            AxisLoop::Pid(g) => g.kp,
            AxisLoop::Cascade { kp, .. } => kp,
        };
        assert!(
            (0..table.len()).any(|k| (at(k) - at(3)).abs() > 1e-3 * at(3).abs()),
            "{:?}",
            s.system
        );
    }
}

#[test]
fn the_phase_margin_a_delay_takes_is_its_phase_at_the_crossover() {
    // A pure delay T and a current loop ω_c leave |L| nearly as it was, so at the crossover
    // ω_gc they take ω_gc T + atan(ω_gc / ω_c) of phase: the identity the computed margins
    // must meet.
    use flexjoint_study::loops::{design_all, industrial_factor, industrial_margins};
    let robot = Scara::default();
    let cfg = StudyConfig::smoke();
    let designs = design_all(&Transfers::new(&robot).unwrap(), &cfg).unwrap();
    let d = designs.get(flexjoint_runtime::lti::Output::Q, flexjoint_study::System::Original);
    for (delay, wc) in [(1usize, None), (3, None), (1, Some(2.0 * std::f64::consts::PI * 200.0))] {
        let t = delay as f64 * cfg.period;
        let factor = industrial_factor(t, wc);
        for (i, row) in d.rows.iter().enumerate() {
            let (m, _) = industrial_margins(d, i, &factor, cfg.period);
            let lost = row.margins.phase_deg - m.phase_deg;
            let w = row.achieved.crossover;
            let want = (w * t + wc.map_or(0.0, |c| (w / c).atan())).to_degrees();
            assert!(
                (lost - want).abs() <= 0.02 * want + 0.01,
                "axis {}: lost {lost}°, ω_gc T = {want}°",
                i + 1
            );
        }
    }
}

#[test]
fn the_studys_industrial_path_with_every_part_off_reproduces_its_thesis_loop_bit_for_bit() {
    // The whole study with the industrial loop set to link sensing, no delay and instant
    // torque: every industrial-loop row (steps and tracking) equals its thesis-loop row.
    let robot = Scara::default();
    let cfg = StudyConfig {
        actuators: vec![Actuators::Ideal],
        industrial_loop: LoopModel {
            sensing: Sensing::Link { noise: 0.0 },
            delay: 0,
            current_loop: false,
            ..LoopModel::industrial(2e-3)
        },
        ..StudyConfig::smoke()
    };
    let r = flexjoint_study::run(&robot, &cfg, &mut |_, _, _| {}).unwrap();
    assert!(r.industrial.len() >= 7 * 4, "{}", r.industrial.len());
    for x in &r.industrial {
        let twin = r
            .rows
            .iter()
            .find(|t| {
                t.experiment == x.experiment
                    && t.system == x.system
                    && t.moved_axis == x.moved_axis
                    && t.target == x.target
                    && t.axis == x.axis
                    && t.actuators == x.actuators
            })
            .unwrap_or_else(|| panic!("no thesis-loop row for {x:?}"));
        assert_eq!(x.metrics, twin.metrics, "{:?}", x.system);
        assert_eq!(x.estimation_rmse, twin.estimation_rmse);
    }
    let industrial: Vec<_> = r
        .tracking
        .iter()
        .filter(|x| x.loop_setting == LoopSetting::Industrial)
        .collect();
    assert!(industrial.len() >= 3 * 7 * 2);
    for x in industrial {
        let twin = r
            .tracking
            .iter()
            .find(|t| {
                t.loop_setting == LoopSetting::Thesis
                    && t.experiment == x.experiment
                    && t.system == x.system
                    && t.profile == x.profile
                    && t.axis == x.axis
            })
            .unwrap();
        assert_eq!((x.rmse, x.max_error), (twin.rmse, twin.max_error), "{:?}", x.system);
    }
}
