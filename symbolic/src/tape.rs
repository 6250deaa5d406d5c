//! Execution of a lowered [`Program`] at run time: the program flattened once into register
//! operations, then run any number of times into a caller's register file, allocating
//! nothing. It performs the emitted Rust's arithmetic exactly: the same constants
//! ([`emitted_value`]), the same association (`c + k·a·b − …`, left to right), powers as
//! repeated products and negative powers as one division, so compiled and run-time results
//! are the same numbers.
//!
//! Register layout: inputs `q⁽ᵒ⁾ⱼ` at `o·dof + j`, then parameters, then one register per
//! statement, then scratch for nested subexpressions.

use crate::lower::{Expr, Leaf, Program, emitted_value};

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
    /// dst = −src
    Neg {
        dst: u32,
        src: u32,
    },
    /// dst += src
    Add {
        dst: u32,
        src: u32,
    },
    /// dst −= src
    Sub {
        dst: u32,
        src: u32,
    },
    /// dst *= src
    Mul {
        dst: u32,
        src: u32,
    },
    /// dst /= src
    Div {
        dst: u32,
        src: u32,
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
            Leaf::Const(x) => return Err(emitted_value(x)),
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
            // Emitted as `c + a − m·b …` (the constant first when non-zero), left to right.
            Expr::Sum { terms, constant } => {
                let mut first = true;
                if *constant != 0.0 {
                    self.ops.push(Op::Const {
                        dst,
                        value: emitted_value(*constant),
                    });
                    first = false;
                }
                for (t, k) in terms {
                    let mag = k.abs();
                    let src = if mag == 1.0 {
                        self.operand(t, scratch)
                    } else {
                        self.scaled(t, emitted_value(mag), scratch as u32, scratch + 1);
                        scratch as u32
                    };
                    self.ops.push(match (first, *k < 0.0) {
                        (true, false) => Op::Copy { dst, src },
                        (true, true) => Op::Neg { dst, src },
                        (false, false) => Op::Add { dst, src },
                        (false, true) => Op::Sub { dst, src },
                    });
                    first = false;
                }
                if first {
                    self.ops.push(Op::Const { dst, value: 0.0 });
                }
            }
            Expr::Prod(factors) => self.product(factors, None, dst, scratch),
        }
    }

    /// `m · t` as emitted: `m * a * b / d` for a product `t`, `m * (t)` otherwise.
    fn scaled(&mut self, t: &Expr, m: f64, dst: u32, scratch: usize) {
        self.high = self.high.max(scratch);
        if let Expr::Prod(factors) = t {
            self.product(factors, Some(m), dst, scratch);
        } else {
            let src = self.operand(t, scratch);
            self.ops.push(Op::Const { dst, value: m });
            self.ops.push(Op::Mul { dst, src });
        }
    }

    /// A product as emitted: `[m *] a * a * b` over the positive powers (repeated), then one
    /// division by the product of the negative ones; `1.0` when there is no positive factor.
    fn product(&mut self, factors: &[(Expr, i32)], scale: Option<f64>, dst: u32, scratch: usize) {
        self.high = self.high.max(scratch + 1);
        let mut started = false;
        if let Some(m) = scale {
            self.ops.push(Op::Const { dst, value: m });
            started = true;
        }
        let mut den: Vec<u32> = Vec::new();
        let mut next = scratch;
        for (f, p) in factors {
            // A power other than 1 always has a leaf base; other factors appear once.
            let src = self.operand(f, next);
            if src == next as u32 {
                next += 1;
                self.high = self.high.max(next);
            }
            for _ in 0..p.unsigned_abs() {
                if *p > 0 {
                    self.ops.push(if started {
                        Op::Mul { dst, src }
                    } else {
                        Op::Copy { dst, src }
                    });
                    started = true;
                } else {
                    den.push(src);
                }
            }
        }
        if !started {
            self.ops.push(Op::Const { dst, value: 1.0 });
        }
        if let Some((first, rest)) = den.split_first() {
            let d = next as u32;
            self.high = self.high.max(next + 1);
            self.ops.push(Op::Copy { dst: d, src: *first });
            for &src in rest {
                self.ops.push(Op::Mul { dst: d, src });
            }
            self.ops.push(Op::Div { dst, src: d });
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
                Op::Neg { dst, src } => head[dst as usize] = -head[src as usize],
                Op::Add { dst, src } => head[dst as usize] += head[src as usize],
                Op::Sub { dst, src } => head[dst as usize] -= head[src as usize],
                Op::Mul { dst, src } => head[dst as usize] *= head[src as usize],
                Op::Div { dst, src } => head[dst as usize] /= head[src as usize],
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
