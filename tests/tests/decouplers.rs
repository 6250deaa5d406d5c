//! The decouplers and interaction metrics (issue 5).

use flexjoint_runtime::decouple::{Decoupler, Kind, Realization, Variant, align};
use flexjoint_runtime::lti::{C64, Output, StateSpace, Tf2};
use flexjoint_runtime::metrics::{gershgorin, log_grid, rga, rga_number};
use flexjoint_tests::Rng;
use nalgebra::{DMatrix, DVector};

fn grid() -> Vec<f64> {
    log_grid(1e-2, 1e4, 41).unwrap()
}

fn scara2_g(q: &[f64; 2]) -> Tf2 {
    let g = flexjoint_generated::scara2::transfer_q(q);
    Tf2::from_arrays(&g.den, &g.num)
}

fn rr_g(q: &[f64; 2]) -> Tf2 {
    let g = flexjoint_generated::rr_vertical::transfer_q(q);
    Tf2::from_arrays(&g.den, &g.num)
}

fn configs() -> Vec<[f64; 2]> {
    let mut rng = Rng::new(81);
    (0..8).map(|_| rng.array(-2.4, 2.4)).collect()
}

fn check_diagonal(name: &str, g: &Tf2, d: &Decoupler) -> f64 {
    let mut worst = 0.0f64;
    for w in grid() {
        let m = d.decoupled(g, C64::new(0.0, w));
        let diag = m[0][0].norm().min(m[1][1].norm());
        worst = worst.max(m[0][1].norm().max(m[1][0].norm()) / diag);
    }
    assert!(worst <= 1e-9, "{name}: off-diagonal / diagonal of G·D up to {worst:e}");
    worst
}

/// Every design makes G·D diagonal. rr_vertical's G carries its gravity stiffness: a link
/// above its joint gives G_ii a right-half-plane zero, and where m₁₂ ω² = k_g,12 the
/// off-diagonal entries vanish on the imaginary axis; a design that would cancel such a zero
/// (or inherit G's unstable pole) is refused — only on rr_vertical, and only where G has it.
#[test]
fn ideal_simplified_inverted_make_g_d_diagonal() {
    use flexjoint_generated::RigidDynamics;
    let kg_min = |robot: &str, q: &[f64; 2]| {
        let k = match robot {
            "rr_vertical" => flexjoint_generated::rr_vertical::Robot.gravity_stiffness(q),
            _ => flexjoint_generated::scara2::Robot.gravity_stiffness(q),
        };
        // The smaller eigenvalue of the symmetric 2×2 block.
        let (m, d) = (
            0.5 * (k[0][0] + k[1][1]),
            (0.25 * (k[0][0] - k[1][1]).powi(2) + k[0][1] * k[1][0]).sqrt(),
        );
        m - d
    };
    for (robot, gf) in [("scara2", scara2_g as fn(&[f64; 2]) -> Tf2), ("rr_vertical", rr_g)] {
        let (mut designed, mut refused) = (0, 0);
        for q in configs() {
            let g = gf(&q);
            for kind in [
                Kind::Ideal,
                Kind::Simplified(Variant::V1),
                Kind::Simplified(Variant::V2),
                Kind::Simplified(Variant::V3),
                Kind::Simplified(Variant::V4),
                Kind::Inverted,
            ] {
                match Decoupler::design(kind, &g) {
                    Ok(d) => {
                        check_diagonal(&format!("{robot} {kind:?} at {q:?}"), &g, &d);
                        designed += 1;
                    }
                    Err(e) => {
                        // Refused only for gravity, and only at a true closed-right-half-plane
                        // zero or pole of G: an entry's numerator or the denominator vanishes.
                        let flexjoint_runtime::decouple::DesignError::UnstableCancellation { pole, .. } = e else {
                            panic!("{robot} {kind:?} at {q:?}: {e}");
                        };
                        let vanishes = g.num.iter().flatten().chain([&g.den]).any(|n| {
                            let scale = n.coeffs().iter().enumerate().fold(0.0f64, |m, (k, c)| {
                                m.max((c * pole.norm().powi((n.coeffs().len() - 1 - k) as i32)).abs())
                            });
                            n.eval(pole).norm() <= 1e-6 * scale
                        });
                        assert!(
                            robot == "rr_vertical" && pole.re >= -1e-9 && vanishes,
                            "{robot} {kind:?} at {q:?}: {e} (smallest ∂g/∂q eigenvalue {})",
                            kg_min(robot, &q)
                        );
                        refused += 1;
                    }
                }
            }
        }
        assert!(designed >= 6, "{robot}: {designed} designs, {refused} refused");
        eprintln!("{robot}: {designed} designed, {refused} refused");
    }
}

#[test]
fn inverted_equals_ideal_and_keeps_the_diagonal() {
    let g = scara2_g(&[0.4, 1.1]);
    let ideal = Decoupler::design(Kind::Ideal, &g).unwrap();
    let inv = Decoupler::design(Kind::Inverted, &g).unwrap();
    let simp = Decoupler::design(Kind::Simplified(Variant::V1), &g).unwrap();
    for w in grid() {
        let s = C64::new(0.0, w);
        let (di, dv) = (ideal.eval(s), inv.eval(s));
        let gs = g.eval(s);
        for i in 0..2 {
            for j in 0..2 {
                assert!(
                    (di[i][j] - dv[i][j]).norm() <= 1e-9 * di[i][j].norm().max(1e-12),
                    "inverted ≠ ideal at ω = {w}"
                );
            }
        }
        let (gi, gv) = (ideal.decoupled(&g, s), inv.decoupled(&g, s));
        for k in 0..2 {
            assert!(
                (gi[k][k] - gs[k][k]).norm() <= 1e-9 * gs[k][k].norm(),
                "ideal: diag(G D) ≠ diag(G)"
            );
            assert!(
                (gv[k][k] - gs[k][k]).norm() <= 1e-9 * gs[k][k].norm(),
                "inverted: diag(G D) ≠ diag(G)"
            );
        }
        let det = gs[0][0] * gs[1][1] - gs[0][1] * gs[1][0];
        let gd = simp.decoupled(&g, s);
        assert!(
            (gd[0][0] - det / gs[1][1]).norm() <= 1e-9 * gd[0][0].norm(),
            "simplified: (G D)11 ≠ det G / G22"
        );
        assert!(
            (gd[1][1] - det / gs[0][0]).norm() <= 1e-9 * gd[1][1].norm(),
            "simplified: (G D)22 ≠ det G / G11"
        );
    }
}

#[test]
fn static_and_svd_properties() {
    let g = scara2_g(&[0.0, 0.0]);
    // Static at ω₀ = 1: G_r D = I exactly, and G(jω₀) D is diagonal up to the align error.
    let Decoupler::Constant(d) = Decoupler::design(Kind::Static { omega0: 1.0 }, &g).unwrap() else {
        panic!()
    };
    let g0 = g.eval(C64::new(0.0, 1.0));
    let gr = align(g0).unwrap();
    let dm = nalgebra::Matrix2::new(d[0][0], d[0][1], d[1][0], d[1][1]);
    assert!((gr * dm - nalgebra::Matrix2::identity()).norm() < 1e-12);
    // D is the least-squares real K with G(jω₀) K ≈ Λ (diagonal phases): Re(G₀ᴴ(G₀K − Λ)) = 0.
    let gm = nalgebra::Matrix2::new(g0[0][0], g0[0][1], g0[1][0], g0[1][1]);
    let gd = gm * dm.map(|v| C64::new(v, 0.0));
    let lam = nalgebra::Matrix2::from_diagonal(&nalgebra::Vector2::new(
        C64::from_polar(1.0, gd[(0, 0)].arg()),
        C64::from_polar(1.0, gd[(1, 1)].arg()),
    ));
    let normal = (gm.adjoint() * (gd - lam)).map(|c| c.re);
    assert!(
        normal.norm() < 1e-9 * gm.norm(),
        "normal equations of the align fit: {normal}"
    );
    // And at ω₀ it is less coupled than G itself.
    let ratio =
        |m: &nalgebra::Matrix2<C64>| m[(0, 1)].norm().max(m[(1, 0)].norm()) / m[(0, 0)].norm().min(m[(1, 1)].norm());
    assert!(
        ratio(&gd) < ratio(&gm),
        "static decoupling at ω₀: {} vs original {}",
        ratio(&gd),
        ratio(&gm)
    );
    // SVD at ω₀ = 10: Uᵀ G_r V = Σ is diagonal.
    let Decoupler::Svd { pre, post } = Decoupler::design(Kind::Svd { omega0: 10.0 }, &g).unwrap() else {
        panic!()
    };
    let gr = align(g.eval(C64::new(0.0, 10.0))).unwrap();
    let v = nalgebra::Matrix2::new(pre[0][0], pre[0][1], pre[1][0], pre[1][1]);
    let ut = nalgebra::Matrix2::new(post[0][0], post[0][1], post[1][0], post[1][1]);
    let sigma = ut * gr * v;
    assert!(
        sigma[(0, 1)].abs() < 1e-12 * sigma[(0, 0)].abs() && sigma[(1, 0)].abs() < 1e-12 * sigma[(0, 0)].abs(),
        "{sigma}"
    );
}

#[test]
fn seed_example_rga_identity_but_not_decoupled() {
    // Section 5.2.2: Λ(G) = I and RGA-number 0, yet Gershgorin ratios show strong coupling.
    let g = DMatrix::from_row_slice(
        4,
        4,
        &[
            1.0, 1.0, 0.0, 0.0, 0.0, 0.1, 1.0, 1.0, 1.0, 1.0, 0.1, 0.0, 0.0, 0.0, 1.0, 1.0,
        ],
    )
    .map(|v| C64::new(v, 0.0));
    let l = rga(&g).unwrap();
    for i in 0..4 {
        for j in 0..4 {
            let want = if i == j { 1.0 } else { 0.0 };
            assert!(
                (l[(i, j)] - C64::new(want, 0.0)).norm() < 1e-12,
                "Λ[{i}][{j}] = {}",
                l[(i, j)]
            );
        }
    }
    assert!(rga_number(&l) < 1e-12);
    let (radii, ratios) = gershgorin(&g);
    assert_eq!(radii, vec![1.0, 2.0, 2.0, 1.0]);
    let want = [1.0, 20.0, 20.0, 1.0];
    for (r, w) in ratios.iter().zip(want) {
        assert!((r - w).abs() < 1e-12, "{ratios:?}");
    }
}

#[test]
fn lpv_with_frozen_q_reproduces_lti_exactly() {
    let q0 = [0.3, -0.6];
    for kind in [Kind::Ideal, Kind::Simplified(Variant::V1), Kind::Inverted] {
        let d = Decoupler::design(kind, &scara2_g(&q0)).unwrap();
        let mut lti = Realization::new(d);
        let mut lpv = Realization::new(d);
        for k in 0..500 {
            let c = [(k as f64 * 0.01).sin(), 0.5 * (k as f64 * 0.013).cos()];
            lpv.refresh(&Decoupler::design(kind, &scara2_g(&q0)).unwrap());
            assert_eq!(lti.output(c), lpv.output(c), "{kind:?} step {k}");
            lti.advance(c, 1e-3);
            lpv.advance(c, 1e-3);
        }
    }
}

/// The exact step response (matrix exponential) of plant + decoupler, unit step on channel
/// `ch`; returns (|y_direct|, |y_cross|) maxima over [0, t_end]. The joined system and its
/// exact sampling are the experiments' own (`experiment::join`, `Joined::sample`).
fn exact_step(ss: &StateSpace, real: &Realization, ch: usize, t_end: f64) -> (f64, f64) {
    let steps = 200;
    let s = flexjoint_runtime::experiment::join(ss, real, flexjoint_runtime::lti::Output::Q)
        .unwrap()
        .sample(t_end / steps as f64);
    let mut c = DVector::<f64>::zeros(2);
    c[ch] = 1.0;
    let mut x = DVector::<f64>::zeros(s.phi.nrows());
    let (mut direct, mut cross) = (0.0f64, 0.0f64);
    for _ in 0..steps {
        x = &s.phi * &x + &s.gamma * &c;
        let y = &s.c * &x;
        direct = direct.max(y[ch].abs());
        cross = cross.max(y[1 - ch].abs());
    }
    (direct, cross)
}

#[test]
fn time_domain_cross_channel_vanishes_with_the_dynamic_decouplers() {
    let q0 = [0.3, -0.6];
    let m = flexjoint_generated::RigidDynamics::<2>::mass_matrix(&flexjoint_generated::scara2::Robot, &q0);
    let drive = flexjoint_generated::scara2::DRIVE;
    let ss = StateSpace::of_drive(&m, &drive).unwrap();
    let _ = Output::Q;
    let g = scara2_g(&q0);
    let (d0, c0) = exact_step(&ss, &Realization::new(Decoupler::None), 0, 0.5);
    assert!(
        c0 > 1e-3 * d0,
        "without decoupling the cross channel must show ({c0:e} vs {d0:e})"
    );
    for kind in [Kind::Ideal, Kind::Simplified(Variant::V1), Kind::Inverted] {
        let real = Realization::new(Decoupler::design(kind, &g).unwrap());
        for ch in 0..2 {
            let (direct, cross) = exact_step(&ss, &real, ch, 0.5);
            assert!(
                cross <= 1e-8 * direct,
                "{kind:?} step on {}: cross {cross:e} vs direct {direct:e}",
                ch + 1
            );
        }
    }
}

#[test]
fn unrealizable_designs_are_clear_errors() {
    // A G whose G11 has a right-half-plane zero: the simplified decoupler would cancel it.
    use flexjoint_runtime::lti::Poly;
    let den = Poly::new(&[1.0, 3.0, 2.0, 0.0]);
    let g = Tf2 {
        den,
        num: [
            [Poly::new(&[1.0, -1.0]), Poly::new(&[0.5])],
            [Poly::new(&[0.2]), Poly::new(&[1.0, 2.0])],
        ],
    };
    let e = Decoupler::design(Kind::Simplified(Variant::V1), &g).unwrap_err();
    assert!(
        e.to_string().contains("unstable pole 1.0000") && e.to_string().contains("D12"),
        "{e}"
    );
    // G11 vanishing on the jω axis (zeros at ±2j): the decoupler would resonate undamped.
    let ga = Tf2 {
        den,
        num: [
            [Poly::new(&[1.0, 0.0, 4.0]), Poly::new(&[0.5])],
            [Poly::new(&[0.2]), Poly::new(&[1.0, 2.0])],
        ],
    };
    let e = Decoupler::design(Kind::Simplified(Variant::V1), &ga).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("D12 has the unstable pole") && text.contains("2.0000j"),
        "{text}"
    );
    // Improper: G12/G11 with a higher-degree numerator.
    let g2 = Tf2 {
        den,
        num: [
            [Poly::new(&[1.0]), Poly::new(&[1.0, 2.0, 1.0])],
            [Poly::new(&[0.2]), Poly::new(&[1.0, 2.0])],
        ],
    };
    let e = Decoupler::design(Kind::Simplified(Variant::V1), &g2).unwrap_err();
    assert!(e.to_string().contains("improper"), "{e}");
    // Inverted with d12(∞) d21(∞) = 1.
    let g3 = Tf2 {
        den,
        num: [
            [Poly::new(&[1.0, 1.0]), Poly::new(&[2.0, 2.0])],
            [Poly::new(&[1.0, 3.0]), Poly::new(&[2.0, 1.0])],
        ],
    };
    let e = Decoupler::design(Kind::Inverted, &g3).unwrap_err();
    assert!(e.to_string().contains("ill-posed"), "{e}");
    // Singular G(jω₀).
    let g4 = Tf2 {
        den,
        num: [
            [Poly::new(&[1.0]), Poly::new(&[1.0])],
            [Poly::new(&[1.0]), Poly::new(&[1.0])],
        ],
    };
    let e = Decoupler::design(Kind::Static { omega0: 1.0 }, &g4).unwrap_err();
    assert!(e.to_string().contains("singular"), "{e}");
}

/// The closed-form LPV coefficients (`decoupler_pair`, generated) equal the numeric re-design
/// ([`Decoupler::formulas`] on the transfer closed form) along a trajectory, for every
/// dynamic structure and pair: scara2 (no gravity), rr_vertical and ur5 (gravity-loaded
/// pairs, 15 of them). Each coefficient of a_k sᵏ-scale is compared relative to its natural
/// size w^k (w the entry's pole scale), so that a coefficient that cancels to nearly 0 is
/// held to the precision of the terms it cancels.
#[test]
fn lpv_closed_form_coefficients_equal_the_numeric_redesign() {
    use flexjoint_generated::{DecouplerStructure, ElasticDynamics, ProperFraction};
    fn fractions(d: &Decoupler) -> Vec<ProperFraction> {
        match d {
            Decoupler::Dynamic(e) => e.iter().flatten().copied().collect(),
            Decoupler::Inverted { d12, d21 } => vec![*d12, *d21],
            _ => unreachable!(),
        }
    }
    fn worst<R: ElasticDynamics<N>, const N: usize>(robot: &R, name: &str) -> (f64, usize) {
        let mut rng = Rng::new(7);
        let (mut worst, mut compared) = (0.0f64, 0);
        let (a, b): ([f64; N], [f64; N]) = (rng.array(-2.0, 2.0), rng.array(-2.0, 2.0));
        for i in 0..N {
            for j in (i + 1)..N {
                for step in 0..20 {
                    // A straight path through configuration space.
                    let t = step as f64 / 19.0;
                    let q: [f64; N] = std::array::from_fn(|k| a[k] + t * (b[k] - a[k]));
                    let g = Tf2::from_coefficients(&robot.transfer_pair(&q, i, j, false).unwrap());
                    for s in DecouplerStructure::ALL {
                        let kind = Kind::ALL.into_iter().find(|k| k.structure() == Some(s)).unwrap();
                        let closed = robot
                            .decoupler_pair(&q, i, j, s)
                            .map(|c| Decoupler::from_closed_form(&c));
                        let numeric = Decoupler::formulas(kind, &g);
                        let (closed, numeric) = match (closed, numeric) {
                            (Some(Ok(c)), Ok(n)) => (c, n),
                            // Both refuse (an ill-posed loop, a vanishing divisor): agreed.
                            (Some(Err(_)), Err(_)) => continue,
                            (c, n) => {
                                panic!("{name} ({i}, {j}) at {q:?}, {s:?}: closed form {c:?} but re-design {n:?}")
                            }
                        };
                        for (x, y) in fractions(&closed).iter().zip(&fractions(&numeric)) {
                            assert_eq!(x.order, y.order, "{name} ({i}, {j}) {s:?}");
                            // a_k ~ wᵏ; c_k ~ γ wᵏ with γ the numerator's own scale.
                            let w = y
                                .den()
                                .iter()
                                .enumerate()
                                .fold(1e-300f64, |m, (k, v)| m.max(v.abs().powf(1.0 / (k + 1) as f64)));
                            let gamma = y
                                .num()
                                .iter()
                                .enumerate()
                                .fold(y.feedthrough.abs(), |m, (k, v)| m.max(v.abs() / w.powi(k as i32 + 1)));
                            let rel = |u: f64, v: f64, size: f64| (u - v).abs() / (v.abs() + 1e-3 * size).max(1e-300);
                            for k in 0..y.order {
                                worst = worst.max(rel(x.den[k], y.den[k], w.powi(k as i32 + 1)));
                                worst = worst.max(rel(x.num[k], y.num[k], gamma * w.powi(k as i32 + 1)));
                            }
                            worst = worst.max(rel(x.feedthrough, y.feedthrough, gamma));
                            compared += 1;
                        }
                    }
                }
            }
        }
        eprintln!("{name}: {compared} entries, worst relative difference {worst:e}");
        (worst, compared)
    }
    for (name, (w, n)) in [
        ("scara2", worst(&flexjoint_generated::scara2::Robot, "scara2")),
        (
            "rr_vertical",
            worst(&flexjoint_generated::rr_vertical::Robot, "rr_vertical"),
        ),
        ("ur5", worst(&flexjoint_generated::ur5::Robot, "ur5")),
    ] {
        assert!(n > 0 && w <= 1e-10, "{name}: {w:e}");
    }
}

/// The ideal decoupler's entries share one denominator, so each column's two entries have
/// the same chain: the realization steps it once for both. Its outputs equal those of the
/// four blocks stepped each on its own, exactly.
#[test]
fn ideal_columns_share_one_step_exactly() {
    let d = Decoupler::design(Kind::Ideal, &scara2_g(&[0.3, -0.6])).unwrap();
    let mut real = Realization::new(d);
    let mut b = real.blocks();
    assert!(
        b[0].same_chain(&b[2]) && b[1].same_chain(&b[3]),
        "the columns share a chain"
    );
    for k in 0..300 {
        let c = [(k as f64 * 0.02).sin(), 0.3 * (k as f64 * 0.05).cos()];
        let alone = [
            b[0].output(c[0]) + b[1].output(c[1]),
            b[2].output(c[0]) + b[3].output(c[1]),
        ];
        assert_eq!(real.output(c), alone, "step {k}");
        real.advance(c, 1e-3);
        for (e, s) in b.iter_mut().enumerate() {
            s.advance(c[e % 2], 1e-3);
        }
    }
}

/// The generated closed forms build their entries with `ProperFraction::from_arrays`, the
/// run-time tapes with `ProperFraction::new`: the two agree, common powers of s cancelled.
#[test]
fn proper_fraction_from_arrays_is_new() {
    use flexjoint_generated::ProperFraction;
    let cases: [([f64; 4], [f64; 4], f64); 2] = [
        ([3.0, -2.5, 1e-3, 7.0], [0.5, 0.0, -4.0, 2.0], 1.5),
        ([3.0, -2.5, 0.0, 0.0], [0.5, 9.0, 0.0, 0.0], -0.25),
    ];
    for (den, num, d) in cases {
        let a = ProperFraction::from_arrays(den, num, d);
        assert_eq!(a, ProperFraction::new(&den, &num, d));
        assert_eq!(a.order, if den[3] == 0.0 { 2 } else { 4 });
        assert_eq!((a.den(), a.num()), (&den[..a.order], &num[..a.order]));
    }
}
