//! Common-subexpression elimination and lowering to straight-line code.
//!
//! A DAG node used more than once becomes a `let` (the DAG already shares every equal
//! subexpression, so this is CSE); a node used once is inlined into its user. sin/cos of
//! a joint are computed once per call.

use crate::sym::{Id, Node, Pool, Symbol};
use std::collections::HashMap;

/// The shortest decimal within 4 ulps of `x` (2.3160000000000003 → 2.316): the round-off of
/// folding URDF constants, not physics. The generator prints constants this way.
pub fn shortest_decimal(x: f64) -> String {
    for digits in 1..=17 {
        let s = format!("{:.*e}", digits - 1, x);
        if let Ok(y) = s.parse::<f64>()
            && (y - x).abs() <= 4.0 * f64::EPSILON * x.abs()
        {
            return format!("{y:?}");
        }
    }
    format!("{x:?}")
}

/// The value a constant has in emitted code (its [`shortest_decimal`], sign kept), so that
/// the run-time backend computes with exactly the compiled code's constants.
pub fn emitted_value(x: f64) -> f64 {
    if !x.is_finite() || x == 0.0 {
        return x;
    }
    let m: f64 = shortest_decimal(x.abs()).parse().unwrap_or(x.abs());
    if x < 0.0 { -m } else { m }
}

/// A value a lowered expression can read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Leaf {
    Const(f64),
    /// `q_joint⁽ᵒʳᵈᵉʳ⁾`, an argument of the function.
    Input {
        joint: usize,
        order: u8,
    },
    /// A named parameter (argument of the function).
    Param(u32),
    /// The value of statement `k`.
    Temp(usize),
}

#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    Leaf(Leaf),
    Sin(Leaf),
    Cos(Leaf),
    Sum {
        terms: Vec<(Expr, f64)>,
        constant: f64,
    },
    /// Factors with integer powers; a power other than 1 always has a leaf base.
    Prod(Vec<(Expr, i32)>),
}

/// One `let`: its readable name and its value.
#[derive(Debug, Clone)]
pub struct Stmt {
    pub name: String,
    pub expr: Expr,
}

/// A straight-line program computing `outputs`.
#[derive(Debug, Clone)]
pub struct Program {
    pub stmts: Vec<Stmt>,
    pub outputs: Vec<Leaf>,
}

impl Program {
    /// Lowers `roots` of `pool`.
    pub fn lower(pool: &Pool, roots: &[Id]) -> Program {
        let order = pool.reachable(roots);
        let mut uses: HashMap<Id, usize> = HashMap::new();
        for &id in &order {
            let mut bump = |c: Id, n: usize| *uses.entry(c).or_insert(0) += n;
            match pool.node(id) {
                Node::Sum { terms, .. } => terms.iter().for_each(|t| bump(t.0, 1)),
                // A base raised to a power is read several times: give it a name.
                Node::Prod(f) => f.iter().for_each(|&(c, p)| bump(c, if p == 1 { 1 } else { 2 })),
                _ => {}
            }
        }
        for r in roots {
            *uses.entry(*r).or_insert(0) += 2;
        }
        let mut lw = Lowering {
            pool,
            uses,
            temps: HashMap::new(),
            angles: HashMap::new(),
            stmts: Vec::new(),
        };
        for &id in &order {
            let named = match pool.node(id) {
                Node::Const(_) | Node::Var(_) => false,
                Node::Sin(_) | Node::Cos(_) => true,
                _ => lw.uses.get(&id).copied().unwrap_or(0) >= 2,
            };
            // A mimic joint's angle a q_m + b, computed once before its sin and cos.
            if let Node::Sin(Symbol::Angle(k)) | Node::Cos(Symbol::Angle(k)) = *pool.node(id)
                && !lw.angles.contains_key(&k)
            {
                let a = pool.angle_of(k);
                let master = Leaf::Input {
                    joint: a.master,
                    order: 0,
                };
                lw.angles.insert(k, lw.stmts.len());
                lw.stmts.push(Stmt {
                    name: format!("qm{k}"),
                    expr: Expr::Sum {
                        terms: vec![(Expr::Leaf(master), a.multiplier)],
                        constant: a.offset,
                    },
                });
            }
            if named {
                let expr = lw.expr(id);
                let name = match pool.node(id) {
                    Node::Sin(Symbol::Joint { joint, .. }) => format!("s{joint}"),
                    Node::Cos(Symbol::Joint { joint, .. }) => format!("c{joint}"),
                    Node::Sin(Symbol::Angle(k)) => format!("sm{k}"),
                    Node::Cos(Symbol::Angle(k)) => format!("cm{k}"),
                    _ => format!("t{}", lw.stmts.len()),
                };
                lw.temps.insert(id, lw.stmts.len());
                lw.stmts.push(Stmt { name, expr });
            }
        }
        let outputs = roots
            .iter()
            .map(|&r| lw.leaf(r).expect("roots are leaves or named"))
            .collect();
        Program {
            stmts: lw.stmts,
            outputs,
        }
    }

    /// Number of floating-point operations (a size measure; sin/cos count as one).
    pub fn flops(&self) -> usize {
        fn count(e: &Expr) -> usize {
            match e {
                Expr::Leaf(_) => 0,
                Expr::Sin(_) | Expr::Cos(_) => 1,
                Expr::Sum { terms, constant } => {
                    let adds = terms.len() + usize::from(*constant != 0.0) - 1;
                    let muls = terms.iter().filter(|(_, k)| k.abs() != 1.0).count();
                    adds + muls + terms.iter().map(|(t, _)| count(t)).sum::<usize>()
                }
                Expr::Prod(f) => {
                    f.iter()
                        .map(|(x, p)| p.unsigned_abs() as usize + count(x))
                        .sum::<usize>()
                        - 1
                }
            }
        }
        self.stmts.iter().map(|s| count(&s.expr)).sum()
    }
}

struct Lowering<'a> {
    pool: &'a Pool,
    uses: HashMap<Id, usize>,
    temps: HashMap<Id, usize>,
    /// The statement of each mimic angle ([`Symbol::Angle`]).
    angles: HashMap<u32, usize>,
    stmts: Vec<Stmt>,
}

impl Lowering<'_> {
    fn leaf(&self, id: Id) -> Option<Leaf> {
        if let Some(&k) = self.temps.get(&id) {
            return Some(Leaf::Temp(k));
        }
        match self.pool.node(id) {
            Node::Const(b) => Some(Leaf::Const(f64::from_bits(*b))),
            Node::Var(Symbol::Joint { joint, order }) => Some(Leaf::Input {
                joint: *joint as usize,
                order: *order,
            }),
            Node::Var(Symbol::Param(k)) => Some(Leaf::Param(*k)),
            _ => None,
        }
    }

    fn expr(&self, id: Id) -> Expr {
        if let Some(l) = self.leaf(id) {
            return Expr::Leaf(l);
        }
        let arg = |s: &Symbol| match *s {
            Symbol::Joint { joint, order } => Leaf::Input {
                joint: joint as usize,
                order,
            },
            Symbol::Param(k) => Leaf::Param(k),
            Symbol::Angle(k) => Leaf::Temp(self.angles.get(&k).copied().unwrap_or(usize::MAX)),
        };
        match self.pool.node(id) {
            Node::Sin(s) => Expr::Sin(arg(s)),
            Node::Cos(s) => Expr::Cos(arg(s)),
            Node::Sum { terms, constant } => Expr::Sum {
                terms: terms.iter().map(|&(t, k)| (self.expr(t), f64::from_bits(k))).collect(),
                constant: f64::from_bits(*constant),
            },
            Node::Prod(f) => Expr::Prod(f.iter().map(|&(t, p)| (self.expr(t), p)).collect()),
            Node::Const(_) | Node::Var(_) => unreachable!("leaves handled above"),
        }
    }
}
