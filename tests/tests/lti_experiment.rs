//! The LTI decoupling experiment's structural properties (issue 6 acceptance, LTI part):
//! with ideal, simplified and inverted decoupling the stationary axis does not move.

use flexjoint_runtime::decouple::{Decoupler, Kind, Realization, Variant};
use flexjoint_runtime::experiment::{join, step_response};
use flexjoint_runtime::lti::{Output, Rational, StateSpace, Tf2};
use flexjoint_runtime::metrics::step_metrics;
use flexjoint_runtime::pid::{AxisLoop, PidGains};
use flexjoint_runtime::trajectory::Profiled;
use flexjoint_runtime::tune::{Spec, tune};

type R = flexjoint_generated::scara2::Robot;

fn rmse(y: &[[f64; 2]], axis: usize, r: f64) -> f64 {
    (y.iter().map(|v| (v[axis] - r).powi(2)).sum::<f64>() / y.len() as f64).sqrt()
}

#[test]
fn decoupled_systems_keep_the_stationary_axis_still() {
    let q0 = [0.0, 0.0];
    let m = flexjoint_generated::RigidDynamics::<2>::mass_matrix(&R::default(), &q0);
    let ss = StateSpace::of_drive(&m, &flexjoint_generated::scara2::DRIVE).unwrap();
    let t = flexjoint_generated::scara2::transfer_q(&q0);
    let g = Tf2::from_arrays(&t.den, &t.num);
    let spec = Spec {
        overshoot_percent: 5.0,
        settling_time: 3.0,
    };
    let diag = |i: usize| Rational::new(g.num[i][i], g.den);
    let original: [PidGains; 2] = std::array::from_fn(|i| tune(&diag(i), spec).unwrap().gains);
    // The simplified system's own diagonal: det G / G22, det G / G11 (common den cancelled).
    let det = g.num[0][0]
        .mul(&g.num[1][1])
        .add(&g.num[0][1].mul(&g.num[1][0]).scale(-1.0));
    let simp_diag = [
        Rational::new(det, g.den.mul(&g.num[1][1])),
        Rational::new(det, g.den.mul(&g.num[0][0])),
    ];
    let simplified: [PidGains; 2] = std::array::from_fn(|i| tune(&simp_diag[i], spec).unwrap().gains);

    let run = |d: Decoupler, gains: [PidGains; 2]| {
        let j = join(&ss, &Realization::new(d), Output::Q).unwrap();
        step_response(
            &j.sample(1e-3),
            gains.map(AxisLoop::Pid),
            None,
            &Profiled::steps([0.0, f64::INFINITY], [1.0, 0.0]),
            6.0,
            [f64::INFINITY; 2],
            None,
        )
        .y
    };
    let none = run(Decoupler::None, original);
    let (moved0, cross0) = (rmse(&none, 0, 1.0), rmse(&none, 1, 0.0));
    assert!(
        cross0 > 1e-3 * moved0,
        "the original system is coupled: {cross0:e} vs {moved0:e}"
    );
    let ideal = run(Decoupler::design(Kind::Ideal, &g).unwrap(), original);
    let inverted = run(Decoupler::design(Kind::Inverted, &g).unwrap(), original);
    let simp = run(
        Decoupler::design(Kind::Simplified(Variant::V1), &g).unwrap(),
        simplified,
    );
    for (name, y) in [("ideal", &ideal), ("inverted", &inverted), ("simplified", &simp)] {
        let (moved, cross) = (rmse(y, 0, 1.0), rmse(y, 1, 0.0));
        assert!(
            cross <= 1e-6 * moved,
            "{name}: stationary-axis RMSE {cross:e} vs moved {moved:e}"
        );
    }
    // Inverted ≡ ideal, with the original's tuning (the diagonal of G·D is G's diagonal).
    let dev = ideal
        .iter()
        .zip(&inverted)
        .map(|(a, b)| (a[0] - b[0]).abs())
        .fold(0.0, f64::max);
    assert!(dev <= 1e-9, "inverted's moved axis differs from ideal's by {dev:e}");
    // And the moved axis meets the joint specification it was tuned to.
    let ts: Vec<f64> = (0..ideal.len()).map(|k| k as f64 * 1e-3).collect();
    let y0: Vec<f64> = ideal.iter().map(|v| v[0]).collect();
    let m = step_metrics(&ts, &y0, 1.0, 0.0, 0.02);
    assert!(
        m.overshoot <= 0.055 && m.settling_time.is_some_and(|s| s <= 3.3),
        "{m:?}"
    );
}
