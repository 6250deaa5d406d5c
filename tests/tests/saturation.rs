//! Saturation: every decoupler and PID is conditioned on the torques the actuators deliver
//! (docs/study.md, "Saturation"). Checked against independent plain loops: with the limits
//! inactive the conditioned loops are the plain ones to the bit; saturating, the torques stay
//! within their limits and the controller outputs the loops are conditioned on realize them.

use flexjoint_runtime::decouple::{Decoupler, Kind, Realization, Variant};
use flexjoint_runtime::experiment::{join, step_response};
use flexjoint_runtime::lti::{Output, StateSpace, Tf2};
use flexjoint_runtime::pid::AxisController;
use flexjoint_runtime::trajectory::Profiled;
use nalgebra::DVector;

type R = flexjoint_generated::scara2::Robot;

fn plant() -> (StateSpace, Tf2) {
    let q0 = [0.0, 0.0];
    let m = flexjoint_generated::RigidDynamics::<2>::mass_matrix(&R::default(), &q0);
    let ss = StateSpace::of_drive(&m, &flexjoint_generated::scara2::DRIVE).unwrap();
    let t = flexjoint_generated::scara2::transfer_q(&q0);
    (ss, Tf2::from_arrays(&t.den, &t.num))
}

fn kinds() -> Vec<(&'static str, Kind)> {
    vec![
        ("static", Kind::Static { omega0: 1.0 }),
        ("svd", Kind::Svd { omega0: 10.0 }),
        ("ideal", Kind::Ideal),
        ("simplified", Kind::Simplified(Variant::V1)),
        ("inverted", Kind::Inverted),
    ]
}

#[test]
fn with_the_limits_inactive_the_conditioned_lti_loop_is_the_plain_one_bit_for_bit() {
    // Every system of the study with its own decoupler and tuned loops.
    let (ss, _) = plant();
    let cfg = flexjoint_study::StudyConfig::quick();
    let designs =
        flexjoint_study::loops::design_all(&flexjoint_study::Transfers::new(&R::default()).unwrap(), &cfg).unwrap();
    let reference = Profiled::steps([0.0, f64::INFINITY], [1.0, 0.0]);
    for system in flexjoint_study::System::ALL {
        let d = designs.get(Output::Q, system);
        let s = join(&ss, &Realization::new(d.decoupler), Output::Q)
            .unwrap()
            .sample(1e-3);
        let post = match d.decoupler {
            Decoupler::Svd { post, .. } => Some(post),
            _ => None,
        };
        // The plain loop, written here: x⁺ = Φ x + Γ c, the PIDs stepping freely.
        let mut ctrl = d.loops.map(|l| AxisController::new(l, 1e-3, f64::INFINITY));
        let map = |v: [f64; 2]| match post {
            Some(p) => [p[0][0] * v[0] + p[0][1] * v[1], p[1][0] * v[0] + p[1][1] * v[1]],
            None => v,
        };
        let mut x = DVector::<f64>::zeros(s.phi.nrows());
        let mut plain = Vec::new();
        for k in 0..=3000 {
            let t = k as f64 * 1e-3;
            let y = &s.c * &x;
            let yv = &s.cv * &x;
            let (rm, ym, yvm) = (map(reference.value(t)), map([y[0], y[1]]), map([yv[0], yv[1]]));
            let c = DVector::from_fn(2, |i, _| ctrl[i].step(rm[i], ym[i], yvm[i]));
            plain.push([y[0], y[1]]);
            x = &s.phi * &x + &s.gamma * &c;
        }
        for limit in [[f64::INFINITY; 2], [1e6, 1e6]] {
            let run = step_response(&s, d.loops, post, &reference, 3.0, limit, None);
            assert_eq!(run.y, plain, "{system:?}, limits {limit:?}");
            assert!(
                run.u.iter().flatten().all(|u| u.abs() < 1e6),
                "{system:?}: the limits never act"
            );
        }
    }
}

#[test]
fn saturating_torques_stay_within_their_limits_and_are_realized_by_the_outputs() {
    let (_, g) = plant();
    let limit = [3.0, 1.875];
    for (name, kind) in kinds() {
        let mut real = Realization::new(Decoupler::design(kind, &g).unwrap());
        let mut rng = flexjoint_tests::Rng::new(3);
        for k in 0..400 {
            let c = rng.array::<2>(-20.0, 20.0);
            let s = real.saturate(c, limit);
            for (a, l) in s.applied.iter().zip(limit) {
                assert!(a.abs() <= l * (1.0 + 1e-12), "{name} {k}: {s:?}");
            }
            let realized = s.realized.expect("every study structure is realizable");
            // The outputs the loops are conditioned on give exactly the applied torques.
            let u = real.output(realized);
            for i in 0..2 {
                assert!(
                    (u[i] - s.applied[i]).abs() <= 1e-9 * (1.0 + u[i].abs()),
                    "{name} {k}: {u:?} vs {s:?}"
                );
            }
            // When the state part allows it, the command keeps its direction: realized = α c.
            let (e, _) = real.affine();
            if e[0].abs() < limit[0] && e[1].abs() < limit[1] {
                let alpha = if c[0].abs() > c[1].abs() {
                    realized[0] / c[0]
                } else {
                    realized[1] / c[1]
                };
                assert!((0.0..=1.0 + 1e-12).contains(&alpha), "{name} {k}: α = {alpha}");
                for i in 0..2 {
                    assert!(
                        (realized[i] - alpha * c[i]).abs() <= 1e-9 * (1.0 + c[i].abs()),
                        "{name} {k}"
                    );
                }
            }
            real.advance_applied(realized, s.applied, 1e-3);
        }
    }
    // Without a decoupler each axis clamps alone (a decentralized controller has no direction to keep).
    let none = Realization::new(Decoupler::None);
    let s = none.saturate([10.0, 0.5], limit);
    assert_eq!(s.applied, [3.0, 0.5]);
    assert_eq!(s.realized, Some([3.0, 0.5]));
}
