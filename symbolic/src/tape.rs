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
    /// dst = r[f₀] · r[f₁] · … (left to right), factors `factors[start..start + len]`.
    Product { dst: u32, start: u32, len: u32 },
    /// dst = k · r[f₀] · r[f₁] · … (left to right).
    ScaledProduct { dst: u32, start: u32, len: u32, k: f64 },
    /// dst += kᵢ · r[aᵢ] for each term of `terms[start..start + len]`, in order
    /// (a subtraction `dst −= k·a` is the term (−k, a): the same rounding).
    Axpy { dst: u32, start: u32, len: u32 },
    /// dst = k₀ · r[a₀] + k₁ · r[a₁] + … (left to right) over `terms[start..start + len]`:
    /// `d = k·a` followed by `d ± k·b …` (the same roundings as the ops it replaces).
    Combination { dst: u32, start: u32, len: u32 },
    /// dst += kᵢ · r[f_{i,0}] · r[f_{i,1}] · … for each term of `products[start..start + len]`,
    /// a term being (k, first factor, factor count) into `factors` (left to right, as
    /// `dst + k * a * b` is emitted; a unit or negated k is exact).
    SumOfProducts { dst: u32, start: u32, len: u32 },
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
            | Op::SubMulK { dst, .. }
            | Op::Product { dst, .. }
            | Op::ScaledProduct { dst, .. }
            | Op::Axpy { dst, .. }
            | Op::Combination { dst, .. }
            | Op::SumOfProducts { dst, .. } => dst,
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
            // Runs read their tables too: see `Runs::reads`.
            Op::Product { .. } | Op::ScaledProduct { .. } => [X; 3],
            Op::Axpy { dst, .. } | Op::SumOfProducts { dst, .. } => [dst, X, X],
            Op::Combination { .. } => [X; 3],
        }
    }
}

/// Side tables of the run operations.
#[derive(Debug, Clone, Default, PartialEq)]
struct Runs {
    factors: Vec<u32>,
    terms: Vec<(f64, u32)>,
    products: Vec<(f64, u32, u32)>,
}

impl Runs {
    /// Every register `op` reads, its tables included.
    fn reads(&self, op: &Op, mut f: impl FnMut(u32)) {
        for r in op.reads() {
            if r != u32::MAX {
                f(r);
            }
        }
        match *op {
            Op::Product { start, len, .. } | Op::ScaledProduct { start, len, .. } => self.factors
                [start as usize..(start + len) as usize]
                .iter()
                .for_each(|&r| f(r)),
            Op::Axpy { start, len, .. } | Op::Combination { start, len, .. } => self.terms
                [start as usize..(start + len) as usize]
                .iter()
                .for_each(|&(_, r)| f(r)),
            Op::SumOfProducts { start, len, .. } => {
                for &(_, first, count) in &self.products[start as usize..(start + len) as usize] {
                    self.factors[first as usize..(first + count) as usize]
                        .iter()
                        .for_each(|&r| f(r));
                }
            }
            _ => {}
        }
    }
}

/// For each op: is its result read at or after the op two places on, before it is
/// overwritten? (Backwards liveness; `live` holds the registers read from p + 1 on.)
fn read_after_next(ops: &[Op], runs: &Runs, registers: usize, outputs: &[Out]) -> Vec<bool> {
    let mut live = vec![false; registers];
    for o in outputs {
        if let Out::Reg(r) = o {
            live[*r as usize] = true;
        }
    }
    let mut after = vec![true; ops.len()];
    for p in (0..ops.len()).rev() {
        if p >= 1 {
            after[p - 1] = live[ops[p - 1].dst() as usize];
        }
        live[ops[p].dst() as usize] = false;
        runs.reads(&ops[p], |r| live[r as usize] = true);
    }
    after
}

/// Folds `s = k·a·b…; d ± s` (a product whose only reader is the accumulation) and the
/// terms of an adjacent [`Op::Axpy`] into one [`Op::SumOfProducts`] on `d`.
fn sums_of_products(ops: Vec<Op>, runs: &mut Runs, registers: usize, outputs: &[Out]) -> Vec<Op> {
    let after = read_after_next(&ops, runs, registers, outputs);
    // A product as a term: (k, first factor, count), or None.
    let term = |op: &Op, runs: &mut Runs| -> Option<(u32, (f64, u32, u32))> {
        match *op {
            Op::Product { dst, start, len } => Some((dst, (1.0, start, len))),
            Op::ScaledProduct { dst, start, len, k } => Some((dst, (k, start, len))),
            Op::Mul3 { dst, a, b } => {
                let first = runs.factors.len() as u32;
                runs.factors.extend([a, b]);
                Some((dst, (1.0, first, 2)))
            }
            _ => None,
        }
    };
    let mut out: Vec<Op> = Vec::with_capacity(ops.len());
    let mut k = 0;
    while k < ops.len() {
        // `s = product; d ± s` with s dead after the accumulation.
        let pair = match (ops[k], ops.get(k + 1)) {
            (x, Some(&Op::Add { dst, src })) | (x, Some(&Op::Sub { dst, src }))
                if src == x.dst() && dst != src && !after[k] =>
            {
                let negate = matches!(ops[k + 1], Op::Sub { .. });
                term(&x, runs)
                    // The loop keeps the running sum in a local: a factor reading it stays out.
                    .filter(|(_, (_, first, count))| {
                        !runs.factors[*first as usize..(*first + *count) as usize].contains(&dst)
                    })
                    .map(|(_, (c, first, count))| (dst, (if negate { -c } else { c }, first, count)))
            }
            _ => None,
        };
        // `d ± a·b` joins a sum on d just emitted, or starts one when the next op is another.
        let accumulate = |op: Option<&Op>| match op {
            Some(&Op::AddMul { dst, a, b }) if a != dst && b != dst => Some((dst, a, b, 1.0)),
            Some(&Op::SubMul { dst, a, b }) if a != dst && b != dst => Some((dst, a, b, -1.0)),
            _ => None,
        };
        let single = match (pair, accumulate(ops.get(k))) {
            (None, Some((dst, a, b, c))) => {
                let joins = match out.last() {
                    Some(&Op::SumOfProducts { dst: d, start, len }) => {
                        d == dst && (start + len) as usize == runs.products.len()
                    }
                    Some(&Op::Axpy { dst: d, .. }) => d == dst,
                    _ => false,
                };
                let next = accumulate(ops.get(k + 1)).is_some_and(|(d, ..)| d == dst);
                (joins || next).then(|| {
                    let first = runs.factors.len() as u32;
                    runs.factors.extend([a, b]);
                    (dst, (c, first, 2))
                })
            }
            _ => None,
        };
        let consumed = if single.is_some() { 1 } else { 2 };
        let Some((dst, t)) = pair.or(single) else {
            out.push(ops[k]);
            k += 1;
            continue;
        };
        // Join an Axpy or SumOfProducts just emitted into the same register.
        let start = match out.last().copied() {
            Some(Op::SumOfProducts { dst: d, start, len })
                if d == dst && (start + len) as usize == runs.products.len() =>
            {
                out.pop();
                start
            }
            Some(Op::Axpy {
                dst: d,
                start: ts,
                len: tl,
            }) if d == dst => {
                out.pop();
                let start = runs.products.len() as u32;
                for i in ts..ts + tl {
                    let (c, a) = runs.terms[i as usize];
                    let first = runs.factors.len() as u32;
                    runs.factors.push(a);
                    runs.products.push((c, first, 1));
                }
                start
            }
            _ => runs.products.len() as u32,
        };
        runs.products.push(t);
        out.push(Op::SumOfProducts {
            dst,
            start,
            len: runs.products.len() as u32 - start,
        });
        k += consumed;
    }
    out
}

/// The peephole skeleton: where `rewrite(k, op k, op k + 1)` gives one operation, it
/// replaces the pair; every other operation is kept as it is.
fn pairwise(ops: &[Op], mut rewrite: impl FnMut(usize, Op, Op) -> Option<Op>) -> Vec<Op> {
    let mut out = Vec::with_capacity(ops.len());
    let mut k = 0;
    while k < ops.len() {
        match ops.get(k + 1).and_then(|&y| rewrite(k, ops[k], y)) {
            Some(op) => {
                out.push(op);
                k += 2;
            }
            None => {
                out.push(ops[k]);
                k += 1;
            }
        }
    }
    out
}

/// Writes a result straight where it is copied or negated: `s = X; d = s` → `d = X` and
/// `s = k·a; d = −s` → `d = (−k)·a` (−(k·a) = (−k)·a exactly), when s dies at once and X
/// neither accumulates into its destination nor reads d.
fn rename(ops: Vec<Op>, runs: &Runs, registers: usize, outputs: &[Out]) -> Vec<Op> {
    let after = read_after_next(&ops, runs, registers, outputs);
    pairwise(&ops, |k, x, y| {
        let s = x.dst();
        let reads_target = |d: u32| {
            let mut hit = false;
            runs.reads(&x, |r| hit |= r == d);
            hit
        };
        match (x, y) {
            (_, Op::Copy { dst: d, src }) if src == s && d != s && !after[k] && !reads_target(d) => match x {
                Op::Mul3 { a, b, .. } => Some(Op::Mul3 { dst: d, a, b }),
                Op::MulK { a, k, .. } => Some(Op::MulK { dst: d, a, k }),
                Op::Add3 { a, b, .. } => Some(Op::Add3 { dst: d, a, b }),
                Op::Sub3 { a, b, .. } => Some(Op::Sub3 { dst: d, a, b }),
                Op::Product { start, len, .. } => Some(Op::Product { dst: d, start, len }),
                Op::ScaledProduct { start, len, k, .. } => Some(Op::ScaledProduct { dst: d, start, len, k }),
                _ => None,
            },
            (Op::MulK { a, k: c, .. }, Op::Neg { dst: d, src }) if src == s && d != s && !after[k] && a != d => {
                Some(Op::MulK { dst: d, a, k: -c })
            }
            (Op::ScaledProduct { start, len, k: c, .. }, Op::Neg { dst: d, src })
                if src == s && d != s && !after[k] && !reads_target(d) =>
            {
                Some(Op::ScaledProduct {
                    dst: d,
                    start,
                    len,
                    k: -c,
                })
            }
            _ => None,
        }
    })
}

/// Collapses chains into runs: `d = a·b; d *= c; …` into one [`Op::Product`], and
/// consecutive `d ± k·a` into one [`Op::Axpy`]; one dispatch instead of one per operation.
fn runs(ops: Vec<Op>) -> (Vec<Op>, Runs) {
    let mut t = Runs::default();
    let mut out = Vec::with_capacity(ops.len());
    let mut k = 0;
    while k < ops.len() {
        match ops[k] {
            head @ (Op::Mul3 { dst, .. } | Op::MulK { dst, .. }) if matches!(ops.get(k + 1), Some(Op::Mul { dst: d, src }) if *d == dst && *src != dst) =>
            {
                // `d = a·b` or `d = k·a`, then `d *= f` …: one (scaled) product.
                let start = t.factors.len() as u32;
                match head {
                    Op::Mul3 { a, b, .. } => t.factors.extend([a, b]),
                    Op::MulK { a, .. } => t.factors.push(a),
                    _ => {}
                }
                k += 1;
                while let Some(&Op::Mul { dst: d, src }) = ops.get(k) {
                    if d != dst || src == dst {
                        break;
                    }
                    t.factors.push(src);
                    k += 1;
                }
                let len = t.factors.len() as u32 - start;
                out.push(match head {
                    Op::MulK { k: c, .. } => Op::ScaledProduct { dst, start, len, k: c },
                    _ => Op::Product { dst, start, len },
                });
            }
            Op::AddMulK { dst, a, .. } | Op::SubMulK { dst, a, .. }
                if a != dst
                    && matches!(ops.get(k + 1), Some(Op::AddMulK { dst: d, a: b, .. } | Op::SubMulK { dst: d, a: b, .. }) if *d == dst && *b != dst) =>
            {
                let start = t.terms.len() as u32;
                while let Some(&op) = ops.get(k) {
                    match op {
                        // A term reading the accumulator itself ends the run (the loop keeps
                        // the running sum in a local).
                        Op::AddMulK { dst: d, a, k: c } if d == dst && a != dst => t.terms.push((c, a)),
                        Op::SubMulK { dst: d, a, k: c } if d == dst && a != dst => t.terms.push((-c, a)),
                        _ => break,
                    }
                    k += 1;
                }
                out.push(Op::Axpy {
                    dst,
                    start,
                    len: t.terms.len() as u32 - start,
                });
            }
            op => {
                out.push(op);
                k += 1;
            }
        }
    }
    (out, t)
}

/// Joins `d = k·a` with the accumulations into d that follow (`d ± k·b`, an [`Op::Axpy`]
/// on d) into one [`Op::Combination`]; the terms never read d (the loop keeps the running
/// sum in a local), the first may.
fn combinations(ops: Vec<Op>, t: &mut Runs) -> Vec<Op> {
    let mut out = Vec::with_capacity(ops.len());
    let mut k = 0;
    while k < ops.len() {
        let Op::MulK { dst, a, k: c } = ops[k] else {
            out.push(ops[k]);
            k += 1;
            continue;
        };
        let start = t.terms.len();
        t.terms.push((c, a));
        k += 1;
        while let Some(&op) = ops.get(k) {
            match op {
                Op::AddMulK { dst: d, a, k: c } if d == dst && a != dst => t.terms.push((c, a)),
                Op::SubMulK { dst: d, a, k: c } if d == dst && a != dst => t.terms.push((-c, a)),
                Op::Axpy { dst: d, start: s, len } if d == dst => {
                    for i in s..s + len {
                        t.terms.push(t.terms[i as usize]);
                    }
                }
                _ => break,
            }
            k += 1;
        }
        let len = t.terms.len() - start;
        if len == 1 {
            t.terms.pop();
            out.push(Op::MulK { dst, a, k: c });
        } else {
            out.push(Op::Combination {
                dst,
                start: start as u32,
                len: len as u32,
            });
        }
    }
    out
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
    let first = pairwise(&ops, |_, x, y| pair(x, y));
    let read_after_next = read_after_next(&first, &Runs::default(), registers, outputs);
    pairwise(&first, |k, x, y| {
        let s = x.dst();
        let fused = match (x, y) {
            (Op::Mul3 { a, b, .. }, Op::Add { dst, src }) if src == s && dst != s => Some(Op::AddMul { dst, a, b }),
            (Op::Mul3 { a, b, .. }, Op::Sub { dst, src }) if src == s && dst != s => Some(Op::SubMul { dst, a, b }),
            (Op::MulK { a, k, .. }, Op::Add { dst, src }) if src == s && dst != s => Some(Op::AddMulK { dst, a, k }),
            (Op::MulK { a, k, .. }, Op::Sub { dst, src }) if src == s && dst != s => Some(Op::SubMulK { dst, a, k }),
            _ => None,
        };
        fused.filter(|_| !read_after_next[k])
    })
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
    runs: Runs,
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
                    let src = if emitted_value(mag) == 1.0 {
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
        // The factors' registers first (nested sums into scratch), then the chain: the same
        // multiplications in the same order, with the chain's ops adjacent so that they fuse.
        let mut next = scratch;
        let mut srcs = Vec::with_capacity(factors.len());
        for (f, _) in factors {
            // A power other than 1 always has a leaf base; other factors appear once.
            let src = self.operand(f, next);
            if src == next as u32 {
                next += 1;
                self.high = self.high.max(next);
            }
            srcs.push(src);
        }
        let mut started = false;
        if let Some(m) = scale {
            self.ops.push(Op::Const { dst, value: m });
            started = true;
        }
        let mut den: Vec<u32> = Vec::new();
        for ((_, p), &src) in factors.iter().zip(&srcs) {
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
        let (ops, mut runs) = runs(fuse(b.ops, registers, &outputs));
        let ops = rename(ops, &runs, registers, &outputs);
        let ops = combinations(ops, &mut runs);
        let ops = sums_of_products(ops, &mut runs, registers, &outputs);
        Tape {
            ops,
            runs,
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
                // libm's, as the generated code's `math` (the same bits).
                Op::Sin { dst, src } => head[dst as usize] = libm::sincos(head[src as usize]).0,
                Op::Cos { dst, src } => head[dst as usize] = libm::sincos(head[src as usize]).1,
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
                // The three product loops stay written out: a shared helper measured 25 %
                // slower on C and c_ijk (bench --robot ur5), in this loop every cycle counts.
                Op::Product { dst, start, len } => {
                    let f = &self.runs.factors[start as usize..(start + len) as usize];
                    let mut acc = head[f[0] as usize];
                    for &r in &f[1..] {
                        acc *= head[r as usize];
                    }
                    head[dst as usize] = acc;
                }
                Op::ScaledProduct { dst, start, len, k } => {
                    let f = &self.runs.factors[start as usize..(start + len) as usize];
                    let mut acc = k * head[f[0] as usize];
                    for &r in &f[1..] {
                        acc *= head[r as usize];
                    }
                    head[dst as usize] = acc;
                }
                Op::SumOfProducts { dst, start, len } => {
                    let mut acc = head[dst as usize];
                    for &(k, first, count) in &self.runs.products[start as usize..(start + len) as usize] {
                        let f = &self.runs.factors[first as usize..(first + count) as usize];
                        let mut t = k * head[f[0] as usize];
                        for &r in &f[1..] {
                            t *= head[r as usize];
                        }
                        acc += t;
                    }
                    head[dst as usize] = acc;
                }
                Op::Axpy { dst, start, len } => {
                    let mut acc = head[dst as usize];
                    for &(k, a) in &self.runs.terms[start as usize..(start + len) as usize] {
                        acc += k * head[a as usize];
                    }
                    head[dst as usize] = acc;
                }
                Op::Combination { dst, start, len } => {
                    let terms = &self.runs.terms[start as usize..(start + len) as usize];
                    let mut acc = terms[0].0 * head[terms[0].1 as usize];
                    for &(k, a) in &terms[1..] {
                        acc += k * head[a as usize];
                    }
                    head[dst as usize] = acc;
                }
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
