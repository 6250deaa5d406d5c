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

/// One stage of a [`Program`] cut by [`Program::stages`]: its own statements, reading the
/// earlier stages' values as parameters (`Leaf::Param(slot)` of one carry array), and the
/// values it hands on (`carry[slot] = leaf`).
#[derive(Debug, Clone)]
pub struct Stage {
    pub program: Program,
    pub stores: Vec<(usize, Leaf)>,
}

/// A program run in stages whose inputs arrive in between (the laws' q̈ depends on the first
/// stage's M and n): each statement runs once, in the first stage whose outputs need it.
#[derive(Debug, Clone)]
pub struct Staged {
    pub stages: Vec<Stage>,
    /// Length of the carry array.
    pub carried: usize,
    /// The statement name of each carried value, by slot.
    pub names: Vec<String>,
}

impl Staged {
    /// Operations of every stage together (the copies through the carry array not counted).
    pub fn flops(&self) -> usize {
        self.stages.iter().map(|s| s.program.flops()).sum()
    }
}

impl Program {
    /// Cuts the program into stages: stage `s` computes the next `counts[s]` outputs. `None`
    /// when the counts do not add up to the outputs or the program reads parameters (their
    /// slots would collide with the carried values').
    pub fn stages(&self, counts: &[usize]) -> Option<Staged> {
        if counts.iter().sum::<usize>() != self.outputs.len() || self.reads_params() {
            return None;
        }
        let n = self.stmts.len();
        let mut stage_of_output = Vec::with_capacity(self.outputs.len());
        for (s, &c) in counts.iter().enumerate() {
            stage_of_output.extend(std::iter::repeat_n(s, c));
        }
        // The first stage that needs each statement: outputs, then users before their reads.
        let mut stage = vec![usize::MAX; n];
        for (l, &s) in self.outputs.iter().zip(&stage_of_output) {
            if let Leaf::Temp(k) = *l {
                stage[k] = stage[k].min(s);
            }
        }
        for k in (0..n).rev() {
            let mut reads = Vec::new();
            collect_temps(&self.stmts[k].expr, &mut reads);
            for t in reads {
                stage[t] = stage[t].min(stage[k]);
            }
        }
        // A value is carried when a later stage reads it.
        let mut slot = vec![usize::MAX; n];
        let mut carried = 0;
        let mut carry = |t: usize, reader: usize, slot: &mut Vec<usize>| {
            if stage[t] < reader && slot[t] == usize::MAX {
                slot[t] = carried;
                carried += 1;
            }
        };
        for (st, &reader) in self.stmts.iter().zip(&stage) {
            let mut reads = Vec::new();
            collect_temps(&st.expr, &mut reads);
            for t in reads {
                carry(t, reader, &mut slot);
            }
        }
        for (l, &s) in self.outputs.iter().zip(&stage_of_output) {
            if let Leaf::Temp(t) = *l {
                carry(t, s, &mut slot);
            }
        }
        let mut names = vec![String::new(); carried];
        for k in (0..n).filter(|&k| slot[k] != usize::MAX) {
            names[slot[k]] = self.stmts[k].name.clone();
        }
        let mut stages = Vec::with_capacity(counts.len());
        let mut first_output = 0;
        for (s, &c) in counts.iter().enumerate() {
            // Statement k of the whole program is statement local[k] of its stage.
            let mut local = vec![usize::MAX; n];
            let mut stmts = Vec::new();
            for k in (0..n).filter(|&k| stage[k] == s) {
                local[k] = stmts.len();
                stmts.push(self.stmts[k].clone());
            }
            let remap = |l: Leaf| match l {
                Leaf::Temp(t) if stage[t] == s => Leaf::Temp(local[t]),
                Leaf::Temp(t) => Leaf::Param(slot[t] as u32),
                other => other,
            };
            for st in &mut stmts {
                map_leaves(&mut st.expr, &remap);
            }
            let outputs = self.outputs[first_output..first_output + c]
                .iter()
                .map(|&l| remap(l))
                .collect();
            first_output += c;
            let stores = (0..n)
                .filter(|&k| stage[k] == s && slot[k] != usize::MAX)
                .map(|k| (slot[k], Leaf::Temp(local[k])))
                .collect();
            stages.push(Stage {
                program: Program { stmts, outputs },
                stores,
            });
        }
        Some(Staged { stages, carried, names })
    }

    fn reads_params(&self) -> bool {
        fn reads(e: &Expr) -> bool {
            match e {
                Expr::Leaf(l) | Expr::Sin(l) | Expr::Cos(l) => matches!(l, Leaf::Param(_)),
                Expr::Sum { terms, .. } => terms.iter().any(|(t, _)| reads(t)),
                Expr::Prod(f) => f.iter().any(|(t, _)| reads(t)),
            }
        }
        self.stmts.iter().any(|s| reads(&s.expr)) || self.outputs.iter().any(|l| matches!(l, Leaf::Param(_)))
    }
}

/// The statements an expression reads.
fn collect_temps(e: &Expr, out: &mut Vec<usize>) {
    match e {
        Expr::Leaf(Leaf::Temp(t)) | Expr::Sin(Leaf::Temp(t)) | Expr::Cos(Leaf::Temp(t)) => out.push(*t),
        Expr::Leaf(_) | Expr::Sin(_) | Expr::Cos(_) => {}
        Expr::Sum { terms, .. } => terms.iter().for_each(|(t, _)| collect_temps(t, out)),
        Expr::Prod(f) => f.iter().for_each(|(t, _)| collect_temps(t, out)),
    }
}

fn map_leaves(e: &mut Expr, f: &impl Fn(Leaf) -> Leaf) {
    match e {
        Expr::Leaf(l) | Expr::Sin(l) | Expr::Cos(l) => *l = f(*l),
        Expr::Sum { terms, .. } => terms.iter_mut().for_each(|(t, _)| map_leaves(t, f)),
        Expr::Prod(fs) => fs.iter_mut().for_each(|(t, _)| map_leaves(t, f)),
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
