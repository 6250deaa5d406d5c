//! The linearized elastic-joint model of the whole arm (every axis, with the gravity
//! stiffness ∂g/∂q): its A and B against a finite-difference linearization of the nonlinear
//! plant's state derivative about the equilibrium at q₀, and its frequency response by two
//! numeric paths (C(jωI − A)⁻¹B and the second-order impedance form).

use flexjoint_generated::{ElasticDynamics, RigidDynamics};
use flexjoint_runtime::lti::{Output, StateSpace};
use flexjoint_runtime::plant::{Input, Model, Plant, State};
use flexjoint_tests::Rng;

fn to_vec<const N: usize>(x: &State<N>) -> Vec<f64> {
    [x.q, x.qd, x.theta, x.thetad].concat()
}

fn from_vec<const N: usize>(v: &[f64]) -> State<N> {
    let part = |k: usize| -> [f64; N] { std::array::from_fn(|i| v[k * N + i]) };
    State {
        q: part(0),
        qd: part(1),
        theta: part(2),
        thetad: part(3),
    }
}

fn check<R: ElasticDynamics<N>, const N: usize>(robot: &R, name: &str, seed: u64) {
    let d = *robot.drive();
    let mut plant = Plant::new(robot, d, Model::Industrial);
    plant.motor_friction = false;
    plant.input = Input::MotorTorque;
    let mut rng = Rng::new(seed);
    for _ in 0..3 {
        let q0: [f64; N] = rng.array(-1.2, 1.2);
        // The equilibrium at q₀: the springs hold gravity, the motors hold the springs.
        let g = robot.gravity_torque(&q0);
        let theta0: [f64; N] = std::array::from_fn(|i| q0[i] + g[i] / d.stiffness[i]);
        let u0: [f64; N] = std::array::from_fn(|i| g[i] / d.gear_ratio[i]);
        let x0 = State {
            q: q0,
            qd: [0.0; N],
            theta: theta0,
            thetad: [0.0; N],
        };
        let at_rest = to_vec(&plant.derivative(&x0, &u0).unwrap());
        assert!(
            at_rest.iter().all(|v| v.abs() < 1e-6),
            "{name}: not an equilibrium: {at_rest:?}"
        );
        let ss = StateSpace::of_robot(robot, &q0).unwrap();
        let x = to_vec(&x0);
        let f = |x: &[f64], u: &[f64; N]| to_vec(&plant.derivative(&from_vec::<N>(x), u).unwrap());
        // Central differences, column by column, in x and in u.
        for c in 0..4 * N {
            let h = 1e-6 * x[c].abs().max(1e-2);
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[c] += h;
            xm[c] -= h;
            let (fp, fm) = (f(&xp, &u0), f(&xm, &u0));
            for r in 0..4 * N {
                let fd = (fp[r] - fm[r]) / (2.0 * h);
                let row_scale = (0..4 * N).map(|k| ss.a[(r, k)].abs()).fold(1e-300, f64::max);
                assert!(
                    (ss.a[(r, c)] - fd).abs() <= 1e-6 * row_scale,
                    "{name}: A[{r}][{c}] = {} vs finite differences {fd} (row scale {row_scale:e})",
                    ss.a[(r, c)]
                );
            }
        }
        for c in 0..N {
            let h = 1e-6 * u0[c].abs().max(1e-2);
            let (mut up, mut um) = (u0, u0);
            up[c] += h;
            um[c] -= h;
            let (fp, fm) = (f(&x, &up), f(&x, &um));
            for r in 0..4 * N {
                let fd = (fp[r] - fm[r]) / (2.0 * h);
                let b = ss.b[(r, c)];
                assert!(
                    (b - fd).abs() <= 1e-6 * b.abs().max(1.0),
                    "{name}: B[{r}][{c}] = {b} vs {fd}"
                );
            }
        }
        // With gravity compensation, τ_m = u₀ + δc + K_r⁻¹ (g(q) − g(q₀)): the motor rows gain K_g/b.
        let comp = ss.clone().with_gravity_compensation().unwrap();
        let fc = |x: &[f64]| {
            let st = from_vec::<N>(x);
            let gq = robot.gravity_torque(&st.q);
            let u: [f64; N] = std::array::from_fn(|i| u0[i] + (gq[i] - g[i]) / d.gear_ratio[i]);
            to_vec(&plant.derivative(&st, &u).unwrap())
        };
        for c in 0..N {
            let h = 1e-6 * x[c].abs().max(1e-2);
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[c] += h;
            xm[c] -= h;
            let (fp, fm) = (fc(&xp), fc(&xm));
            for r in 0..4 * N {
                let fd = (fp[r] - fm[r]) / (2.0 * h);
                let row_scale = (0..4 * N).map(|k| comp.a[(r, k)].abs()).fold(1e-300, f64::max);
                assert!(
                    (comp.a[(r, c)] - fd).abs() <= 1e-6 * row_scale,
                    "{name}, compensated: A[{r}][{c}] = {} vs {fd}",
                    comp.a[(r, c)]
                );
            }
        }
        // Two numeric paths to G(jω) agree, gravity stiffness included (and compensated).
        for (w, m) in [0.3, 3.0, 30.0, 300.0].into_iter().flat_map(|w| [(w, &ss), (w, &comp)]) {
            let a = m.freq_response(Output::Q, w).unwrap();
            let b = m.freq_response_impedance(Output::Q, w).unwrap();
            let scale = b.iter().map(|c| c.norm()).fold(0.0, f64::max);
            let err = (&a - &b).iter().map(|c| c.norm()).fold(0.0, f64::max) / scale;
            assert!(
                err < 1e-9,
                "{name}: G(j{w}) by (jωI − A)⁻¹ vs the impedance form: {err:e}"
            );
        }
    }
}

#[test]
fn the_whole_arm_linearization_matches_finite_differences() {
    check(&flexjoint_generated::rr_vertical::Robot, "rr_vertical", 1);
    check(&flexjoint_generated::ur5::Robot, "ur5", 2);
    check(&flexjoint_generated::panda::Robot, "panda", 3);
}

/// The same on a six-joint arm this test writes (the run-time backend: no generated code).
#[test]
fn a_six_joint_arm_written_by_the_test_linearizes_like_finite_differences() {
    let dir = tempfile::tempdir().unwrap();
    flexjoint_tests::write_six_joint_arm(dir.path());
    let model = flexjoint_codegen::RobotModel::load_dir(dir.path()).unwrap();
    let six = flexjoint_runtime::program::InterpretedElastic::<6>::new(&model).unwrap();
    check(&six, "six", 4);
}

/// Gravity along scara2's joint axes: its gravity stiffness is zero, so its linearized model
/// (and the study's pair results) do not change with the term.
#[test]
fn scara2_has_no_gravity_stiffness() {
    let mut rng = Rng::new(9);
    for _ in 0..20 {
        let q: [f64; 2] = rng.array(-3.0, 3.0);
        let k = flexjoint_generated::scara2::Robot.gravity_stiffness(&q);
        assert!(k.iter().flatten().all(|v| v.abs() < 1e-12), "{k:?}");
    }
}

/// rr_vertical's is not zero, and shifts the model: the stiffness the linearization adds is
/// the size of a link's weight times its arm, against K.
#[test]
fn a_vertical_arm_has_gravity_stiffness_that_changes_the_model() {
    let r = flexjoint_generated::rr_vertical::Robot;
    let q0 = [0.3, 0.5];
    let k = r.gravity_stiffness(&q0);
    assert!(k[0][0].abs() > 1.0, "{k:?}");
    let with = StateSpace::of_robot(&r, &q0).unwrap();
    let without = StateSpace::of_drive(&r.mass_matrix(&q0), r.drive()).unwrap();
    let (gw, gwo) = (
        with.freq_response(Output::Q, 0.01).unwrap(),
        without.freq_response(Output::Q, 0.01).unwrap(),
    );
    assert!(
        (gw[(0, 0)] - gwo[(0, 0)]).norm() > 1e-6 * gwo[(0, 0)].norm(),
        "no change at low frequency"
    );
}
