//! The symbolic expression engine: a hash-consed DAG of canonical sums and products.
//!
//! Every node is stored once ([`Pool::intern`]), so equal subexpressions share one id
//! and children always have smaller ids than their parents (ids are a topological order).
//! Canonical forms:
//! - `Sum`: `constant + Σ coef·term`, terms sorted by id, no constant terms and no `Sum`
//!   terms of up to [`Pool::flatten_limit`] terms (by default none at all);
//!   like terms combined, coefficients that cancel to round-off (≤ 1e-14 of the parts) dropped;
//!   `sin²(q) = 1 − cos²(q)` applied, so no term holds sin to a power above one.
//! - `Prod`: `Π factorᵖ`, factors sorted by id, no constant factors and no `Prod` factors of
//!   up to [`Pool::flatten_limit`] factors, coefficient 1 (a scaled product is a one-term `Sum`).
//! - Products of small sums are expanded (at most [`Pool::expand_limit`] terms), so small
//!   robots get polynomial normal forms in sin/cos; large ones keep shared factors.

use std::collections::HashMap;

/// Index of a node in its [`Pool`].
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Id(pub u32);

/// A variable: a joint coordinate's time derivative of some order, or a constant parameter.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub enum Symbol {
    /// `q_joint` differentiated `order` times (0: position, 1: velocity, …).
    Joint { joint: u16, order: u8 },
    /// A named parameter, constant in time (see [`Pool::param`]).
    Param(u32),
    /// A mimic joint's angle `a · q_master + b` ([`Pool::angle`]); only inside sin and cos.
    Angle(u32),
}

/// The affine angle behind a [`Symbol::Angle`]: `multiplier · q_master + offset`.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Angle {
    pub master: usize,
    pub multiplier: f64,
    pub offset: f64,
}

impl Symbol {
    pub fn q(joint: usize, order: u8) -> Self {
        Symbol::Joint {
            joint: joint as u16,
            order,
        }
    }
}

#[derive(Clone, PartialEq, Eq, Hash, Debug)]
pub enum Node {
    /// An `f64`, by bits (−0 stored as +0).
    Const(u64),
    Var(Symbol),
    Sin(Symbol),
    Cos(Symbol),
    Sum {
        terms: Box<[(Id, u64)]>,
        constant: u64,
    },
    Prod(Box<[(Id, i32)]>),
}

fn bits(x: f64) -> u64 {
    if x == 0.0 { 0 } else { x.to_bits() }
}

fn val(b: u64) -> f64 {
    f64::from_bits(b)
}

/// Relative size below which a combined coefficient is round-off of a cancellation.
const CANCEL: f64 = 1e-14;

/// The expression store. Build expressions only through its methods.
#[derive(Debug, Clone)]
pub struct Pool {
    nodes: Vec<Node>,
    index: HashMap<Node, Id>,
    params: Vec<String>,
    angles: Vec<Angle>,
    diff_memo: HashMap<(Id, Symbol), Id>,
    dt_memo: HashMap<Id, Id>,
    /// Largest term count a product of sums is expanded into.
    pub expand_limit: usize,
    /// Largest inner sum (or product) merged into an outer sum (or product). Above it the
    /// inner one stays one term (factor): the recursions' intermediates then stay shared (a
    /// DAG of the recursion) instead of being re-expanded into every user.
    pub flatten_limit: usize,
    /// Most entries (nodes plus their terms and factors) the pool may hold: a memory guard.
    /// Past it [`Pool::intern`] stores nothing more, returns zero and sets [`Pool::exceeded`];
    /// results are then garbage and must be refused by the caller.
    pub budget: usize,
    entries: usize,
    exceeded: bool,
    /// A constant or coefficient overflowed to ±∞ or NaN while folding.
    non_finite: bool,
}

impl Default for Pool {
    fn default() -> Self {
        Self::new()
    }
}

impl Pool {
    pub fn new() -> Self {
        let mut p = Pool {
            nodes: Vec::new(),
            index: HashMap::new(),
            params: Vec::new(),
            angles: Vec::new(),
            diff_memo: HashMap::new(),
            dt_memo: HashMap::new(),
            expand_limit: 64,
            flatten_limit: usize::MAX,
            budget: usize::MAX,
            entries: 0,
            exceeded: false,
            non_finite: false,
        };
        p.intern(Node::Const(bits(0.0)));
        p.intern(Node::Const(bits(1.0)));
        p
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    pub fn node(&self, id: Id) -> &Node {
        &self.nodes[id.0 as usize]
    }

    pub fn param_name(&self, index: u32) -> &str {
        &self.params[index as usize]
    }

    /// Whether the [`Pool::budget`] was exceeded (every result since is void).
    pub fn exceeded(&self) -> bool {
        self.exceeded
    }

    /// Whether a folded constant overflowed (a result holds ±∞ or NaN).
    pub fn non_finite(&self) -> bool {
        self.non_finite
    }

    /// Stores a node once; returns the id of the existing copy if there is one.
    pub fn intern(&mut self, node: Node) -> Id {
        if let Some(&id) = self.index.get(&node) {
            return id;
        }
        let (size, finite) = match &node {
            Node::Const(b) => (1, val(*b).is_finite()),
            Node::Sum { terms, constant } => (
                1 + terms.len(),
                val(*constant).is_finite() && terms.iter().all(|t| val(t.1).is_finite()),
            ),
            Node::Prod(f) => (1 + f.len(), true),
            Node::Var(_) | Node::Sin(_) | Node::Cos(_) => (1, true),
        };
        if self.exceeded || self.entries + size > self.budget || self.nodes.len() >= u32::MAX as usize {
            self.exceeded = true;
            return Id(0);
        }
        self.non_finite |= !finite;
        self.entries += size;
        let id = Id(self.nodes.len() as u32);
        self.nodes.push(node.clone());
        self.index.insert(node, id);
        id
    }

    pub fn zero(&self) -> Id {
        Id(0)
    }

    pub fn one(&self) -> Id {
        Id(1)
    }

    pub fn constant(&mut self, x: f64) -> Id {
        self.intern(Node::Const(bits(x)))
    }

    pub fn as_const(&self, id: Id) -> Option<f64> {
        match self.node(id) {
            Node::Const(b) => Some(val(*b)),
            _ => None,
        }
    }

    pub fn is_zero(&self, id: Id) -> bool {
        id == self.zero()
    }

    pub fn var(&mut self, s: Symbol) -> Id {
        self.intern(Node::Var(s))
    }

    /// `q_joint⁽ᵒʳᵈᵉʳ⁾`.
    pub fn q(&mut self, joint: usize, order: u8) -> Id {
        self.var(Symbol::q(joint, order))
    }

    /// A named constant parameter (same name, same symbol).
    pub fn param(&mut self, name: &str) -> Id {
        let k = match self.params.iter().position(|p| p == name) {
            Some(k) => k,
            None => {
                self.params.push(name.to_string());
                self.params.len() - 1
            }
        };
        self.var(Symbol::Param(k as u32))
    }

    /// The symbol of the angle `multiplier · q_master + offset` (same angle, same symbol).
    pub fn angle(&mut self, master: usize, multiplier: f64, offset: f64) -> Symbol {
        let a = Angle {
            master,
            multiplier,
            offset,
        };
        let k = match self.angles.iter().position(|x| {
            x.master == master
                && x.multiplier.to_bits() == multiplier.to_bits()
                && x.offset.to_bits() == offset.to_bits()
        }) {
            Some(k) => k,
            None => {
                self.angles.push(a);
                self.angles.len() - 1
            }
        };
        Symbol::Angle(k as u32)
    }

    /// The angle behind [`Symbol::Angle`]`(k)`.
    pub fn angle_of(&self, k: u32) -> Angle {
        self.angles[k as usize]
    }

    pub fn sin(&mut self, s: Symbol) -> Id {
        self.intern(Node::Sin(s))
    }

    pub fn cos(&mut self, s: Symbol) -> Id {
        self.intern(Node::Cos(s))
    }

    pub fn add(&mut self, a: Id, b: Id) -> Id {
        self.sum_of(vec![(a, 1.0), (b, 1.0)], 0.0)
    }

    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        self.sum_of(vec![(a, 1.0), (b, -1.0)], 0.0)
    }

    pub fn neg(&mut self, a: Id) -> Id {
        self.scale(a, -1.0)
    }

    pub fn scale(&mut self, a: Id, k: f64) -> Id {
        if k == 1.0 {
            return a;
        }
        self.sum_of(vec![(a, k)], 0.0)
    }

    /// Σ of many expressions.
    pub fn sum(&mut self, items: impl IntoIterator<Item = Id>) -> Id {
        let terms: Vec<(Id, f64)> = items.into_iter().map(|i| (i, 1.0)).collect();
        self.sum_of(terms, 0.0)
    }

    /// A linear combination `constant + Σ k·t` in canonical form.
    pub fn sum_of(&mut self, terms: Vec<(Id, f64)>, constant: f64) -> Id {
        // (term, coefficient, largest magnitude that went into it)
        let mut flat: Vec<(Id, f64, f64)> = Vec::with_capacity(terms.len());
        let mut c = constant;
        let mut c_mag = constant.abs();
        for (t, k) in terms {
            if k == 0.0 {
                continue;
            }
            match self.node(t) {
                Node::Const(b) => {
                    c += k * val(*b);
                    c_mag = c_mag.max((k * val(*b)).abs());
                }
                Node::Sum {
                    terms: inner,
                    constant: ic,
                } if inner.len() <= self.flatten_limit => {
                    let ic = val(*ic);
                    c += k * ic;
                    c_mag = c_mag.max((k * ic).abs());
                    flat.extend(inner.iter().map(|&(it, ik)| (it, k * val(ik), (k * val(ik)).abs())));
                }
                _ => flat.push((t, k, k.abs())),
            }
        }
        loop {
            flat.sort_by_key(|e| e.0);
            let mut merged: Vec<(Id, f64, f64)> = Vec::with_capacity(flat.len());
            for (t, k, m) in flat.drain(..) {
                match merged.last_mut() {
                    Some(last) if last.0 == t => {
                        last.1 += k;
                        last.2 = last.2.max(m);
                    }
                    _ => merged.push((t, k, m)),
                }
            }
            merged.retain(|&(_, k, m)| k.abs() > CANCEL * m);
            // sin² → 1 − cos², one occurrence at a time, until no term has one.
            let Some(pos) = merged.iter().position(|&(t, _, _)| self.sin_square_in(t).is_some()) else {
                flat = merged;
                break;
            };
            let (t, k, m) = merged.swap_remove(pos);
            let (s, rest) = self.sin_square_in(t).expect("found above");
            let rest_id = self.prod_of(rest, 1.0);
            let cos_sq = self.cos(s);
            let with_cos = self.prod_of(vec![(rest_id, 1), (cos_sq, 2)], 1.0);
            // Re-flatten: rest may be a constant or a sum.
            let re = self.sum_of(vec![(rest_id, k), (with_cos, -k)], 0.0);
            match self.node(re).clone() {
                Node::Const(b) => {
                    c += val(b);
                    c_mag = c_mag.max(m);
                }
                Node::Sum { terms, constant } => {
                    c += val(constant);
                    c_mag = c_mag.max(m);
                    merged.extend(terms.iter().map(|&(it, ik)| (it, val(ik), m)));
                }
                _ => merged.push((re, 1.0, m)),
            }
            flat = merged;
        }
        if c.abs() <= CANCEL * c_mag {
            c = 0.0;
        }
        match flat.as_slice() {
            [] => self.constant(c),
            [(t, k, _)] if *k == 1.0 && c == 0.0 => *t,
            _ => {
                let terms: Box<[(Id, u64)]> = flat.iter().map(|&(t, k, _)| (t, bits(k))).collect();
                self.intern(Node::Sum {
                    terms,
                    constant: bits(c),
                })
            }
        }
    }

    /// If `t` is a product holding sin(s)ᵖ with p ≥ 2: (s, the factors with p − 2).
    fn sin_square_in(&self, t: Id) -> Option<(Symbol, Vec<(Id, i32)>)> {
        let Node::Prod(f) = self.node(t) else { return None };
        let k = f
            .iter()
            .position(|&(id, p)| p >= 2 && matches!(self.node(id), Node::Sin(_)))?;
        let Node::Sin(s) = *self.node(f[k].0) else { return None };
        let mut rest: Vec<(Id, i32)> = f.to_vec();
        rest[k].1 -= 2;
        Some((s, rest))
    }

    /// A product `coef · Π fᵖ` in canonical form, without expanding sums.
    pub fn prod_of(&mut self, factors: Vec<(Id, i32)>, coef: f64) -> Id {
        let mut flat: Vec<(Id, i32)> = Vec::with_capacity(factors.len());
        let mut coef = coef;
        let mut work = factors;
        while let Some((f, p)) = work.pop() {
            if p == 0 {
                continue;
            }
            match self.node(f) {
                Node::Const(b) => coef *= val(*b).powi(p),
                Node::Prod(inner) if inner.len() <= self.flatten_limit => {
                    work.extend(inner.iter().map(|&(i, ip)| (i, ip * p)))
                }
                Node::Sum { terms, constant } if terms.len() == 1 && *constant == 0 => {
                    coef *= val(terms[0].1).powi(p);
                    work.push((terms[0].0, p));
                }
                _ => flat.push((f, p)),
            }
        }
        if coef == 0.0 {
            return self.zero();
        }
        flat.sort_by_key(|e| e.0);
        let mut merged: Vec<(Id, i32)> = Vec::with_capacity(flat.len());
        for (f, p) in flat {
            match merged.last_mut() {
                Some(last) if last.0 == f => last.1 += p,
                _ => merged.push((f, p)),
            }
        }
        merged.retain(|&(_, p)| p != 0);
        let base = match merged.as_slice() {
            [] => return self.constant(coef),
            [(f, 1)] => *f,
            _ => self.intern(Node::Prod(merged.into_boxed_slice())),
        };
        self.scale(base, coef)
    }

    /// `(constant, terms)` of an expression seen as a sum.
    fn as_terms(&self, a: Id) -> (f64, Vec<(Id, f64)>) {
        match self.node(a) {
            Node::Const(b) => (val(*b), Vec::new()),
            Node::Sum { terms, constant } => (val(*constant), terms.iter().map(|&(t, k)| (t, val(k))).collect()),
            _ => (0.0, vec![(a, 1.0)]),
        }
    }

    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        if let Some(ka) = self.as_const(a) {
            return self.scale(b, ka);
        }
        if let Some(kb) = self.as_const(b) {
            return self.scale(a, kb);
        }
        let (ca, ta) = self.as_terms(a);
        let (cb, tb) = self.as_terms(b);
        let na = ta.len() + usize::from(ca != 0.0);
        let nb = tb.len() + usize::from(cb != 0.0);
        if (na > 1 || nb > 1) && na * nb <= self.expand_limit {
            let one = self.one();
            let mut ta = ta;
            let mut tb = tb;
            if ca != 0.0 {
                ta.push((one, ca));
            }
            if cb != 0.0 {
                tb.push((one, cb));
            }
            let mut out = Vec::with_capacity(na * nb);
            for &(x, kx) in &ta {
                for &(y, ky) in &tb {
                    let m = self.prod_of(vec![(x, 1), (y, 1)], 1.0);
                    out.push((m, kx * ky));
                }
            }
            return self.sum_of(out, 0.0);
        }
        self.prod_of(vec![(a, 1), (b, 1)], 1.0)
    }

    /// Σ aᵢ bᵢ.
    pub fn dot(&mut self, a: &[Id], b: &[Id]) -> Id {
        let prods: Vec<Id> = a.iter().zip(b).map(|(&x, &y)| self.mul(x, y)).collect();
        self.sum(prods)
    }

    /// ∂e/∂s. Revolute coordinates enter through sin/cos atoms, prismatic ones as variables.
    pub fn diff(&mut self, e: Id, s: Symbol) -> Id {
        if let Some(&d) = self.diff_memo.get(&(e, s)) {
            return d;
        }
        let d = match self.node(e).clone() {
            Node::Const(_) => self.zero(),
            Node::Var(v) => {
                if v == s {
                    self.one()
                } else {
                    self.zero()
                }
            }
            Node::Sin(v) if v == s => self.cos(v),
            Node::Cos(v) if v == s => {
                let sn = self.sin(v);
                self.neg(sn)
            }
            // d sin(a q_m + b)/dq_m = a cos(a q_m + b).
            Node::Sin(Symbol::Angle(k)) if self.angle_master(k) == s => {
                let c = self.cos(Symbol::Angle(k));
                self.scale(c, self.angle_of(k).multiplier)
            }
            Node::Cos(Symbol::Angle(k)) if self.angle_master(k) == s => {
                let sn = self.sin(Symbol::Angle(k));
                self.scale(sn, -self.angle_of(k).multiplier)
            }
            Node::Sin(_) | Node::Cos(_) => self.zero(),
            Node::Sum { terms, .. } => {
                let parts: Vec<(Id, f64)> = terms.iter().map(|&(t, k)| (self.diff(t, s), val(k))).collect();
                self.sum_of(parts, 0.0)
            }
            Node::Prod(f) => self.product_rule(&f, |p, x| p.diff(x, s)),
        };
        self.diff_memo.insert((e, s), d);
        d
    }

    /// d/dt e = Σ_k ∂e/∂x_k · ẋ_k, with ẋ of `q⁽ʳ⁾` = `q⁽ʳ⁺¹⁾` and parameters constant.
    pub fn time_derivative(&mut self, e: Id) -> Id {
        // The derivative along q⁽ʳ⁾ → q⁽ʳ⁺¹⁾, memoized across calls.
        let seed = |s: Symbol| match s {
            Symbol::Joint { joint, order } => Some(Symbol::Joint {
                joint,
                order: order + 1,
            }),
            Symbol::Param(_) | Symbol::Angle(_) => None,
        };
        let mut memo = std::mem::take(&mut self.dt_memo);
        let d = self.derivative_along(e, &seed, &mut memo);
        self.dt_memo = memo;
        d
    }

    /// The derivative of `e` along a direction: Σ_s ∂e/∂s · seed(s) over the symbols
    /// `seed` maps (to the symbol of their direction; the others held). `memo` caches it for
    /// one seed across calls.
    pub fn derivative_along(
        &mut self,
        e: Id,
        seed: &dyn Fn(Symbol) -> Option<Symbol>,
        memo: &mut HashMap<Id, Id>,
    ) -> Id {
        if let Some(&d) = memo.get(&e) {
            return d;
        }
        let d = match self.node(e).clone() {
            Node::Const(_) => self.zero(),
            Node::Var(s) => match seed(s) {
                Some(t) => self.var(t),
                None => self.zero(),
            },
            Node::Sin(s) => match self.seed_rate(s, seed) {
                Some((t, a)) => {
                    let (c, rate) = (self.cos(s), self.var(t));
                    let m = self.mul(c, rate);
                    self.scale(m, a)
                }
                None => self.zero(),
            },
            Node::Cos(s) => match self.seed_rate(s, seed) {
                Some((t, a)) => {
                    let (sn, rate) = (self.sin(s), self.var(t));
                    let m = self.mul(sn, rate);
                    self.scale(m, -a)
                }
                None => self.zero(),
            },
            Node::Sum { terms, .. } => {
                let parts: Vec<(Id, f64)> = terms
                    .iter()
                    .map(|&(t, k)| (self.derivative_along(t, seed, memo), val(k)))
                    .collect();
                self.sum_of(parts, 0.0)
            }
            Node::Prod(f) => self.product_rule(&f, |p, x| p.derivative_along(x, seed, memo)),
        };
        memo.insert(e, d);
        d
    }

    /// The symbol `q_master`'s order-0 coordinate of an angle.
    fn angle_master(&self, k: u32) -> Symbol {
        Symbol::q(self.angle_of(k).master, 0)
    }

    /// The direction of the argument of sin/cos of `s` under `seed` and its factor: `s`'s own
    /// (factor 1), or for an angle `a q_m + b` the direction of `q_m` (factor `a`).
    fn seed_rate(&self, s: Symbol, seed: &dyn Fn(Symbol) -> Option<Symbol>) -> Option<(Symbol, f64)> {
        match s {
            Symbol::Angle(k) => seed(self.angle_master(k)).map(|t| (t, self.angle_of(k).multiplier)),
            _ => seed(s).map(|t| (t, 1.0)),
        }
    }

    /// Σᵢ pᵢ fᵢ^(pᵢ−1) fᵢ' Π_{j≠i} f_jᵖʲ.
    fn product_rule(&mut self, f: &[(Id, i32)], mut d: impl FnMut(&mut Self, Id) -> Id) -> Id {
        let mut parts = Vec::new();
        for (i, &(fi, p)) in f.iter().enumerate() {
            let dfi = d(self, fi);
            if self.is_zero(dfi) {
                continue;
            }
            let mut rest: Vec<(Id, i32)> = f.to_vec();
            rest[i].1 -= 1;
            // Factored, not expanded: expansion here multiplies the size of high derivatives.
            rest.push((dfi, 1));
            parts.push(self.prod_of(rest, p as f64));
        }
        self.sum(parts)
    }

    /// Ids reachable from `roots`, in increasing (topological) order.
    pub fn reachable(&self, roots: &[Id]) -> Vec<Id> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack: Vec<Id> = roots.to_vec();
        while let Some(id) = stack.pop() {
            if std::mem::replace(&mut seen[id.0 as usize], true) {
                continue;
            }
            match self.node(id) {
                Node::Sum { terms, .. } => stack.extend(terms.iter().map(|t| t.0)),
                Node::Prod(f) => stack.extend(f.iter().map(|t| t.0)),
                _ => {}
            }
        }
        (0..self.nodes.len())
            .filter(|&k| seen[k])
            .map(|k| Id(k as u32))
            .collect()
    }

    /// The interpreter: values of `roots` with every variable from `env`.
    pub fn eval(&self, roots: &[Id], env: &dyn Fn(Symbol) -> f64) -> Vec<f64> {
        let order = self.reachable(roots);
        let mut v = vec![f64::NAN; self.nodes.len()];
        for id in order {
            let x = match self.node(id) {
                Node::Const(b) => val(*b),
                Node::Var(s) => env(*s),
                Node::Sin(s) => self.argument(*s, env).sin(),
                Node::Cos(s) => self.argument(*s, env).cos(),
                Node::Sum { terms, constant } => terms
                    .iter()
                    .fold(val(*constant), |acc, &(t, k)| acc + val(k) * v[t.0 as usize]),
                Node::Prod(f) => f.iter().fold(1.0, |acc, &(t, p)| acc * v[t.0 as usize].powi(p)),
            };
            v[id.0 as usize] = x;
        }
        roots.iter().map(|r| v[r.0 as usize]).collect()
    }

    /// The value of sin/cos's argument `s`: its own, or an angle's `a q_m + b`.
    fn argument(&self, s: Symbol, env: &dyn Fn(Symbol) -> f64) -> f64 {
        match s {
            Symbol::Angle(k) => {
                let a = self.angle_of(k);
                a.multiplier * env(Symbol::q(a.master, 0)) + a.offset
            }
            _ => env(s),
        }
    }

    /// Number of distinct nodes reachable from `roots` (a size measure).
    pub fn dag_size(&self, roots: &[Id]) -> usize {
        self.reachable(roots).len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(q: &[f64]) -> impl Fn(Symbol) -> f64 + '_ {
        move |s| match s {
            Symbol::Joint { joint, order } => q[joint as usize] + order as f64,
            Symbol::Param(_) => 0.5,
            Symbol::Angle(_) => f64::NAN,
        }
    }

    #[test]
    fn identities_simplify() {
        let mut p = Pool::new();
        let x = p.q(0, 0);
        let zero = p.zero();
        let one = p.one();
        assert_eq!(p.mul(x, zero), zero);
        assert_eq!(p.mul(x, one), x);
        assert_eq!(p.add(x, zero), x);
        let two_x = p.scale(x, 2.0);
        let three_x = p.add(two_x, x);
        assert_eq!(
            p.node(three_x),
            &Node::Sum {
                terms: vec![(x, bits(3.0))].into(),
                constant: 0
            }
        );
        assert_eq!(p.sub(three_x, three_x), zero);
        let s = p.sin(Symbol::q(1, 0));
        let c = p.cos(Symbol::q(1, 0));
        let ss = p.mul(s, s);
        let cc = p.mul(c, c);
        let k = p.constant(2.5);
        let a = p.mul(k, ss);
        let b = p.mul(k, cc);
        let sum = p.add(a, b);
        assert_eq!(p.as_const(sum), Some(2.5), "2.5 sin² + 2.5 cos² = 2.5");
        // Hash-consing: building the same expression twice gives one id.
        let again = p.mul(x, s);
        let again2 = p.mul(s, x);
        assert_eq!(again, again2);
    }

    #[test]
    fn expansion_reaches_trig_normal_form() {
        // (l1 c1 + l2 c12)² + (l1 s1 + l2 s12)² = l1² + l2² + 2 l1 l2 c2, with c12, s12 expanded.
        let mut p = Pool::new();
        let (s1, c1) = (p.sin(Symbol::q(0, 0)), p.cos(Symbol::q(0, 0)));
        let (s2, c2) = (p.sin(Symbol::q(1, 0)), p.cos(Symbol::q(1, 0)));
        let c1c2 = p.mul(c1, c2);
        let s1s2 = p.mul(s1, s2);
        let c12 = p.sub(c1c2, s1s2);
        let s1c2 = p.mul(s1, c2);
        let c1s2 = p.mul(c1, s2);
        let s12 = p.add(s1c2, c1s2);
        let (l1, l2) = (0.4, 0.3);
        let l1c1 = p.scale(c1, l1);
        let l2c12 = p.scale(c12, l2);
        let x = p.add(l1c1, l2c12);
        let l1s1 = p.scale(s1, l1);
        let l2s12 = p.scale(s12, l2);
        let y = p.add(l1s1, l2s12);
        let xx = p.mul(x, x);
        let yy = p.mul(y, y);
        let r2 = p.add(xx, yy);
        let expected_c2 = p.scale(c2, 2.0 * l1 * l2);
        let expected = p.sum_of(vec![(expected_c2, 1.0)], l1 * l1 + l2 * l2);
        let diff = p.sub(r2, expected);
        assert_eq!(p.as_const(diff), Some(0.0), "{:?}", p.node(r2));
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let mut p = Pool::new();
        let s0 = p.sin(Symbol::q(0, 0));
        let c1 = p.cos(Symbol::q(1, 0));
        let x2 = p.q(2, 0);
        let a = p.mul(s0, c1);
        let b = p.mul(a, x2);
        let b2 = p.mul(b, b);
        let e = p.add(b2, c1);
        let q = [0.3, -1.1, 0.7];
        for j in 0..3 {
            let d = p.diff(e, Symbol::q(j, 0));
            let h = 1e-6;
            let mut qp = q;
            qp[j] += h;
            let mut qm = q;
            qm[j] -= h;
            let fd = (p.eval(&[e], &env(&qp))[0] - p.eval(&[e], &env(&qm))[0]) / (2.0 * h);
            let an = p.eval(&[d], &env(&q))[0];
            assert!((fd - an).abs() < 1e-8 * (1.0 + an.abs()), "joint {j}: {fd} vs {an}");
        }
    }

    #[test]
    fn time_derivative_is_chain_rule_over_all_orders() {
        let mut p = Pool::new();
        let s0 = p.sin(Symbol::q(0, 0));
        let v1 = p.q(1, 1);
        let e = p.mul(s0, v1); // sin(q0) q̇1
        let d = p.time_derivative(e); // cos(q0) q̇0 q̇1 + sin(q0) q̈1
        let q = [0.4, 0.2];
        let got = p.eval(&[d], &env(&q))[0];
        // env: q0 = 0.4, q̇0 = 1.4, q̇1 = 1.2, q̈1 = 2.2
        let want = 0.4f64.cos() * 1.4 * 1.2 + 0.4f64.sin() * 2.2;
        assert!((got - want).abs() < 1e-14, "{got} vs {want}");
    }
}
