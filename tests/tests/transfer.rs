//! Closed-form transfer functions vs the numeric state-space model (issue 5), with the
//! gravity stiffness where gravity loads the pair (issue 26).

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
        let ss = StateSpace::of_robot(&R::default(), &q0).unwrap();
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

/// ur5's pair (i, j) at q0, the others locked: the 2×2 blocks of M and of ∂g/∂q.
fn pair_with_gravity(q0: &[f64; 6], i: usize, j: usize) -> StateSpace {
    use flexjoint_generated::{RigidDynamics, ur5 as r};
    let (m, kg) = (r::Robot.mass_matrix(q0), r::Robot.gravity_stiffness(q0));
    let block = nalgebra::DMatrix::from_fn(2, 2, |a, b| kg[[i, j][a]][[i, j][b]]);
    StateSpace::pair_of_drive(&m, r::Robot.drive(), i, j)
        .unwrap()
        .with_gravity_stiffness(&block)
        .unwrap()
}

#[test]
fn ur5_pair_with_the_others_locked_matches_state_space() {
    use flexjoint_generated::ur5 as r;
    let mut rng = Rng::new(72);
    for _ in 0..20 {
        let q0: [f64; 6] = rng.array(-2.5, 2.5);
        let ss = pair_with_gravity(&q0, 1, 2);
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
        let ss = pair_with_gravity(&q0, 0, 1);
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

/// Where rr_vertical's gravity stiffness vanishes (q = 0: gravity torque at its largest,
/// its derivative zero) the gravity form's common factor s is cancelled at run time: the
/// same degrees as the gravity-free form, one pole at s = 0, and the state space's G.
/// Where only joint 2's stiffness vanishes (q₁ + q₂ = 0) nothing is common and G keeps
/// the rigid pole of joint 2.
#[test]
fn a_vanishing_gravity_stiffness_cancels_exactly() {
    use flexjoint_generated::{ElasticDynamics, RigidDynamics, rr_vertical as r};
    let robot = r::Robot;
    let kg = robot.gravity_stiffness(&[0.0, 0.0]);
    assert_eq!(kg, [[0.0; 2]; 2], "rr_vertical: ∂g/∂q = 0 at q = 0");
    let fixed = r::transfer_q(&[0.0, 0.0]);
    assert_eq!(fixed.den.len(), 9, "the gravity form keeps det P's degree 8");
    for (q0, den_len, at_zero) in [([0.0, 0.0], 8, 1), ([0.7, -0.7], 9, 1), ([0.4, 0.3], 9, 0)] {
        let ss = StateSpace::of_robot(&robot, &q0).unwrap();
        for theta in [false, true] {
            let c = robot.transfer_pair(&q0, 0, 1, theta).unwrap();
            assert_eq!(c.den_len, den_len, "at {q0:?} (θ: {theta})");
            let tf = Tf2::from_coefficients(&c);
            let out = if theta { Output::Theta } else { Output::Q };
            let e = compare(&tf, &ss, out);
            assert!(e <= 1e-9, "at {q0:?}: G_{out:?} vs state space {e:e}");
            let zeros = tf.den.roots().iter().filter(|r| r.norm() < 1e-9).count();
            assert_eq!(zeros, at_zero, "poles at 0 at {q0:?}: {:?}", tf.den.roots());
        }
    }
}

/// The comparison sees the gravity term: rr_vertical's closed form at a loaded pose is far
/// from the model without ∂g/∂q (the thesis's), so dropping the term fails the tests above.
#[test]
fn the_closed_form_differs_from_the_model_without_gravity_stiffness() {
    use flexjoint_generated::{ElasticDynamics, RigidDynamics, rr_vertical as r};
    let q0 = [0.9, -0.4];
    let c = r::Robot.transfer_pair(&q0, 0, 1, false).unwrap();
    let without = StateSpace::of_drive(&r::Robot.mass_matrix(&q0), r::Robot.drive()).unwrap();
    let e = compare(&Tf2::from_coefficients(&c), &without, Output::Q);
    assert!(e > 1e-3, "closed form vs the model without K_g: {e:e}");
}

/// A link above its joint: at q = (−π, π/4) rr_vertical's forearm has ∂g₂/∂q₂ < 0, so joint 2
/// alone (joint 1 held) is unstable — P₂₂(s) = Z_m2 (m₂₂ s² + (d_l + d_ml) s + k + k_g,22) − E₂²,
/// written here from M, ∂g/∂q and the table, has a positive real root — and the closed form's
/// G₁₁ = P₂₂ E₁ k_r1 / det P has that right-half-plane zero (what makes the simplified, ideal
/// and inverted decouplers unrealizable there).
#[test]
fn a_link_above_its_joint_gives_g11_a_right_half_plane_zero() {
    use flexjoint_generated::{ElasticDynamics, RigidDynamics, rr_vertical as r};
    let q = [-std::f64::consts::PI, std::f64::consts::FRAC_PI_4];
    let (m, kg, d) = (
        r::Robot.mass_matrix(&q),
        r::Robot.gravity_stiffness(&q),
        *r::Robot.drive(),
    );
    assert!(kg[1][1] < 0.0, "∂g₂/∂q₂ = {}", kg[1][1]);
    let p22 = |s: f64| {
        let zm = d.rotor_inertia[1] * s * s + (d.motor_damping[1] + d.transmission_damping[1]) * s + d.stiffness[1];
        let zl = m[1][1] * s * s + (d.link_damping[1] + d.transmission_damping[1]) * s + d.stiffness[1] + kg[1][1];
        let e = d.transmission_damping[1] * s + d.stiffness[1];
        zm * zl - e * e
    };
    // P₂₂(0) = k k_g,22 < 0 and P₂₂ → +∞: bisection for the positive root.
    let (mut lo, mut hi) = (0.0, 1.0);
    while p22(hi) < 0.0 {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if p22(mid) < 0.0 { lo = mid } else { hi = mid }
    }
    let z = 0.5 * (lo + hi);
    let c = r::Robot.transfer_pair(&q, 0, 1, false).unwrap();
    let num = &c.num[0][0][..c.num_len];
    let at = |s: f64| num.iter().fold(0.0, |acc, x| acc * s + x);
    let scale = num
        .iter()
        .enumerate()
        .map(|(k, x)| (x * z.powi((num.len() - 1 - k) as i32)).abs())
        .fold(0.0, f64::max);
    assert!(
        at(z).abs() <= 1e-9 * scale,
        "G₁₁'s numerator at the root {z}: {} of {scale}",
        at(z)
    );
    assert!(z > 0.1, "a right-half-plane zero at {z}");
}
