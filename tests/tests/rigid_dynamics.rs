//! Generated code vs the symbolic interpreter vs the numeric reference (RNEA, CRBA),
//! physical identities, and time derivatives vs finite differences (issue 3).

use flexjoint_cli::robot::builtin_descriptions_dir;
use flexjoint_codegen::RobotModel;
use flexjoint_codegen::dynamics::{RigidDynamics as Symbolic, joint_env};
use flexjoint_generated::RigidDynamics;
use flexjoint_runtime::crba::{CrbaData, crba};
use flexjoint_runtime::rnea::{RneaData, rnea};
use flexjoint_tests::{Rng, flat, rel_err};

const STATES: usize = 120;
const TOL: f64 = 1e-10;

fn model(name: &str) -> RobotModel {
    RobotModel::load_dir(&builtin_descriptions_dir().join(name)).unwrap()
}

fn random_state<const N: usize>(rng: &mut Rng) -> ([f64; N], [f64; N], [f64; N], [f64; N]) {
    (
        rng.array(-3.0, 3.0),
        rng.array(-2.0, 2.0),
        rng.array(-5.0, 5.0),
        rng.array(-10.0, 10.0),
    )
}

/// generated = symbolic interpreter = numeric reference for M, g, n; the thesis's
/// formulas (2.10) and n = C q̇ + g agree with the recursions.
fn three_way<R: RigidDynamics<N> + Default, const N: usize>(name: &str, seed: u64) {
    let m = model(name);
    let mut sym = Symbolic::derive(&m).unwrap();
    let thesis = sym.thesis_forms(&m);
    let mut rd = RneaData::new(&m);
    let mut cd = CrbaData::new(&m);
    let mut rng = Rng::new(seed);
    let mut worst = [0.0f64; 6];
    for _ in 0..STATES {
        let (q, qd, _, _) = random_state::<N>(&mut rng);
        let gen_m = flat(&R::default().mass_matrix(&q));
        let gen_g = R::default().gravity_torque(&q).to_vec();
        let gen_n = R::default().nonlinear_effects(&q, &qd).to_vec();
        // The one-pass entry point (shared kinematics) computes the same M and n.
        let (both_m, both_n) = R::default().mass_matrix_and_bias(&q, &qd);
        let (both_m, both_n) = (flat(&both_m), both_n.to_vec());

        let orders: [&[f64]; 2] = [&q, &qd];
        let env = joint_env(&orders);
        let p = &sym.pool;
        let ids = |v: &Vec<Vec<flexjoint_codegen::sym::Id>>| v.iter().flatten().copied().collect::<Vec<_>>();
        let sym_m = p.eval(&ids(&sym.mass_matrix), &env);
        let sym_m_jac = p.eval(&ids(&thesis.mass_matrix), &env);
        let sym_g = p.eval(&sym.gravity_torque, &env);
        let sym_g_jac = p.eval(&thesis.gravity_torque, &env);
        let sym_n = p.eval(&sym.nonlinear_effects, &env);
        let sym_n_chr = p.eval(&thesis.nonlinear_effects, &env);

        let num_m: Vec<f64> = crba(&m, &mut cd, &q).transpose().iter().copied().collect();
        let num_g = rnea(&m, &mut rd, &q, &[0.0; N], &[0.0; N]).to_vec();
        let num_n = rnea(&m, &mut rd, &q, &qd, &[0.0; N]).to_vec();

        let errs = [
            rel_err(&gen_m, &num_m)
                .max(rel_err(&sym_m, &num_m))
                .max(rel_err(&both_m, &num_m)),
            rel_err(&sym_m_jac, &num_m),
            rel_err(&gen_g, &num_g).max(rel_err(&sym_g, &num_g)),
            rel_err(&sym_g_jac, &num_g),
            rel_err(&gen_n, &num_n)
                .max(rel_err(&sym_n, &num_n))
                .max(rel_err(&both_n, &num_n)),
            rel_err(&sym_n_chr, &num_n),
        ];
        for (w, e) in worst.iter_mut().zip(errs) {
            *w = w.max(e);
        }
    }
    let labels = [
        "M (CRBA)",
        "M (2.10)",
        "g (RNEA)",
        "g (Jᵀg₀)",
        "n (RNEA)",
        "n (C q̇ + g)",
    ];
    for (l, w) in labels.iter().zip(worst) {
        assert!(w <= TOL, "{name}: {l} relative error {w:e} > {TOL:e}");
    }
}

/// Ṁ = C + Cᵀ, Ṁ − 2C skew-symmetric, C from the Christoffel symbols, g = ∂U/∂q.
fn identities<R: RigidDynamics<N> + Default, const N: usize>(name: &str, seed: u64) {
    let mut rng = Rng::new(seed);
    for _ in 0..STATES {
        let (q, qd, _, _) = random_state::<N>(&mut rng);
        let md = R::default().mass_matrix_dot(&q, &qd);
        let c = R::default().coriolis_matrix(&q, &qd);
        let chr = R::default().christoffel(&q);
        let scale = flat(&md)
            .iter()
            .chain(flat(&c).iter())
            .map(|x| x.abs())
            .fold(1e-12, f64::max);
        for i in 0..N {
            for j in 0..N {
                let sum = c[i][j] + c[j][i];
                assert!(
                    (md[i][j] - sum).abs() <= 1e-11 * scale,
                    "{name}: Ṁ ≠ C + Cᵀ at ({i},{j})"
                );
                let s_ij = md[i][j] - 2.0 * c[i][j];
                let s_ji = md[j][i] - 2.0 * c[j][i];
                assert!(
                    (s_ij + s_ji).abs() <= 1e-11 * scale,
                    "{name}: Ṁ − 2C not skew at ({i},{j})"
                );
                let c_ij: f64 = (0..N).map(|k| chr[i][j][k] * qd[k]).sum();
                assert!((c_ij - c[i][j]).abs() <= 1e-11 * scale, "{name}: C ≠ Σ c_ijk q̇_k");
                for (k, c_ijk) in chr[i][j].iter().enumerate() {
                    assert_eq!(*c_ijk, chr[i][k][j], "c_ijk = c_ikj exactly");
                }
            }
        }
        // g = ∂U/∂q by central differences of the generated potential energy.
        let g = R::default().gravity_torque(&q);
        let h = 1e-5;
        for k in 0..N {
            let (mut qp, mut qm) = (q, q);
            qp[k] += h;
            qm[k] -= h;
            let fd = (R::default().potential_energy(&qp) - R::default().potential_energy(&qm)) / (2.0 * h);
            assert!(
                (fd - g[k]).abs() <= 1e-6 * (1.0 + g[k].abs()),
                "{name}: g[{k}] = {} but ∂U/∂q = {fd}",
                g[k]
            );
        }
    }
}

/// 4th-order central difference of f along t.
fn ddt(f: impl Fn(f64) -> Vec<f64>, h: f64) -> Vec<f64> {
    let (a, b, c, d) = (f(2.0 * h), f(h), f(-h), f(-2.0 * h));
    (0..a.len())
        .map(|i| (-a[i] + 8.0 * b[i] - 8.0 * c[i] + d[i]) / (12.0 * h))
        .collect()
}

/// Ṁ, M̈, ṅ, n̈ against finite differences of the next-lower derivative along
/// q(t) = q + q̇t + q̈t²/2 + q⁽³⁾t³/6 + q⁽⁴⁾t⁴/24.
fn time_derivatives<R: RigidDynamics<N> + Default, const N: usize>(name: &str, seed: u64) {
    let mut rng = Rng::new(seed);
    let h = 1e-3;
    for _ in 0..STATES {
        let (q, qd, qdd, q3) = random_state::<N>(&mut rng);
        let q4: [f64; N] = rng.array(-10.0, 10.0);
        let at = |t: f64| -> [[f64; N]; 4] {
            let mut s = [[0.0; N]; 4];
            for k in 0..N {
                s[0][k] = q[k] + qd[k] * t + qdd[k] * t * t / 2.0 + q3[k] * t.powi(3) / 6.0 + q4[k] * t.powi(4) / 24.0;
                s[1][k] = qd[k] + qdd[k] * t + q3[k] * t * t / 2.0 + q4[k] * t.powi(3) / 6.0;
                s[2][k] = qdd[k] + q3[k] * t + q4[k] * t * t / 2.0;
                s[3][k] = q3[k] + q4[k] * t;
            }
            s
        };
        let checks: [(&str, Vec<f64>, Vec<f64>); 4] = [
            (
                "Ṁ",
                flat(&R::default().mass_matrix_dot(&q, &qd)),
                ddt(|t| flat(&R::default().mass_matrix(&at(t)[0])), h),
            ),
            (
                "M̈",
                flat(&R::default().mass_matrix_ddot(&q, &qd, &qdd)),
                ddt(
                    |t| {
                        let s = at(t);
                        flat(&R::default().mass_matrix_dot(&s[0], &s[1]))
                    },
                    h,
                ),
            ),
            (
                "ṅ",
                R::default().nonlinear_effects_dot(&q, &qd, &qdd).to_vec(),
                ddt(
                    |t| {
                        let s = at(t);
                        R::default().nonlinear_effects(&s[0], &s[1]).to_vec()
                    },
                    h,
                ),
            ),
            (
                "n̈",
                R::default().nonlinear_effects_ddot(&q, &qd, &qdd, &q3).to_vec(),
                ddt(
                    |t| {
                        let s = at(t);
                        R::default().nonlinear_effects_dot(&s[0], &s[1], &s[2]).to_vec()
                    },
                    h,
                ),
            ),
        ];
        for (label, exact, fd) in checks {
            let e = rel_err(&exact, &fd);
            assert!(e <= 1e-7, "{name}: {label} vs finite differences: relative error {e:e}");
        }
    }
}

/// ∂g/∂q (generated) against central differences of g from the numeric RNEA, an
/// independent algorithm; and symmetric (the Hessian of U).
fn gravity_stiffness<R: RigidDynamics<N> + Default, const N: usize>(name: &str, seed: u64) {
    let m = model(name);
    let mut data = RneaData::new(&m);
    let mut rng = Rng::new(seed);
    let zero = [0.0; N];
    for _ in 0..10 {
        let (q, _, _, _) = random_state::<N>(&mut rng);
        let k = R::default().gravity_stiffness(&q);
        let h = 1e-6;
        let mut fd = [[0.0; N]; N];
        for j in 0..N {
            let (mut qp, mut qm) = (q, q);
            qp[j] += h;
            qm[j] -= h;
            let gp = rnea(&m, &mut data, &qp, &zero, &zero).to_vec();
            let gm = rnea(&m, &mut data, &qm, &zero, &zero).to_vec();
            for i in 0..N {
                fd[i][j] = (gp[i] - gm[i]) / (2.0 * h);
            }
        }
        let scale = flat(&fd).iter().fold(1.0f64, |a, b| a.max(b.abs()));
        for i in 0..N {
            for j in 0..N {
                assert!(
                    (k[i][j] - fd[i][j]).abs() <= 1e-7 * scale,
                    "{name}: ∂g{i}/∂q{j} = {} vs finite differences {}",
                    k[i][j],
                    fd[i][j]
                );
                assert!((k[i][j] - k[j][i]).abs() <= 1e-12 * scale, "{name}: not symmetric");
            }
        }
    }
}

macro_rules! robot_tests {
    ($($robot:ident: $n:literal),*) => {$(
        mod $robot {
            use super::*;
            use flexjoint_generated::$robot::Robot;
            #[test]
            fn generated_symbolic_and_numeric_agree() {
                three_way::<Robot, $n>(stringify!($robot), 1);
            }
            #[test]
            fn physical_identities_hold() {
                identities::<Robot, $n>(stringify!($robot), 2);
            }
            #[test]
            fn time_derivatives_match_finite_differences() {
                time_derivatives::<Robot, $n>(stringify!($robot), 3);
            }
            #[test]
            fn gravity_stiffness_matches_finite_differences() {
                gravity_stiffness::<Robot, $n>(stringify!($robot), 4);
            }
        }
    )*};
}

robot_tests!(scara2: 2, rr_vertical: 2, scara4: 4, ur5: 6, panda: 7);

#[test]
fn hand_closed_forms_through_generated_code() {
    use flexjoint_generated::{rr_vertical, scara2};
    let mut rng = Rng::new(9);
    for _ in 0..20 {
        let q: [f64; 2] = rng.array(-3.0, 3.0);
        let m = scara2::mass_matrix(&q);
        let c2 = q[1].cos();
        assert!((m[0][0] - (2.316 + 1.2 * c2)).abs() < 1e-12);
        assert!((m[0][1] - (0.376 + 0.6 * c2)).abs() < 1e-12);
        assert!((m[1][1] - 0.376).abs() < 1e-12);
        assert_eq!(scara2::gravity_torque(&q), [0.0, 0.0]);
        let g = rr_vertical::gravity_torque(&q);
        let c12 = (q[0] + q[1]).cos();
        assert!((g[0] + 9.81 * (2.25 * q[0].cos() + 0.5 * c12)).abs() < 1e-12);
        assert!((g[1] + 9.81 * 0.5 * c12).abs() < 1e-12);
    }
}

#[test]
fn comparison_notices_a_one_percent_inertia_error() {
    let m = model("ur5");
    let mut cd = CrbaData::new(&m);
    let q = [0.3, -0.7, 1.1, 0.4, -0.2, 0.9];
    let good = flexjoint_generated::ur5::mass_matrix(&q);
    let num = crba(&m, &mut cd, &q).clone();
    assert!(rel_err(&flat(&good), &num.transpose().iter().copied().collect::<Vec<_>>()) < TOL);
    // One wrist inertia 1 % off must show far above the tolerance.
    let mut m2 = m.clone();
    m2.joints[3].body.inertia[(2, 2)] *= 1.01;
    let mut cd2 = CrbaData::new(&m2);
    let off = crba(&m2, &mut cd2, &q).clone();
    assert!(rel_err(&flat(&good), &off.transpose().iter().copied().collect::<Vec<_>>()) > 1e-6);
}

fn solve_matches_nalgebra<R: RigidDynamics<N> + Default, const N: usize>(seed: u64) {
    let mut rng = Rng::new(seed);
    for _ in 0..50 {
        let q: [f64; N] = rng.array(-3.0, 3.0);
        let b: [f64; N] = rng.array(-10.0, 10.0);
        let m = R::default().mass_matrix(&q);
        let x = R::default().solve_mass_matrix(&m, &b).expect("M is positive definite");
        let mm = nalgebra::SMatrix::<f64, N, N>::from_fn(|i, j| m[i][j]);
        let want = mm
            .cholesky()
            .unwrap()
            .solve(&nalgebra::SVector::<f64, N>::from_fn(|i, _| b[i]));
        let e = rel_err(&x, want.as_slice());
        assert!(e < 1e-10, "solve_mass_matrix: relative error {e:e}");
    }
    // Not positive definite: a clear None, not garbage.
    let mut bad = R::default().mass_matrix(&[0.1; N]);
    bad[N - 1][N - 1] = -1.0;
    assert_eq!(R::default().solve_mass_matrix(&bad, &[1.0; N]), None);
    let mut nan = R::default().mass_matrix(&[0.1; N]);
    nan[0][0] = f64::NAN;
    assert_eq!(R::default().solve_mass_matrix(&nan, &[1.0; N]), None);
}

#[test]
fn unrolled_ldlt_solves_like_cholesky() {
    solve_matches_nalgebra::<flexjoint_generated::scara2::Robot, 2>(41);
    solve_matches_nalgebra::<flexjoint_generated::scara4::Robot, 4>(42);
    solve_matches_nalgebra::<flexjoint_generated::ur5::Robot, 6>(43);
}

/// Every generated function equals the interpreter on the same expressions, entry by entry
/// (this covers the emission, including bodies split into parts).
fn generated_equals_interpreter<R: RigidDynamics<N> + Default, const N: usize>(name: &str, seed: u64) {
    let m = model(name);
    let sym = Symbolic::derive(&m).unwrap();
    let p = &sym.pool;
    let ids = |v: &Vec<Vec<flexjoint_codegen::sym::Id>>| v.iter().flatten().copied().collect::<Vec<_>>();
    let mut rng = Rng::new(seed);
    for _ in 0..20 {
        let (q, qd, qdd, q3) = random_state::<N>(&mut rng);
        let orders: [&[f64]; 4] = [&q, &qd, &qdd, &q3];
        let env = joint_env(&orders);
        let pairs: [(&str, Vec<f64>, Vec<f64>); 6] = [
            (
                "Ṁ",
                flat(&R::default().mass_matrix_dot(&q, &qd)),
                p.eval(&ids(&sym.mass_matrix_dot), &env),
            ),
            (
                "M̈",
                flat(&R::default().mass_matrix_ddot(&q, &qd, &qdd)),
                p.eval(&ids(&sym.mass_matrix_ddot), &env),
            ),
            (
                "ṅ",
                R::default().nonlinear_effects_dot(&q, &qd, &qdd).to_vec(),
                p.eval(&sym.nonlinear_effects_dot, &env),
            ),
            (
                "n̈",
                R::default().nonlinear_effects_ddot(&q, &qd, &qdd, &q3).to_vec(),
                p.eval(&sym.nonlinear_effects_ddot, &env),
            ),
            (
                "C",
                flat(&R::default().coriolis_matrix(&q, &qd)),
                p.eval(&ids(&sym.coriolis_matrix), &env),
            ),
            (
                "n",
                R::default().nonlinear_effects(&q, &qd).to_vec(),
                p.eval(&sym.nonlinear_effects, &env),
            ),
        ];
        for (label, a, b) in pairs {
            for (k, (x, y)) in a.iter().zip(&b).enumerate() {
                assert!(
                    (x - y).abs() <= 1e-10 * y.abs().max(1e-6),
                    "{name}: {label}[{k}]: generated {x} vs interpreter {y}"
                );
            }
        }
    }
}

#[test]
fn generated_code_equals_the_interpreter_entrywise() {
    generated_equals_interpreter::<flexjoint_generated::scara2::Robot, 2>("scara2", 51);
    generated_equals_interpreter::<flexjoint_generated::scara4::Robot, 4>("scara4", 52);
    generated_equals_interpreter::<flexjoint_generated::ur5::Robot, 6>("ur5", 53);
}

/// d/dt of the thesis's (2.10) M and of n = C q̇ + g (an independent DAG) equal the
/// emitted Ṁ, M̈, ṅ, n̈ entry by entry, each entry to its own scale.
#[test]
fn independent_derivations_agree_on_time_derivatives_entrywise() {
    let m = model("ur5");
    let mut sym = Symbolic::derive(&m).unwrap();
    let thesis = sym.thesis_forms(&m);
    let n = sym.dof;
    let p = &mut sym.pool;
    let mj: Vec<_> = thesis.mass_matrix.iter().flatten().copied().collect();
    let mj_d: Vec<_> = mj.iter().map(|&e| p.time_derivative(e)).collect();
    let mj_dd: Vec<_> = mj_d.iter().map(|&e| p.time_derivative(e)).collect();
    let nc_d: Vec<_> = thesis.nonlinear_effects.iter().map(|&e| p.time_derivative(e)).collect();
    let nc_dd: Vec<_> = nc_d.iter().map(|&e| p.time_derivative(e)).collect();
    let md: Vec<_> = sym.mass_matrix_dot.iter().flatten().copied().collect();
    let mdd: Vec<_> = sym.mass_matrix_ddot.iter().flatten().copied().collect();
    let mut rng = Rng::new(61);
    let mut worst: f64 = 0.0;
    for _ in 0..20 {
        let (q, qd, qdd, q3) = random_state::<6>(&mut rng);
        let orders: [&[f64]; 4] = [&q, &qd, &qdd, &q3];
        let env = joint_env(&orders);
        for (a, b) in [
            (&mj_d, &md),
            (&mj_dd, &mdd),
            (&nc_d, &sym.nonlinear_effects_dot),
            (&nc_dd, &sym.nonlinear_effects_ddot),
        ] {
            let (x, y) = (p.eval(a, &env), p.eval(b, &env));
            for (xi, yi) in x.iter().zip(&y) {
                worst = worst.max((xi - yi).abs() / yi.abs().max(1e-9));
            }
        }
    }
    assert_eq!(n, 6);
    assert!(worst < 1e-9, "worst entrywise relative difference {worst:e}");
}

/// The three forms a quantity is derived in (expanded, factored, recursive), and its other
/// derivations (C·v and C from the Newton–Euler recursion), compute the same values entry by
/// entry on every built-in robot, and the emitted program is the one with the fewest
/// operations.
#[test]
fn every_form_computes_the_same_quantities_and_the_cheapest_is_emitted() {
    use flexjoint_codegen::dynamics::{Form, lowered_quantities};
    use flexjoint_codegen::lower::Program;
    for name in ["scara2", "rr_vertical", "scara4", "ur5", "panda"] {
        let m = model(name);
        let n = m.dof();
        let forms: Vec<Symbolic> = Form::ALL
            .iter()
            .map(|f| Symbolic::derive_with(&m, f.options()).unwrap())
            .collect();
        let mut rng = Rng::new(71);
        for _ in 0..5 {
            let v: Vec<Vec<f64>> = (0..5)
                .map(|o| (0..n).map(|_| rng.uniform(-2.0, 2.0) * (1 + o) as f64).collect())
                .collect();
            let orders: Vec<&[f64]> = v.iter().map(|x| x.as_slice()).collect();
            let env = joint_env(&orders);
            let values: Vec<Vec<Vec<f64>>> = forms
                .iter()
                .map(|d| d.quantities().iter().map(|q| d.pool.eval(&q.roots, &env)).collect())
                .collect();
            for d in &forms {
                for (k, q) in d.quantities().iter().enumerate() {
                    let reference = &values[0][k];
                    let scale = reference.iter().fold(1e-9f64, |m, x| m.max(x.abs()));
                    for alt in &q.alternatives {
                        for (e, (a, b)) in d.pool.eval(alt, &env).iter().zip(reference).enumerate() {
                            assert!(
                                (a - b).abs() <= 1e-11 * scale,
                                "{name}: {} [{e}]: other derivation {a} vs {b}",
                                q.kind.name()
                            );
                        }
                    }
                }
            }
            let kinds = forms[0].quantities();
            for (k, q) in kinds.iter().enumerate() {
                let reference = &values[0][k];
                let scale = reference.iter().fold(1e-9f64, |m, x| m.max(x.abs()));
                for (f, form) in Form::ALL.iter().enumerate().skip(1) {
                    for (e, (a, b)) in values[f][k].iter().zip(reference).enumerate() {
                        assert!(
                            (a - b).abs() <= 1e-11 * scale,
                            "{name}: {} [{e}]: {} form {a} vs expanded {b}",
                            q.kind.name(),
                            form.name()
                        );
                    }
                }
            }
        }
        for l in lowered_quantities(&m).unwrap() {
            let k = forms[0].quantities().iter().position(|q| q.kind == l.kind).unwrap();
            let least = forms
                .iter()
                .flat_map(|d| {
                    let q = &d.quantities()[k];
                    std::iter::once(q.roots.clone())
                        .chain(q.alternatives.clone())
                        .map(|r| Program::lower(&d.pool, &r).flops())
                        .collect::<Vec<_>>()
                })
                .min()
                .unwrap();
            assert_eq!(l.program.flops(), least, "{name}: {}", l.kind.name());
            assert_eq!(l.flops_by_form.len(), Form::ALL.len());
        }
    }
}

/// Above `CHRISTOFFEL_TABLE_MAX_JOINTS` the generated `christoffel` assembles c_ijk from N calls
/// of `mass_matrix_dot`; the assembly equals the closed-form tables (another derivation: ∂M/∂q
/// by symbolic differentiation) of the built-in robots.
#[test]
fn christoffel_from_mass_matrix_dot_equals_the_table() {
    fn check<R: RigidDynamics<N> + Default, const N: usize>(name: &str) {
        let r = R::default();
        let mut rng = Rng::new(91);
        for _ in 0..10 {
            let q: [f64; N] = rng.array(-2.5, 2.5);
            let table = r.christoffel(&q);
            let assembled = flexjoint_generated::christoffel_from_mass_matrix_dot(&q, |q, qd| r.mass_matrix_dot(q, qd));
            let (a, b): (Vec<f64>, Vec<f64>) = (
                assembled.iter().flat_map(flat).collect(),
                table.iter().flat_map(flat).collect(),
            );
            assert!(rel_err(&a, &b) < 1e-13, "{name}: {:e}", rel_err(&a, &b));
        }
    }
    check::<flexjoint_generated::ur5::Robot, 6>("ur5");
    check::<flexjoint_generated::panda::Robot, 7>("panda");
    check::<flexjoint_generated::scara4::Robot, 4>("scara4");
}

/// A 13-joint arm (one above the table's limit): no Christoffel table and one form derived,
/// the emitted `christoffel` assembled on demand, and C from the Newton–Euler recursion.
#[test]
fn above_twelve_joints_the_christoffel_table_is_assembled_on_demand() {
    use flexjoint_codegen::dynamics::{CHRISTOFFEL_TABLE_MAX_JOINTS, Form, QuantityKind, lowered_quantities};
    let n = CHRISTOFFEL_TABLE_MAX_JOINTS + 1;
    let mut urdf = String::from("<robot name=\"arm13\"><link name=\"l0\"/>");
    for i in 1..=n {
        let axis = if i % 2 == 0 { "0 1 0" } else { "0 0 1" };
        urdf += &format!(
            "<joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{i}\"/><origin xyz=\"0.1 0.02 0.05\" rpy=\"0.1 0 0.2\"/><axis xyz=\"{axis}\"/><limit lower=\"-3\" upper=\"3\"/></joint><link name=\"l{i}\"><inertial><origin xyz=\"0.05 0 0\"/><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.02\" iyz=\"0\" izz=\"0.02\"/></inertial></link>",
            i - 1
        );
    }
    urdf += "</robot>";
    let m = RobotModel::from_sources(std::path::Path::new("arm13.urdf"), &urdf, None).unwrap();
    assert_eq!(m.dof(), n);
    assert_eq!(Form::tried(n), &[Form::Recursive]);
    let lowered = lowered_quantities(&m).unwrap();
    assert!(lowered.iter().all(|l| l.kind != QuantityKind::Christoffel));
    assert!(lowered.iter().any(|l| l.kind == QuantityKind::CoriolisMatrix));
    let (tokens, _) = flexjoint_codegen::generate::robot_module(&m, &Default::default()).unwrap();
    let text = tokens.to_string();
    assert!(
        text.contains("christoffel_from_mass_matrix_dot (q , mass_matrix_dot)"),
        "on-demand christoffel emitted"
    );
    assert!(text.contains("K :: Christoffel"), "and evaluated");
}
