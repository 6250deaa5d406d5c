//! The run-time backend (derived programs executed by tapes) against the compiled generated
//! code of every built-in robot: rigid quantities, the four laws, the closed-form transfer
//! coefficients of every joint pair, and the loop LDLᵀ against the unrolled one. The tape
//! performs the emitted arithmetic with the emitted constants, so they must be equal.

use flexjoint_cli::robot::builtin_descriptions_dir;
use flexjoint_codegen::RobotModel;
use flexjoint_generated::{ElasticDynamics, RigidDynamics, solve_ldlt};
use flexjoint_runtime::control::Law;
use flexjoint_runtime::plant::State;
use flexjoint_runtime::program::InterpretedElastic;
use flexjoint_tests::{Rng, flat, rel_err};

fn model(name: &str) -> RobotModel {
    RobotModel::load_dir(&builtin_descriptions_dir().join(name)).unwrap()
}

fn compare<C: ElasticDynamics<N>, const N: usize>(compiled: &C, model: &RobotModel, seed: u64) {
    let name = model.name.as_str();
    let run = InterpretedElastic::<N>::new(model).unwrap();
    assert_eq!(run.name(), name);
    assert_eq!(run.joint_names(), compiled.joint_names());
    // Generated code prints each constant as the shortest decimal within 4 ulps (0.96, not
    // 0.9599999999999999); the run-time backend uses the same values.
    let fields = |d: &flexjoint_generated::Drive<N>| -> Vec<f64> {
        [
            d.gear_ratio,
            d.rotor_inertia,
            d.stiffness,
            d.transmission_damping,
            d.link_damping,
            d.motor_damping,
            d.torque_constant,
            d.friction_max,
            d.friction_speed,
        ]
        .iter()
        .flatten()
        .copied()
        .collect()
    };
    for (a, b) in fields(run.drive()).iter().zip(fields(compiled.drive())) {
        assert_eq!(*a, b, "{name}");
    }
    let mut rng = Rng::new(seed);
    let mut worst = 0.0f64;
    let mut check = |what: &str, a: &[f64], b: &[f64], tol: f64| {
        let e = rel_err(a, b);
        assert!(e <= tol, "{name}: {what}: {e:e}");
        worst = worst.max(e);
    };
    for _ in 0..20 {
        let q: [f64; N] = rng.array(-2.5, 2.5);
        let qd: [f64; N] = rng.array(-2.0, 2.0);
        let qdd: [f64; N] = rng.array(-5.0, 5.0);
        let q3: [f64; N] = rng.array(-10.0, 10.0);
        check("M", &flat(&run.mass_matrix(&q)), &flat(&compiled.mass_matrix(&q)), 0.0);
        let (a, b) = (run.christoffel(&q), compiled.christoffel(&q));
        let (a, b): (Vec<f64>, Vec<f64>) = (a.iter().flat_map(flat).collect(), b.iter().flat_map(flat).collect());
        check("christoffel", &a, &b, 0.0);
        check(
            "C",
            &flat(&run.coriolis_matrix(&q, &qd)),
            &flat(&compiled.coriolis_matrix(&q, &qd)),
            0.0,
        );
        check("g", &run.gravity_torque(&q), &compiled.gravity_torque(&q), 0.0);
        check("U", &[run.potential_energy(&q)], &[compiled.potential_energy(&q)], 0.0);
        check(
            "n",
            &run.nonlinear_effects(&q, &qd),
            &compiled.nonlinear_effects(&q, &qd),
            0.0,
        );
        check(
            "Mdot",
            &flat(&run.mass_matrix_dot(&q, &qd)),
            &flat(&compiled.mass_matrix_dot(&q, &qd)),
            0.0,
        );
        check(
            "Mddot",
            &flat(&run.mass_matrix_ddot(&q, &qd, &qdd)),
            &flat(&compiled.mass_matrix_ddot(&q, &qd, &qdd)),
            0.0,
        );
        check(
            "ndot",
            &run.nonlinear_effects_dot(&q, &qd, &qdd),
            &compiled.nonlinear_effects_dot(&q, &qd, &qdd),
            0.0,
        );
        check(
            "nddot",
            &run.nonlinear_effects_ddot(&q, &qd, &qdd, &q3),
            &compiled.nonlinear_effects_ddot(&q, &qd, &qdd, &q3),
            0.0,
        );
        let q4: [f64; N] = rng.array(-20.0, 20.0);
        check(
            "coriolis_product",
            &run.coriolis_product(&q, &qd, &q4),
            &compiled.coriolis_product(&q, &qd, &q4),
            0.0,
        );
        check(
            "inverse_dynamics_dot",
            &run.inverse_dynamics_dot(&q, &qd, &qdd, &q3),
            &compiled.inverse_dynamics_dot(&q, &qd, &qdd, &q3),
            0.0,
        );
        check(
            "inverse_dynamics_ddot",
            &run.inverse_dynamics_ddot(&q, &qd, &qdd, &q3, &q4),
            &compiled.inverse_dynamics_ddot(&q, &qd, &qdd, &q3, &q4),
            0.0,
        );
        let (a, b) = (
            run.mass_matrix_and_bias(&q, &qd),
            compiled.mass_matrix_and_bias(&q, &qd),
        );
        check("mass_matrix_and_bias M", a.0.as_flattened(), b.0.as_flattened(), 0.0);
        check("mass_matrix_and_bias n", &a.1, &b.1, 0.0);
        // The laws' staged program: tape = compiled to the bit, with the caller's closures
        // choosing q̈, q⁽³⁾ and q⁽⁴⁾ in between.
        let q4: [f64; N] = rng.array(-20.0, 20.0);
        let (a, b) = (
            run.law_stages(&q, &qd, |_, _| Ok(qdd), |_, _, _| Ok((q3, q4))).unwrap(),
            compiled
                .law_stages(&q, &qd, |_, _| Ok(qdd), |_, _, _| Ok((q3, q4)))
                .unwrap(),
        );
        check(
            "law_stages M",
            a.rate.mass_matrix.as_flattened(),
            b.rate.mass_matrix.as_flattened(),
            0.0,
        );
        check(
            "law_stages n",
            &a.rate.nonlinear_effects,
            &b.rate.nonlinear_effects,
            0.0,
        );
        check("law_stages Ṁq̈ + ṅ", &a.rate.torque_rate, &b.rate.torque_rate, 0.0);
        check(
            "law_stages d²τ/dt²",
            &a.torque_acceleration,
            &b.torque_acceleration,
            0.0,
        );
        let rate = run.law_stages_rate(&q, &qd, |_, _| Ok(qdd)).unwrap();
        check("law_stages_rate", &rate.torque_rate, &b.rate.torque_rate, 0.0);
        // The loop LDLᵀ performs the unrolled one's operations in its order: identical.
        let m = compiled.mass_matrix(&q);
        assert_eq!(solve_ldlt(&m, &qdd), compiled.solve_mass_matrix(&m, &qdd), "{name}");

        let x = State {
            q,
            qd,
            theta: std::array::from_fn(|i| q[i] + 0.01 * qd[i]),
            thetad: std::array::from_fn(|i| qd[i] - 0.1 * q[i]),
        };
        for law in [Law::Elastic, Law::DirectDamped, Law::RelativeDamped, Law::Ejm] {
            let (a, b) = (
                law.torque(&run, &x, |_, _| q3, true).unwrap(),
                law.torque(compiled, &x, |_, _| q3, true).unwrap(),
            );
            check(&format!("{law:?} tau"), &a.tau, &b.tau, 0.0);
            check(&format!("{law:?} qdd"), &a.qdd, &b.qdd, 0.0);
        }
        for i in 0..N {
            for j in (i + 1)..N {
                for theta in [false, true] {
                    let (a, b) = (
                        run.transfer_pair(&q, i, j, theta).unwrap(),
                        compiled.transfer_pair(&q, i, j, theta).unwrap(),
                    );
                    assert_eq!((a.den_len, a.num_len), (b.den_len, b.num_len));
                    check("transfer den", &a.den, &b.den, 0.0);
                    for r in 0..2 {
                        for c in 0..2 {
                            check("transfer num", &a.num[r][c], &b.num[r][c], 0.0);
                        }
                    }
                }
                for s in flexjoint_generated::DecouplerStructure::ALL {
                    let (a, b) = (run.decoupler_pair(&q, i, j, s), compiled.decoupler_pair(&q, i, j, s));
                    assert_eq!(a.is_some(), b.is_some(), "{name} ({i}, {j}) {s:?}");
                    for (ra, rb) in a
                        .iter()
                        .flat_map(|a| a.entries.iter().flatten())
                        .zip(b.iter().flat_map(|b| b.entries.iter().flatten()))
                    {
                        assert_eq!(ra.order, rb.order, "{name} ({i}, {j}) {s:?}");
                        check("decoupler den", ra.den(), rb.den(), 0.0);
                        check("decoupler num", ra.num(), rb.num(), 0.0);
                        check("decoupler feedthrough", &[ra.feedthrough], &[rb.feedthrough], 0.0);
                    }
                }
            }
        }
    }
    assert!(run.transfer_pair(&[0.0; N], 0, N, false).is_none());
    eprintln!("{name}: worst relative difference {worst:e}");
}

#[test]
fn the_run_time_backend_computes_what_the_generated_code_computes() {
    compare(&flexjoint_generated::scara2::Robot, &model("scara2"), 1);
    compare(&flexjoint_generated::rr_vertical::Robot, &model("rr_vertical"), 2);
    compare(&flexjoint_generated::scara4::Robot, &model("scara4"), 3);
    compare(&flexjoint_generated::ur5::Robot, &model("ur5"), 4);
}

// A robot with mimic joints (tests/robots/mimic_gripper: multipliers ±1, −1.3, a chain, a
// prismatic follower), compiled by the macro.
flexjoint_macros::robot!("robots/mimic_gripper");

#[test]
fn with_mimic_joints_too() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/mimic_gripper");
    compare(&mimic_gripper::Robot, &RobotModel::load_dir(&dir).unwrap(), 5);
}

#[test]
fn a_description_it_cannot_run_is_an_error() {
    let e = InterpretedElastic::<3>::new(&model("scara2")).unwrap_err();
    assert!(
        e.to_string().contains("has 2 joints; this command was built for 3"),
        "{e}"
    );
    let mut rigid = model("scara2");
    rigid.transmissions = None;
    let e = InterpretedElastic::<2>::new(&rigid).unwrap_err();
    assert!(e.to_string().contains("no transmission table"), "{e}");
}
