//! Closed-form transfer functions vs the numeric state-space model (issue 5).

use flexjoint_generated::ElasticDynamics;
use flexjoint_runtime::lti::{C64, Output, StateSpace, Tf2};
use flexjoint_tests::Rng;

fn grid() -> Vec<f64> {
    (0..=36).map(|k| 10f64.powf(-2.0 + 6.0 * k as f64 / 36.0)).collect()
}

/// max over ω and entries of |G_closed − G_numeric| / max_ij |G_numeric|.
fn compare(tf: &Tf2, ss: &StateSpace, out: Output) -> f64 {
    let tf = if matches!(out, Output::Qd | Output::Thetad) {
        tf.derivative()
    } else {
        *tf
    };
    let mut worst = 0.0f64;
    for w in grid() {
        let g = tf.eval(C64::new(0.0, w));
        let h = ss.freq_response(out, w).unwrap();
        let scale = (0..2)
            .flat_map(|i| (0..2).map(move |j| (i, j)))
            .map(|(i, j)| h[(i, j)].norm())
            .fold(0.0, f64::max);
        for i in 0..2 {
            for j in 0..2 {
                worst = worst.max((g[i][j] - h[(i, j)]).norm() / scale);
            }
        }
    }
    worst
}

/// Every root of the closed-form denominator is a pole of A (nearest eigenvalue).
fn poles_match(tf: &Tf2, ss: &StateSpace) -> f64 {
    let eig = ss.poles();
    tf.den
        .roots()
        .iter()
        .map(|r| {
            eig.iter()
                .map(|e| (r - e).norm() / e.norm().max(1.0))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

fn check_robot<R: ElasticDynamics<2> + Default>(name: &str, q: impl Fn(&[f64; 2]) -> (Tf2, Tf2)) {
    let mut rng = Rng::new(71);
    for _ in 0..24 {
        let q0: [f64; 2] = rng.array(-2.5, 2.5);
        let (tq, tth) = q(&q0);
        let ss = StateSpace::of_drive(&R::default().mass_matrix(&q0), R::default().drive()).unwrap();
        for (tf, out) in [
            (&tq, Output::Q),
            (&tq, Output::Qd),
            (&tth, Output::Theta),
            (&tth, Output::Thetad),
        ] {
            let e = compare(tf, &ss, out);
            assert!(
                e <= 1e-9,
                "{name} at q0 = {q0:?}: G_{out:?} closed form vs state space: {e:e}"
            );
        }
        let pe = poles_match(&tq, &ss);
        assert!(
            pe <= 1e-6,
            "{name}: a closed-form pole is not an eigenvalue of A ({pe:e})"
        );
        assert_eq!(tq.den.coeffs()[0], 1.0, "den is monic");
    }
}

#[test]
fn scara2_closed_form_matches_state_space() {
    use flexjoint_generated::scara2 as r;
    check_robot::<r::Robot>("scara2", |q| {
        let (a, b) = (r::transfer_q(q), r::transfer_theta(q));
        (Tf2::from_arrays(&a.den, &a.num), Tf2::from_arrays(&b.den, &b.num))
    });
}

#[test]
fn rr_vertical_closed_form_matches_state_space() {
    use flexjoint_generated::rr_vertical as r;
    check_robot::<r::Robot>("rr_vertical", |q| {
        let (a, b) = (r::transfer_q(q), r::transfer_theta(q));
        (Tf2::from_arrays(&a.den, &a.num), Tf2::from_arrays(&b.den, &b.num))
    });
}

#[test]
fn ur5_pair_with_the_others_locked_matches_state_space() {
    use flexjoint_generated::ur5 as r;
    let mut rng = Rng::new(72);
    for _ in 0..20 {
        let q0: [f64; 6] = rng.array(-2.5, 2.5);
        let m = flexjoint_generated::RigidDynamics::<6>::mass_matrix(&r::Robot, &q0);
        let ss = StateSpace::pair_of_drive(&m, r::Robot.drive(), 1, 2).unwrap();
        let (a, b) = (r::transfer_q_1_2(&q0), r::transfer_theta_1_2(&q0));
        let (tq, tth) = (Tf2::from_arrays(&a.den, &a.num), Tf2::from_arrays(&b.den, &b.num));
        for (tf, out) in [(&tq, Output::Q), (&tth, Output::Theta), (&tth, Output::Thetad)] {
            let e = compare(tf, &ss, out);
            assert!(e <= 1e-9, "ur5 (2,3) at {q0:?}: G_{out:?}: {e:e}");
        }
    }
}

#[test]
fn the_rigid_body_pole_is_at_zero_and_the_rest_are_stable() {
    let q0 = [0.3, -0.8];
    let g = flexjoint_generated::scara2::transfer_q(&q0);
    let tf = Tf2::from_arrays(&g.den, &g.num);
    let roots = tf.den.roots();
    let at_zero = roots.iter().filter(|r| r.norm() < 1e-9).count();
    assert_eq!(at_zero, 1, "one pole at s = 0 after cancelling the common s: {roots:?}");
    assert!(
        roots.iter().filter(|r| r.norm() >= 1e-9).all(|r| r.re < 0.0),
        "{roots:?}"
    );
}

#[test]
fn both_numeric_paths_and_the_closed_form_agree() {
    // sI − A (balanced, double-double refinement) and the second-order impedance form.
    use flexjoint_generated::ur5 as r;
    let mut rng = Rng::new(73);
    for _ in 0..10 {
        let q0: [f64; 6] = rng.array(-2.5, 2.5);
        let m = flexjoint_generated::RigidDynamics::<6>::mass_matrix(&r::Robot, &q0);
        let ss = StateSpace::pair_of_drive(&m, r::Robot.drive(), 0, 1).unwrap();
        let a = r::transfer_theta_0_1(&q0);
        let tf = Tf2::from_arrays(&a.den, &a.num);
        for w in grid() {
            let g = tf.eval(C64::new(0.0, w));
            let h = ss.freq_response(Output::Theta, w).unwrap();
            let z = ss.freq_response_impedance(Output::Theta, w).unwrap();
            let sc = (0..4).map(|k| z[(k / 2, k % 2)].norm()).fold(0.0, f64::max);
            for k in 0..4 {
                let (i, j) = (k / 2, k % 2);
                assert!(
                    (g[i][j] - z[(i, j)]).norm() <= 1e-9 * sc,
                    "closed vs impedance at ω = {w}"
                );
                assert!(
                    (h[(i, j)] - z[(i, j)]).norm() <= 1e-9 * sc,
                    "state space vs impedance at ω = {w}"
                );
            }
        }
    }
}
