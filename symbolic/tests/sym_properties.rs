//! Property tests of the symbolic engine: simplification, CSE/lowering and differentiation
//! preserve values at random points.

use flexjoint_symbolic::lower::{Expr, Leaf, Program};
use flexjoint_symbolic::sym::{Id, Pool, Symbol};
use proptest::prelude::*;

/// An expression tree, evaluated directly (no simplification) as the reference.
#[derive(Debug, Clone)]
enum Ast {
    Const(f64),
    Q(usize, u8),
    Sin(usize),
    Cos(usize),
    /// sin / cos of a mimic angle a·q_j + b ([`Symbol::Angle`]).
    SinAngle(usize, f64, f64),
    CosAngle(usize, f64, f64),
    Add(Box<Ast>, Box<Ast>),
    Sub(Box<Ast>, Box<Ast>),
    Mul(Box<Ast>, Box<Ast>),
    Scale(Box<Ast>, f64),
}

fn ast() -> impl Strategy<Value = Ast> {
    let leaf = prop_oneof![
        (-3.0..3.0f64).prop_map(Ast::Const),
        (0..3usize, 0..2u8).prop_map(|(j, o)| Ast::Q(j, o)),
        (0..3usize).prop_map(Ast::Sin),
        (0..3usize).prop_map(Ast::Cos),
        (0..3usize, -2.0..2.0f64, -1.0..1.0f64).prop_map(|(j, a, b)| Ast::SinAngle(j, a, b)),
        (0..3usize, -2.0..2.0f64, -1.0..1.0f64).prop_map(|(j, a, b)| Ast::CosAngle(j, a, b)),
    ];
    leaf.prop_recursive(5, 48, 2, |inner| {
        prop_oneof![
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Ast::Add(Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Ast::Sub(Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Ast::Mul(Box::new(a), Box::new(b))),
            (inner, -2.0..2.0f64).prop_map(|(a, k)| Ast::Scale(Box::new(a), k)),
        ]
    })
}

fn value(a: &Ast, x: &[[f64; 3]; 3]) -> f64 {
    match a {
        Ast::Const(c) => *c,
        Ast::Q(j, o) => x[*o as usize][*j],
        Ast::Sin(j) => x[0][*j].sin(),
        Ast::Cos(j) => x[0][*j].cos(),
        Ast::SinAngle(j, a, b) => (a * x[0][*j] + b).sin(),
        Ast::CosAngle(j, a, b) => (a * x[0][*j] + b).cos(),
        Ast::Add(a, b) => value(a, x) + value(b, x),
        Ast::Sub(a, b) => value(a, x) - value(b, x),
        Ast::Mul(a, b) => value(a, x) * value(b, x),
        Ast::Scale(a, k) => k * value(a, x),
    }
}

fn build(p: &mut Pool, a: &Ast) -> Id {
    match a {
        Ast::Const(c) => p.constant(*c),
        Ast::Q(j, o) => p.q(*j, *o),
        Ast::Sin(j) => p.sin(Symbol::q(*j, 0)),
        Ast::Cos(j) => p.cos(Symbol::q(*j, 0)),
        Ast::SinAngle(j, a, b) => {
            let s = p.angle(*j, *a, *b);
            p.sin(s)
        }
        Ast::CosAngle(j, a, b) => {
            let s = p.angle(*j, *a, *b);
            p.cos(s)
        }
        Ast::Add(a, b) => {
            let (x, y) = (build(p, a), build(p, b));
            p.add(x, y)
        }
        Ast::Sub(a, b) => {
            let (x, y) = (build(p, a), build(p, b));
            p.sub(x, y)
        }
        Ast::Mul(a, b) => {
            let (x, y) = (build(p, a), build(p, b));
            p.mul(x, y)
        }
        Ast::Scale(a, k) => {
            let x = build(p, a);
            p.scale(x, *k)
        }
    }
}

fn env(x: &[[f64; 3]; 3]) -> impl Fn(Symbol) -> f64 + '_ {
    move |s| match s {
        Symbol::Joint { joint, order } => x.get(order as usize).map_or(0.0, |v| v[joint as usize]),
        Symbol::Param(_) | Symbol::Angle(_) => f64::NAN,
    }
}

/// An evaluator of lowered programs, written separately from the pool's interpreter.
fn run_program(prog: &Program, x: &[[f64; 3]; 3]) -> Vec<f64> {
    fn leaf(l: &Leaf, x: &[[f64; 3]; 3], t: &[f64]) -> f64 {
        match *l {
            Leaf::Const(c) => c,
            Leaf::Input { joint, order } => x[order as usize][joint],
            Leaf::Param(_) => f64::NAN,
            Leaf::Temp(k) => t[k],
        }
    }
    fn expr(e: &Expr, x: &[[f64; 3]; 3], t: &[f64]) -> f64 {
        match e {
            Expr::Leaf(l) => leaf(l, x, t),
            Expr::Sin(l) => leaf(l, x, t).sin(),
            Expr::Cos(l) => leaf(l, x, t).cos(),
            Expr::Sum { terms, constant } => terms.iter().fold(*constant, |acc, (e, k)| acc + k * expr(e, x, t)),
            Expr::Prod(f) => f.iter().fold(1.0, |acc, (e, p)| acc * expr(e, x, t).powi(*p)),
        }
    }
    let mut temps = Vec::with_capacity(prog.stmts.len());
    for s in &prog.stmts {
        let v = expr(&s.expr, x, &temps);
        temps.push(v);
    }
    prog.outputs.iter().map(|l| leaf(l, x, &temps)).collect()
}

fn point() -> impl Strategy<Value = [[f64; 3]; 3]> {
    prop::array::uniform3(prop::array::uniform3(-2.0..2.0f64))
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn simplification_preserves_values(a in ast(), x in point(), limit in prop_oneof![Just(1usize), Just(8), Just(64)]) {
        let mut p = Pool::new();
        p.expand_limit = limit;
        let id = build(&mut p, &a);
        let got = p.eval(&[id], &env(&x))[0];
        prop_assert!(close(got, value(&a, &x), 1e-9), "{got} vs {}", value(&a, &x));
    }

    #[test]
    fn lowering_and_cse_preserve_values(a in ast(), b in ast(), x in point()) {
        let mut p = Pool::new();
        let ia = build(&mut p, &a);
        let ib = build(&mut p, &b);
        let both = p.mul(ia, ib);
        let roots = [ia, ib, both, ia];
        let prog = Program::lower(&p, &roots);
        let want = p.eval(&roots, &env(&x));
        let got = run_program(&prog, &x);
        for (g, w) in got.iter().zip(&want) {
            prop_assert!(close(*g, *w, 1e-12), "{g} vs {w}");
        }
    }

    #[test]
    fn derivatives_match_finite_differences(a in ast(), x in point(), k in 0..3usize) {
        let mut p = Pool::new();
        let id = build(&mut p, &a);
        let d = p.diff(id, Symbol::q(k, 0));
        let h = 1e-6;
        let (mut xp, mut xm) = (x, x);
        xp[0][k] += h;
        xm[0][k] -= h;
        let fd = (value(&a, &xp) - value(&a, &xm)) / (2.0 * h);
        let an = p.eval(&[d], &env(&x))[0];
        prop_assert!(close(an, fd, 1e-5), "∂/∂q{k}: {an} vs finite difference {fd}");
    }

    #[test]
    fn time_derivative_is_the_total_derivative(a in ast(), x in point()) {
        // Along q(t) = q + q̇ t + q̈ t²/2 (so q̇(t) = q̇ + q̈ t).
        let mut p = Pool::new();
        let id = build(&mut p, &a);
        let d = p.time_derivative(id);
        let at = |t: f64| -> [[f64; 3]; 3] {
            let mut y = x;
            for j in 0..3 {
                y[0][j] = x[0][j] + x[1][j] * t + x[2][j] * t * t / 2.0;
                y[1][j] = x[1][j] + x[2][j] * t;
            }
            y
        };
        let h = 1e-6;
        let fd = (value(&a, &at(h)) - value(&a, &at(-h))) / (2.0 * h);
        let an = p.eval(&[d], &env(&x))[0];
        prop_assert!(close(an, fd, 1e-5), "d/dt: {an} vs finite difference {fd}");
    }
}
