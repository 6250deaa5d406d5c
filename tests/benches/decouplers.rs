//! The LPV update (closed-form coefficients at a new q, and the decoupler redesign) and
//! one step of each realized decoupler. `cargo bench -p flexjoint-tests --bench decouplers`

use flexjoint_runtime::decouple::{Decoupler, Kind, Realization, Variant};
use flexjoint_runtime::lti::Tf2;
use std::hint::black_box;

fn main() {
    divan::main();
}

fn g(q: &[f64; 2]) -> Tf2 {
    let t = flexjoint_generated::scara2::transfer_q(q);
    Tf2::from_arrays(&t.den, &t.num)
}

#[divan::bench]
fn closed_form_coefficients_at_new_q(b: divan::Bencher) {
    let mut k = 0.0f64;
    b.bench_local(|| {
        k += 0.001;
        black_box(flexjoint_generated::scara2::transfer_q(black_box(&[k.sin(), k.cos()])))
    });
}

/// Coefficients plus the LPV simplified decoupler's formulas, without the realizability
/// check (its root finding is a design-time check).
#[divan::bench]
fn lpv_simplified_update(b: divan::Bencher) {
    let mut k = 0.0f64;
    b.bench_local(|| {
        k += 0.001;
        let t = g(black_box(&[k.sin(), k.cos()]));
        black_box(Decoupler::formulas(Kind::Simplified(Variant::V1), &t))
    });
}

/// One cycle of each controller of the study's nonlinear experiment (decentralized PIDs,
/// LPV simplified and inverted with the per-cycle refresh, feedback linearization) on a
/// moving state; compare each with `decentralized` of the same run.
#[divan::bench(args = flexjoint_study::Scheme::ALL)]
fn study_controller_cycle(b: divan::Bencher, scheme: flexjoint_study::Scheme) {
    use flexjoint_runtime::plant::State;
    use flexjoint_runtime::sim::Controller;
    use flexjoint_study::sampled::NonlinearController;
    use flexjoint_study::{StudyConfig, loops};
    let tr = flexjoint_study::Transfers::new(&flexjoint_generated::scara2::Robot).unwrap();
    let cfg = StudyConfig::quick();
    let designs = loops::design_all(&tr, &cfg).unwrap();
    let mut c = NonlinearController::new(
        flexjoint_generated::scara2::Robot,
        scheme,
        1,
        1.0,
        &designs,
        &tr,
        &cfg,
        flexjoint_study::Actuators::Limited,
    )
    .unwrap();
    let mut k = 0.0f64;
    b.bench_local(|| {
        k += 0.001;
        let x = State {
            q: [0.3 * k.sin(), -0.6 * k.cos()],
            qd: [0.2 * k.cos(), 0.1],
            theta: [0.3 * k.sin() + 1e-3, -0.6 * k.cos()],
            thetad: [0.2 * k.cos(), 0.1],
        };
        black_box(c.control(k, black_box(&x)))
    });
}

#[divan::bench(args = ["ideal", "simplified", "inverted"])]
fn checked_redesign(b: divan::Bencher, kind: &str) {
    let kind = match kind {
        "ideal" => Kind::Ideal,
        "simplified" => Kind::Simplified(Variant::V1),
        _ => Kind::Inverted,
    };
    let tf = g(&[0.3, -0.6]);
    b.bench_local(|| black_box(Decoupler::design(kind, black_box(&tf))));
}

#[divan::bench(args = ["static", "svd", "ideal", "simplified", "inverted"])]
fn realization_step_1khz(b: divan::Bencher, kind: &str) {
    let kind = match kind {
        "static" => Kind::Static { omega0: 1.0 },
        "svd" => Kind::Svd { omega0: 10.0 },
        "ideal" => Kind::Ideal,
        "simplified" => Kind::Simplified(Variant::V1),
        _ => Kind::Inverted,
    };
    let d = Decoupler::design(kind, &g(&[0.3, -0.6])).unwrap();
    let mut r = Realization::new(d);
    let mut k = 0.0f64;
    b.bench_local(|| {
        k += 0.001;
        let c = [k.sin(), k.cos()];
        let u = r.output(black_box(c));
        r.advance(c, 1e-3);
        black_box(u)
    });
}
