//! The time derivatives of the inverse dynamics, d/dt and d²/dt² of τ = M q̈ + n, that the
//! laws use: derived in one recursion by the generator, checked against (1) the numeric
//! Newton–Euler algorithm differentiated by finite differences along a polynomial
//! trajectory (an independent algorithm) and (2) their composition from the separately
//! derived M, Ṁ, M̈, ṅ, n̈ (composed here); the same for the laws' staged program. And C(q, q̇) v without the C table, against
//! the numeric recursion's polarization (n(q̇ + v) − n(q̇ − v)) / 4 and C v.

use flexjoint_cli::robot::builtin_descriptions_dir;
use flexjoint_codegen::RobotModel;
use flexjoint_generated::RigidDynamics;
use flexjoint_runtime::rnea::{RneaData, rnea};
use flexjoint_tests::{Rng, rel_err};

/// M x + P y + R z + v, written here (the composition of the separately derived matrices).
fn compose<const N: usize>(terms: [(&[[f64; N]; N], &[f64; N]); 3], v: [f64; N]) -> [f64; N] {
    let mut out = v;
    for (m, x) in terms {
        for (o, row) in out.iter_mut().zip(m) {
            *o += row.iter().zip(x).map(|(a, b)| a * b).sum::<f64>();
        }
    }
    out
}

fn check<R: RigidDynamics<N>, const N: usize>(robot: &R, name: &str) {
    let model = RobotModel::load_dir(&builtin_descriptions_dir().join(name)).unwrap();
    let mut data = RneaData::new(&model);
    let mut rng = Rng::new(17);
    for _ in 0..10 {
        // q(t) = a + b t + c t²/2 + d t³/6 + e t⁴/24: its derivatives at t are exact.
        let k: [[f64; N]; 5] = std::array::from_fn(|o| rng.array(-1.5, 1.5).map(|x: f64| x * (1 + o) as f64));
        let at = |t: f64, order: usize| -> [f64; N] {
            std::array::from_fn(|j| {
                let mut v = 0.0;
                let mut f = 1.0;
                for (p, c) in k.iter().enumerate().skip(order) {
                    v += c[j] * t.powi((p - order) as i32) / f;
                    f *= (p - order + 1) as f64;
                }
                v
            })
        };
        let mut tau = |t: f64| -> Vec<f64> { rnea(&model, &mut data, &at(t, 0), &at(t, 1), &at(t, 2)).to_vec() };
        let h = 1e-3;
        let (p2, p1, m1, m2) = (tau(2.0 * h), tau(h), tau(-h), tau(-2.0 * h));
        let t0 = tau(0.0);
        // Fourth-order central differences.
        let fd1: Vec<f64> = (0..N)
            .map(|i| (-p2[i] + 8.0 * p1[i] - 8.0 * m1[i] + m2[i]) / (12.0 * h))
            .collect();
        let fd2: Vec<f64> = (0..N)
            .map(|i| (-p2[i] + 16.0 * p1[i] - 30.0 * t0[i] + 16.0 * m1[i] - m2[i]) / (12.0 * h * h))
            .collect();
        let (q, qd, qdd, q3, q4) = (at(0.0, 0), at(0.0, 1), at(0.0, 2), at(0.0, 3), at(0.0, 4));
        let d1 = robot.inverse_dynamics_dot(&q, &qd, &qdd, &q3);
        let d2 = robot.inverse_dynamics_ddot(&q, &qd, &qdd, &q3, &q4);
        let (e1, e2) = (rel_err(&d1, &fd1), rel_err(&d2, &fd2));
        assert!(
            e1 < 1e-7,
            "{name}: d/dt τ vs finite differences of the numeric RNEA: {e1:e}\n{d1:?}\n{fd1:?}"
        );
        assert!(
            e2 < 1e-5,
            "{name}: d²/dt² τ vs finite differences of the numeric RNEA: {e2:e}\n{d2:?}\n{fd2:?}"
        );
        let (m, md, mdd) = (
            robot.mass_matrix(&q),
            robot.mass_matrix_dot(&q, &qd),
            robot.mass_matrix_ddot(&q, &qd, &qdd),
        );
        let zero = [[0.0; N]; N];
        let c1 = compose(
            [(&md, &qdd), (&m, &q3), (&zero, &q3)],
            robot.nonlinear_effects_dot(&q, &qd, &qdd),
        );
        let twice_md = md.map(|r| r.map(|x| 2.0 * x));
        let c2 = compose(
            [(&mdd, &qdd), (&twice_md, &q3), (&m, &q4)],
            robot.nonlinear_effects_ddot(&q, &qd, &qdd, &q3),
        );
        assert!(
            rel_err(&d1, &c1) < 1e-12,
            "{name}: d/dt τ vs Ṁ q̈ + M q⁽³⁾ + ṅ: {:e}",
            rel_err(&d1, &c1)
        );
        assert!(
            rel_err(&d2, &c2) < 1e-12,
            "{name}: d²/dt² τ vs M̈ q̈ + 2Ṁ q⁽³⁾ + M q⁽⁴⁾ + n̈: {:e}",
            rel_err(&d2, &c2)
        );
        // The laws' staged program computes the same from its own derivation (Ṁ q̈ + ṅ as
        // the derivative of τ with q⁽³⁾ held at zero), sharing its stages' values.
        let st = robot
            .law_stages(&q, &qd, |_, _| Ok(qdd), |_, _, _| Ok((q3, q4)))
            .unwrap();
        let mq3 = compose([(&m, &q3), (&zero, &q3), (&zero, &q3)], st.rate.torque_rate);
        let (m_err, n_err) = (
            rel_err(st.rate.mass_matrix.as_flattened(), m.as_flattened()),
            rel_err(&st.rate.nonlinear_effects, &robot.nonlinear_effects(&q, &qd)),
        );
        let (r_fd, r_c) = (rel_err(&mq3, &fd1), rel_err(&mq3, &c1));
        let (a_fd, a_c) = (
            rel_err(&st.torque_acceleration, &fd2),
            rel_err(&st.torque_acceleration, &c2),
        );
        assert!(
            m_err < 1e-12 && n_err < 1e-12,
            "{name}: staged M {m_err:e}, n {n_err:e}"
        );
        assert!(
            r_fd < 1e-7 && r_c < 1e-12,
            "{name}: staged Ṁ q̈ + ṅ (+ M q⁽³⁾) vs finite differences {r_fd:e}, composed {r_c:e}"
        );
        assert!(
            a_fd < 1e-5 && a_c < 1e-12,
            "{name}: staged d²/dt² τ vs finite differences {a_fd:e}, composed {a_c:e}"
        );
        assert_eq!(
            (st.rate.qdd, st.qddd, st.qdddd),
            (qdd, q3, q4),
            "{name}: the stages keep the closures' choices"
        );
    }
}

fn coriolis_product<R: RigidDynamics<N>, const N: usize>(robot: &R, name: &str) {
    let model = RobotModel::load_dir(&builtin_descriptions_dir().join(name)).unwrap();
    let mut data = RneaData::new(&model);
    let mut rng = Rng::new(23);
    let zero = [0.0; N];
    for _ in 0..10 {
        let (q, qd, v): ([f64; N], [f64; N], [f64; N]) =
            (rng.array(-3.0, 3.0), rng.array(-2.0, 2.0), rng.array(-2.0, 2.0));
        let plus: [f64; N] = std::array::from_fn(|j| qd[j] + v[j]);
        let minus: [f64; N] = std::array::from_fn(|j| qd[j] - v[j]);
        let a = rnea(&model, &mut data, &q, &plus, &zero).to_vec();
        let b = rnea(&model, &mut data, &q, &minus, &zero).to_vec();
        let polarized: Vec<f64> = a.iter().zip(&b).map(|(x, y)| (x - y) / 4.0).collect();
        let cv = robot.coriolis_product(&q, &qd, &v);
        let e = rel_err(&cv, &polarized);
        assert!(e < 1e-10, "{name}: C(q, q̇) v vs the numeric RNEA's polarization: {e:e}");
        let c = robot.coriolis_matrix(&q, &qd);
        let by_c: Vec<f64> = c
            .iter()
            .map(|row| row.iter().zip(&v).map(|(x, y)| x * y).sum())
            .collect();
        assert!(
            rel_err(&cv, &by_c) < 1e-12,
            "{name}: C(q, q̇) v vs C v: {:e}",
            rel_err(&cv, &by_c)
        );
    }
}

#[test]
fn coriolis_product_matches_the_numeric_recursion_and_the_c_table() {
    coriolis_product(&flexjoint_generated::scara2::Robot, "scara2");
    coriolis_product(&flexjoint_generated::rr_vertical::Robot, "rr_vertical");
    coriolis_product(&flexjoint_generated::scara4::Robot, "scara4");
    coriolis_product(&flexjoint_generated::ur5::Robot, "ur5");
    coriolis_product(&flexjoint_generated::panda::Robot, "panda");
}

#[test]
fn inverse_dynamics_derivatives_match_the_numeric_recursion_and_their_composition() {
    check(&flexjoint_generated::scara2::Robot, "scara2");
    check(&flexjoint_generated::rr_vertical::Robot, "rr_vertical");
    check(&flexjoint_generated::scara4::Robot, "scara4");
    check(&flexjoint_generated::ur5::Robot, "ur5");
    check(&flexjoint_generated::panda::Robot, "panda");
}
