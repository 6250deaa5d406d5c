//! The whole arm's n×n decoupling (issue 26): the structured inverse G_q⁻¹ against the state
//! space's C(jωI − A)⁻¹B, the n×n decouplers against the 2×2 ones on a pair, and G·D diagonal
//! on ur5 and on a six-joint arm this test writes itself.

use flexjoint_codegen::RobotModel;
use flexjoint_generated::{ElasticDynamics, RigidDynamics};
use flexjoint_runtime::decouple::axes::AxesDecoupler;
use flexjoint_runtime::decouple::{Decoupler, Kind, Variant};
use flexjoint_runtime::lti::{C64, Output, StateSpace, Tf2};
use flexjoint_runtime::program::InterpretedElastic;
use flexjoint_tests::Rng;
use nalgebra::DMatrix;

/// The six-joint arm of [`flexjoint_tests::six_joint_arm`], loaded from a fresh folder.
pub fn six_joint_arm() -> RobotModel {
    let dir = tempfile::tempdir().unwrap();
    flexjoint_tests::write_six_joint_arm(dir.path());
    RobotModel::load_dir(dir.path()).unwrap()
}

fn max_rel(a: &DMatrix<C64>, b: &DMatrix<C64>) -> f64 {
    let scale = b.iter().map(|c| c.norm()).fold(0.0, f64::max);
    (a - b).iter().map(|c| c.norm()).fold(0.0, f64::max) / scale
}

/// Linearized at random poses, with and without gravity compensation (the decoupler tests
/// take the compensated ones: without it a gravity-loaded axis is unstable open loop).
fn arms() -> Vec<(String, StateSpace)> {
    arms_uncompensated()
        .into_iter()
        .flat_map(|(name, ss)| {
            let c = ss.clone().with_gravity_compensation().unwrap();
            [(name.clone(), ss), (format!("{name}, compensated"), c)]
        })
        .collect()
}

fn compensated_arms() -> Vec<(String, StateSpace)> {
    arms().into_iter().filter(|(_, ss)| ss.gravity_compensated()).collect()
}

fn arms_uncompensated() -> Vec<(String, StateSpace)> {
    let mut rng = Rng::new(26);
    let mut out = Vec::new();
    let ur5 = flexjoint_generated::ur5::Robot;
    let six = InterpretedElastic::<6>::new(&six_joint_arm()).unwrap();
    for _ in 0..2 {
        let q: [f64; 6] = rng.array(-1.5, 1.5);
        out.push((format!("ur5 at {q:.2?}"), StateSpace::of_robot(&ur5, &q).unwrap()));
        out.push((format!("six at {q:.2?}"), StateSpace::of_robot(&six, &q).unwrap()));
    }
    let panda = flexjoint_generated::panda::Robot;
    let q: [f64; 7] = rng.array(-1.0, 1.0);
    out.push((format!("panda at {q:.2?}"), StateSpace::of_robot(&panda, &q).unwrap()));
    out
}

/// G_q(jω) = (K_r⁻¹ [Z_m E⁻¹ Z_l − E])⁻¹, the structured form, equals C(jωI − A)⁻¹B.
#[test]
fn the_structured_inverse_matches_the_state_space_response() {
    for (name, ss) in arms() {
        for w in [0.05, 0.7, 9.0, 120.0, 1500.0, 2.0e4] {
            let s = C64::new(0.0, w);
            let g = ss.inverse_q(s).unwrap().try_inverse().unwrap();
            let e = max_rel(&g, &ss.freq_response(Output::Q, w).unwrap());
            assert!(e < 1e-10, "{name}: at {w} rad/s: {e:e}");
        }
    }
}

fn pair_tf(q: &[f64; 2]) -> Tf2 {
    let g = flexjoint_generated::scara2::transfer_q(q);
    Tf2::from_arrays(&g.den, &g.num)
}

/// On a 2-joint arm the n×n designs are the 2×2 ones (4.10)–(4.61): D(jω) entry by entry.
#[test]
fn on_a_pair_the_n_axis_decouplers_are_the_two_axis_ones() {
    let r = flexjoint_generated::scara2::Robot;
    let mut rng = Rng::new(2);
    for _ in 0..4 {
        let q: [f64; 2] = rng.array(-2.0, 2.0);
        let ss = StateSpace::of_robot(&r, &q).unwrap();
        let tf = pair_tf(&q);
        for kind in [
            Kind::Static { omega0: 1.0 },
            Kind::Svd { omega0: 10.0 },
            Kind::Ideal,
            Kind::Simplified(Variant::V1),
            Kind::Inverted,
        ] {
            let two = Decoupler::design(kind, &tf).unwrap();
            let n = AxesDecoupler::design(kind, &ss, Output::Q).unwrap_or_else(|e| panic!("{kind:?} at {q:?}: {e}"));
            for w in [0.2, 3.0, 40.0, 700.0] {
                let s = C64::new(0.0, w);
                let a = n.eval(s).unwrap();
                let b = two.eval(s);
                let b = DMatrix::from_fn(2, 2, |i, j| b[i][j]);
                let e = max_rel(&a, &b);
                assert!(e < 1e-7, "{kind:?} at {q:?}, {w} rad/s: {e:e}\n{a}\n{b}");
            }
        }
    }
}

/// Ideal, simplified and inverted realize D = G⁻¹ Q with G⁻¹ the structured inverse and
/// Q their diagonal target (G_ii, or the axis alone for simplified), on every axis of a six-
/// and a seven-joint arm. (G·D itself is a poor measure at low frequency: |G||D| ≫ |G_ii|,
/// so its off-diagonal round-off is large beside the diagonal; the time-domain test is in
/// `axes_experiment.rs`.)
#[test]
fn the_dynamic_n_axis_decouplers_are_g_inverse_times_their_target() {
    let mut worst = 0.0f64;
    for (name, ss) in compensated_arms() {
        let n = ss.n;
        for kind in [Kind::Ideal, Kind::Simplified(Variant::V1), Kind::Inverted] {
            let d = AxesDecoupler::design(kind, &ss, Output::Q).unwrap_or_else(|e| panic!("{name} {kind:?}: {e}"));
            for w in [0.1, 2.0, 30.0, 400.0, 5000.0] {
                let s = C64::new(0.0, w);
                let g = ss.freq_response(Output::Q, w).unwrap();
                let target = DMatrix::from_fn(n, n, |i, j| match (i == j, kind) {
                    (false, _) => C64::new(0.0, 0.0),
                    (true, Kind::Simplified(_)) => ss.axis_alone_transfer(i).unwrap().eval(s),
                    (true, _) => g[(i, i)],
                });
                let pq = ss.inverse_q(s).unwrap() * target;
                let e = max_rel(&d.eval(s).unwrap(), &pq);
                worst = worst.max(e);
                // Measured worst: 5e-7, ur5 at 0.1 rad/s, where the compensated G⁻¹ → 0 and
                // G_ii → ∞ (both sides lose digits to that cancellation); ≤ 4e-8 elsewhere.
                assert!(e < 1e-6, "{name} {kind:?} at {w} rad/s: D vs G⁻¹Q {e:e}");
                if kind == Kind::Simplified(Variant::V1) {
                    // Its unit diagonal.
                    let dd = d.eval(s).unwrap();
                    for i in 0..n {
                        assert!((dd[(i, i)] - 1.0).norm() < 1e-6, "{name}: D{i}{i} = {}", dd[(i, i)]);
                    }
                }
            }
        }
    }
    eprintln!("worst D vs G⁻¹Q: {worst:e}");
}

/// For the motor positions θ: D = G_θ⁻¹ Q with G_θ⁻¹ inverted numerically, the simplified
/// target being 1/[G_θ⁻¹]_ii (the arm with the other motors held).
#[test]
fn the_theta_decouplers_are_g_inverse_times_their_target() {
    for (name, ss) in compensated_arms().into_iter().take(2) {
        let n = ss.n;
        for kind in [Kind::Ideal, Kind::Simplified(Variant::V1)] {
            let d = AxesDecoupler::design(kind, &ss, Output::Theta).unwrap_or_else(|e| panic!("{name} {kind:?}: {e}"));
            for w in [1.0, 30.0, 400.0] {
                let s = C64::new(0.0, w);
                let g = ss.freq_response(Output::Theta, w).unwrap();
                let inv = g.clone().try_inverse().unwrap();
                let target = DMatrix::from_fn(n, n, |i, j| match (i == j, kind) {
                    (false, _) => C64::new(0.0, 0.0),
                    (true, Kind::Simplified(_)) => C64::new(1.0, 0.0) / inv[(i, i)],
                    (true, _) => g[(i, i)],
                });
                let e = max_rel(&d.eval(s).unwrap(), &(&inv * target));
                assert!(e < 1e-6, "{name} {kind:?} θ at {w} rad/s: {e:e}");
            }
        }
    }
}

/// The held-axis model is the robot's own: its M_ii and K_g,ii are the generated ones.
#[test]
fn an_axis_alone_is_one_row_of_the_inverse() {
    let r = flexjoint_generated::ur5::Robot;
    let q = [0.3, -0.8, 1.1, 0.2, -0.4, 0.9];
    let ss = StateSpace::of_robot(&r, &q).unwrap();
    let m = r.mass_matrix(&q);
    let kg = r.gravity_stiffness(&q);
    for i in 0..6 {
        let alone = ss.axis_alone(i).unwrap();
        assert_eq!(alone.n, 1);
        for w in [0.5, 50.0] {
            let s = C64::new(0.0, w);
            let inv = ss.inverse_q(s).unwrap()[(i, i)];
            let g = ss.axis_alone_transfer(i).unwrap().eval(s);
            assert!((g * inv - 1.0).norm() < 1e-10, "axis {}: {}", i + 1, g * inv);
        }
        // A single-axis model in the same form: stiffness row of the link equation.
        let d = r.drive();
        let a_q = -(d.stiffness[i] + kg[i][i]) / m[i][i];
        assert!(
            (alone.a[(1, 0)] - a_q).abs() < 1e-9 * a_q.abs(),
            "{} vs {a_q}",
            alone.a[(1, 0)]
        );
    }
}
