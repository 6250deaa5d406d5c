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
#[rustfmt::skip]
enum Op {
    Const { dst: u32, value: f64 },
    Copy { dst: u32, src: u32 },
    Sin { dst: u32, src: u32 },
    Cos { dst: u32, src: u32 },
    /// dst = −src
    Neg { dst: u32, src: u32 },
    /// dst += src
    Add { dst: u32, src: u32 },
    /// dst −= src
    Sub { dst: u32, src: u32 },
    /// dst *= src
    Mul { dst: u32, src: u32 },
    /// dst /= src
    Div { dst: u32, src: u32 },
    // Fused by `fuse` (each the same roundings, in the same order, as the pair it replaces):
    /// dst = a · b
    Mul3 { dst: u32, a: u32, b: u32 },
    /// dst = k · a
    MulK { dst: u32, a: u32, k: f64 },
    /// dst = a + b
    Add3 { dst: u32, a: u32, b: u32 },
    /// dst = a − b
    Sub3 { dst: u32, a: u32, b: u32 },
    /// dst += a · b
    AddMul { dst: u32, a: u32, b: u32 },
    /// dst −= a · b
    SubMul { dst: u32, a: u32, b: u32 },
    /// dst += k · a
    AddMulK { dst: u32, a: u32, k: f64 },
    /// dst −= k · a
    SubMulK { dst: u32, a: u32, k: f64 },
}

impl Op {
    fn dst(&self) -> u32 {
        match *self {
            Op::Const { dst, .. }
            | Op::Copy { dst, .. }
            | Op::Sin { dst, .. }
            | Op::Cos { dst, .. }
            | Op::Neg { dst, .. }
            | Op::Add { dst, .. }
            | Op::Sub { dst, .. }
            | Op::Mul { dst, .. }
            | Op::Div { dst, .. }
            | Op::Mul3 { dst, .. }
            | Op::MulK { dst, .. }
            | Op::Add3 { dst, .. }
            | Op::Sub3 { dst, .. }
            | Op::AddMul { dst, .. }
            | Op::SubMul { dst, .. }
            | Op::AddMulK { dst, .. }
            | Op::SubMulK { dst, .. } => dst,
        }
    }

    /// Registers read (at most three; `u32::MAX` for none).
    fn reads(&self) -> [u32; 3] {
        const X: u32 = u32::MAX;
        match *self {
            Op::Const { .. } => [X; 3],
            Op::Copy { src, .. } | Op::Sin { src, .. } | Op::Cos { src, .. } | Op::Neg { src, .. } => [src, X, X],
            Op::Add { dst, src } | Op::Sub { dst, src } | Op::Mul { dst, src } | Op::Div { dst, src } => [dst, src, X],
            Op::Mul3 { a, b, .. } | Op::Add3 { a, b, .. } | Op::Sub3 { a, b, .. } => [a, b, X],
            Op::MulK { a, .. } => [a, X, X],
            Op::AddMul { dst, a, b } | Op::SubMul { dst, a, b } => [dst, a, b],
            Op::AddMulK { dst, a, .. } | Op::SubMulK { dst, a, .. } => [dst, a, X],
        }
    }
}

/// Fuses adjacent operations whose intermediate dies at once: `x = a; x *= b` → `x = a·b`,
/// `x = k; x *= a` → `x = k·a`, `x = a; x ± b` → `x = a ± b`, and a product consumed only by
/// the next accumulation → `d ± a·b` / `d ± k·a`. Each fused op performs the same IEEE
/// operations in the same order (no fused multiply-add), so results are unchanged.
fn fuse(ops: Vec<Op>, registers: usize, outputs: &[Out]) -> Vec<Op> {
    let pair = |x: Op, y: Op| -> Option<Op> {
        match (x, y) {
            (Op::Copy { dst, src: a }, Op::Mul { dst: d, src: b }) if d == dst && b != dst => {
                Some(Op::Mul3 { dst, a, b })
            }
            (Op::Const { dst, value: k }, Op::Mul { dst: d, src: a }) if d == dst && a != dst => {
                Some(Op::MulK { dst, a, k })
            }
            (Op::Copy { dst, src: a }, Op::Add { dst: d, src: b }) if d == dst && b != dst => {
                Some(Op::Add3 { dst, a, b })
            }
            (Op::Copy { dst, src: a }, Op::Sub { dst: d, src: b }) if d == dst && b != dst => {
                Some(Op::Sub3 { dst, a, b })
            }
            _ => None,
        }
    };
    let mut first: Vec<Op> = Vec::with_capacity(ops.len());
    let mut it = ops.into_iter().peekable();
    while let Some(x) = it.next() {
        match it.peek().and_then(|&y| pair(x, y)) {
            Some(f) => {
                it.next();
                first.push(f);
            }
            None => first.push(x),
        }
    }
    // Backwards liveness: for op k, is its result read at or after op k + 2, before it is
    // overwritten? (`live` holds the registers read from position p + 1 on.)
    let n = first.len();
    let mut live = vec![false; registers];
    for o in outputs {
        if let Out::Reg(r) = o {
            live[*r as usize] = true;
        }
    }
    let mut read_after_next = vec![true; n];
    for p in (0..n).rev() {
        if p >= 1 {
            read_after_next[p - 1] = live[first[p - 1].dst() as usize];
        }
        let op = first[p];
        live[op.dst() as usize] = false;
        for r in op.reads() {
            if r != u32::MAX {
                live[r as usize] = true;
            }
        }
    }
    let mut out = Vec::with_capacity(n);
    let mut k = 0;
    while k < n {
        let x = first[k];
        let s = x.dst();
        let fused = first.get(k + 1).and_then(|&y| match (x, y) {
            (Op::Mul3 { a, b, .. }, Op::Add { dst, src }) if src == s && dst != s => Some(Op::AddMul { dst, a, b }),
            (Op::Mul3 { a, b, .. }, Op::Sub { dst, src }) if src == s && dst != s => Some(Op::SubMul { dst, a, b }),
            (Op::MulK { a, k, .. }, Op::Add { dst, src }) if src == s && dst != s => Some(Op::AddMulK { dst, a, k }),
            (Op::MulK { a, k, .. }, Op::Sub { dst, src }) if src == s && dst != s => Some(Op::SubMulK { dst, a, k }),
            _ => None,
        });
        match fused {
            Some(f) if !read_after_next[k] => {
                out.push(f);
                k += 2;
            }
            _ => {
                out.push(x);
                k += 1;
            }
        }
    }
    out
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
        let outputs: Vec<Out> = program
            .outputs
            .iter()
            .map(|l| match b.leaf(l) {
                Ok(r) => Out::Reg(r),
                Err(x) => Out::Const(x),
            })
            .collect();
        let registers = b.high + 1;
        Tape {
            ops: fuse(b.ops, registers, &outputs),
            outputs,
            dof,
            orders,
            params,
            registers,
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
                Op::Mul3 { dst, a, b } => head[dst as usize] = head[a as usize] * head[b as usize],
                Op::MulK { dst, a, k } => head[dst as usize] = k * head[a as usize],
                Op::Add3 { dst, a, b } => head[dst as usize] = head[a as usize] + head[b as usize],
                Op::Sub3 { dst, a, b } => head[dst as usize] = head[a as usize] - head[b as usize],
                Op::AddMul { dst, a, b } => head[dst as usize] += head[a as usize] * head[b as usize],
                Op::SubMul { dst, a, b } => head[dst as usize] -= head[a as usize] * head[b as usize],
                Op::AddMulK { dst, a, k } => head[dst as usize] += k * head[a as usize],
                Op::SubMulK { dst, a, k } => head[dst as usize] -= k * head[a as usize],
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
