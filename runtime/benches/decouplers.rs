//! The LPV update (closed-form coefficients at a new q, and the decoupler redesign) and
//! one step of each realized decoupler. `cargo bench -p flexjoint-runtime --bench decouplers`

use flexjoint_runtime::decouple::{Decoupler, Kind, Realization, Variant};
use flexjoint_runtime::linear::Tf2;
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

/// Coefficients plus the ratio form of the LPV simplified decoupler, without the
/// realizability check (its root finding is a design-time check).
#[divan::bench]
fn lpv_simplified_update(b: divan::Bencher) {
    use flexjoint_runtime::decouple::Rational;
    let mut k = 0.0f64;
    b.bench_local(|| {
        k += 0.001;
        let t = g(black_box(&[k.sin(), k.cos()]));
        let d12 = Rational::new(t.num[0][1].scale(-1.0), t.num[0][0]);
        let d21 = Rational::new(t.num[1][0].scale(-1.0), t.num[1][1]);
        black_box((d12, d21))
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
    let d = Decoupler::design(Kind::parse(kind).unwrap(), &g(&[0.3, -0.6])).unwrap();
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
