//! Execution of a lowered [`Program`] at run time: the program flattened once into register
//! operations, then run any number of times into a caller's register file, allocating
//! nothing. It computes what the emitted Rust of the same program computes, in the same
//! order of operations, so the two agree to round-off.
//!
//! Register layout: inputs `q⁽ᵒ⁾ⱼ` at `o·dof + j`, then parameters, then one register per
//! statement, then scratch for nested subexpressions.

use crate::lower::{Expr, Leaf, Program};

/// One register operation.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    Const {
        dst: u32,
        value: f64,
    },
    Copy {
        dst: u32,
        src: u32,
    },
    Sin {
        dst: u32,
        src: u32,
    },
    Cos {
        dst: u32,
        src: u32,
    },
    /// dst += k · src
    AddScaled {
        dst: u32,
        src: u32,
        k: f64,
    },
    /// dst += src
    Add {
        dst: u32,
        src: u32,
    },
    /// dst *= src
    Mul {
        dst: u32,
        src: u32,
    },
    /// dst = srcᵖ
    Powi {
        dst: u32,
        src: u32,
        p: i32,
    },
    /// dst *= srcᵖ
    MulPowi {
        dst: u32,
        src: u32,
        p: i32,
    },
}

/// Where an output is read from.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Out {
    Const(f64),
    Reg(u32),
}

/// A program ready to run; see the module doc.
#[derive(Debug, Clone, PartialEq)]
pub struct Tape {
    ops: Vec<Op>,
    outputs: Vec<Out>,
    dof: usize,
    orders: usize,
    params: usize,
    registers: usize,
}

struct Builder {
    ops: Vec<Op>,
    dof: usize,
    orders: usize,
    temp_base: usize,
    high: usize,
}

impl Builder {
    fn leaf(&self, l: &Leaf) -> Result<u32, f64> {
        let r = match *l {
            Leaf::Const(x) => return Err(x),
            Leaf::Input { joint, order } => order as usize * self.dof + joint,
            Leaf::Param(k) => self.dof * self.orders + k as usize,
            Leaf::Temp(k) => self.temp_base + k,
        };
        Ok(r as u32)
    }

    fn load(&mut self, l: &Leaf, dst: u32) {
        match self.leaf(l) {
            Ok(src) => self.ops.push(Op::Copy { dst, src }),
            Err(value) => self.ops.push(Op::Const { dst, value }),
        }
    }

    /// A register holding `e`: the leaf's own, or `scratch` after computing it there.
    fn operand(&mut self, e: &Expr, scratch: usize) -> u32 {
        if let Expr::Leaf(l) = e
            && let Ok(r) = self.leaf(l)
        {
            return r;
        }
        self.expr(e, scratch as u32, scratch + 1);
        scratch as u32
    }

    /// Computes `e` into `dst`, using registers from `scratch` up for subexpressions.
    fn expr(&mut self, e: &Expr, dst: u32, scratch: usize) {
        self.high = self.high.max(scratch);
        match e {
            Expr::Leaf(l) => self.load(l, dst),
            Expr::Sin(l) | Expr::Cos(l) => {
                let src = match self.leaf(l) {
                    Ok(r) => r,
                    Err(x) => {
                        self.ops.push(Op::Const { dst, value: x });
                        dst
                    }
                };
                self.ops.push(if matches!(e, Expr::Sin(_)) {
                    Op::Sin { dst, src }
                } else {
                    Op::Cos { dst, src }
                });
            }
            Expr::Sum { terms, constant } => {
                self.ops.push(Op::Const { dst, value: *constant });
                for (t, k) in terms {
                    let src = self.operand(t, scratch);
                    self.ops.push(if *k == 1.0 {
                        Op::Add { dst, src }
                    } else {
                        Op::AddScaled { dst, src, k: *k }
                    });
                }
            }
            Expr::Prod(factors) => {
                let mut first = true;
                for (f, p) in factors {
                    let src = self.operand(f, scratch);
                    self.ops.push(match (first, *p) {
                        (true, 1) => Op::Copy { dst, src },
                        (true, p) => Op::Powi { dst, src, p },
                        (false, 1) => Op::Mul { dst, src },
                        (false, p) => Op::MulPowi { dst, src, p },
                    });
                    first = false;
                }
                if first {
                    self.ops.push(Op::Const { dst, value: 1.0 });
                }
            }
        }
    }
}

impl Tape {
    /// Flattens `program`, whose inputs are `orders` derivative orders of `dof` joints and
    /// `params` parameters.
    pub fn new(program: &Program, dof: usize, orders: usize, params: usize) -> Self {
        let temp_base = dof * orders + params;
        let scratch = temp_base + program.stmts.len();
        let mut b = Builder {
            ops: Vec::new(),
            dof,
            orders,
            temp_base,
            high: scratch,
        };
        for (k, s) in program.stmts.iter().enumerate() {
            b.expr(&s.expr, (temp_base + k) as u32, scratch);
        }
        let outputs = program
            .outputs
            .iter()
            .map(|l| match b.leaf(l) {
                Ok(r) => Out::Reg(r),
                Err(x) => Out::Const(x),
            })
            .collect();
        Tape {
            ops: b.ops,
            outputs,
            dof,
            orders,
            params,
            registers: b.high + 1,
        }
    }

    /// Registers [`Tape::run`] needs.
    pub fn registers(&self) -> usize {
        self.registers
    }

    /// Number of outputs.
    pub fn outputs(&self) -> usize {
        self.outputs.len()
    }

    /// Number of operations (a size measure).
    pub fn len(&self) -> usize {
        self.ops.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ops.is_empty()
    }

    /// Runs the program into `out`: `orders[o]` holds q⁽ᵒ⁾ (one value per joint), `params`
    /// the parameters, `regs` is the register file. Returns `false`, computing nothing, when a
    /// slice has the wrong length.
    pub fn run(&self, orders: &[&[f64]], params: &[f64], regs: &mut [f64], out: &mut [f64]) -> bool {
        if orders.len() != self.orders
            || orders.iter().any(|o| o.len() != self.dof)
            || params.len() != self.params
            || regs.len() < self.registers
            || out.len() != self.outputs.len()
        {
            return false;
        }
        let (head, _) = regs.split_at_mut(self.registers);
        for (k, o) in orders.iter().enumerate() {
            head[k * self.dof..(k + 1) * self.dof].copy_from_slice(o);
        }
        let p0 = self.orders * self.dof;
        head[p0..p0 + self.params].copy_from_slice(params);
        // Register indices were checked against `registers` when the tape was built.
        for op in &self.ops {
            match *op {
                Op::Const { dst, value } => head[dst as usize] = value,
                Op::Copy { dst, src } => head[dst as usize] = head[src as usize],
                Op::Sin { dst, src } => head[dst as usize] = head[src as usize].sin(),
                Op::Cos { dst, src } => head[dst as usize] = head[src as usize].cos(),
                Op::AddScaled { dst, src, k } => head[dst as usize] += k * head[src as usize],
                Op::Add { dst, src } => head[dst as usize] += head[src as usize],
                Op::Mul { dst, src } => head[dst as usize] *= head[src as usize],
                Op::Powi { dst, src, p } => head[dst as usize] = head[src as usize].powi(p),
                Op::MulPowi { dst, src, p } => head[dst as usize] *= head[src as usize].powi(p),
            }
        }
        for (o, src) in out.iter_mut().zip(&self.outputs) {
            *o = match *src {
                Out::Const(x) => x,
                Out::Reg(r) => head[r as usize],
            };
        }
        true
    }
}
