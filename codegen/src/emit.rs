//! Emission of lowered programs as allocation-free, panic-free Rust functions.
//!
//! Arguments are fixed-size arrays, destructured (no indexing); results are array
//! literals. A body longer than [`EmitOptions::max_statements`] is split into parts
//! that pass values through a fixed-size scratch array, so rustc stays fast and
//! debug builds keep small stack frames; a part binds each value of an earlier part once,
//! under its own name (`let t12 = w[3];`), which also keeps rustc's MIR small.

use crate::lower::{Expr, Leaf, Program};
use proc_macro2::{Ident, Span, TokenStream};
use quote::{format_ident, quote};
use std::collections::HashMap;

pub use crate::dynamics::ARG_NAMES;

/// Where emitted code finds its support items.
#[derive(Debug, Clone)]
pub struct EmitOptions {
    /// Path of the crate that defines the traits and `math` (for example `crate` or `::flexjoint_generated`).
    pub support: TokenStream,
    /// Largest number of statements in one function before it is split.
    pub max_statements: usize,
}

impl Default for EmitOptions {
    fn default() -> Self {
        EmitOptions {
            support: quote!(::flexjoint_generated),
            max_statements: 400,
        }
    }
}

/// Output layout of a function.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    Scalar,
    Vector(usize),
    Matrix(usize, usize),
    Tensor3(usize),
    /// An n×n matrix and an n-vector, returned as a pair (M and n together).
    MatrixAndVector(usize),
}

impl Shape {
    pub fn len(self) -> usize {
        match self {
            Shape::Scalar => 1,
            Shape::Vector(n) => n,
            Shape::Matrix(r, c) => r * c,
            Shape::Tensor3(n) => n * n * n,
            Shape::MatrixAndVector(n) => n * n + n,
        }
    }

    pub fn is_empty(self) -> bool {
        self.len() == 0
    }

    pub fn ty(self) -> TokenStream {
        match self {
            Shape::Scalar => quote!(f64),
            Shape::Vector(n) => {
                let n = int(n);
                quote!([f64; #n])
            }
            Shape::Matrix(r, c) => {
                let (r, c) = (int(r), int(c));
                quote!([[f64; #c]; #r])
            }
            Shape::Tensor3(n) => {
                let n = int(n);
                quote!([[[f64; #n]; #n]; #n])
            }
            Shape::MatrixAndVector(n) => {
                let n = int(n);
                quote!(([[f64; #n]; #n], [f64; #n]))
            }
        }
    }

    fn literal(self, items: &[TokenStream]) -> TokenStream {
        match self {
            Shape::Scalar => items[0].clone(),
            Shape::Vector(_) => quote!([#(#items),*]),
            Shape::Matrix(_, c) => {
                let rows = items.chunks(c).map(|r| quote!([#(#r),*]));
                quote!([#(#rows),*])
            }
            Shape::Tensor3(n) => {
                let planes = items.chunks(n * n).map(|p| {
                    let rows = p.chunks(n).map(|r| quote!([#(#r),*]));
                    quote!([#(#rows),*])
                });
                quote!([#(#planes),*])
            }
            Shape::MatrixAndVector(n) => {
                let (m, v) = items.split_at(n * n);
                let rows = m.chunks(n).map(|r| quote!([#(#r),*]));
                quote!(([#(#rows),*], [#(#v),*]))
            }
        }
    }
}

/// A function argument: a joint-variable array of some order, or a named scalar.
#[derive(Debug, Clone)]
pub enum Arg {
    /// `&[f64; dof]` named `name` (`q`, `qd`, … or another vector such as `v`), read as the
    /// inputs of derivative order `order`.
    Joints { order: u8, dof: usize, name: &'static str },
    /// `&[f64; len]` named `name`, whose element `k` is parameter `params[k]` of the pool.
    Params { name: String, params: Vec<u32> },
}

/// One function to emit.
#[derive(Debug, Clone)]
pub struct FnSpec {
    pub name: String,
    pub doc: String,
    pub args: Vec<Arg>,
    pub shape: Shape,
    pub program: Program,
    /// A stage of a staged program ([`crate::lower::Staged`]): the last parameter is
    /// `carry: &mut [f64; len]`, each `Leaf::Param(k)` read is a `let` of slot k's name from
    /// `carry[k]`, and `stores` are written to it.
    pub carry: Option<Carry>,
}

/// The carry array of a stage function: its length, the values the stage writes, and the
/// name each slot's value is read under.
#[derive(Debug, Clone)]
pub struct Carry {
    pub len: usize,
    pub stores: Vec<(usize, Leaf)>,
    pub names: Vec<String>,
}

/// An unsuffixed integer literal (`2`, not `2usize`).
pub fn int(n: usize) -> proc_macro2::Literal {
    proc_macro2::Literal::usize_unsuffixed(n)
}

fn join_mul(items: &[TokenStream]) -> TokenStream {
    let mut out = TokenStream::new();
    for (k, t) in items.iter().enumerate() {
        if k > 0 {
            out.extend(quote!(*));
        }
        out.extend(t.clone());
    }
    out
}

pub fn float(x: f64) -> TokenStream {
    // The derivation refuses non-finite constants; should one get here, it stays valid Rust.
    if x.is_nan() {
        return quote!(f64::NAN);
    } else if x.is_infinite() {
        return if x > 0.0 {
            quote!(f64::INFINITY)
        } else {
            quote!(f64::NEG_INFINITY)
        };
    }
    let lit = syn::LitFloat::new(&crate::lower::shortest_decimal(x.abs()), Span::call_site());
    if x < 0.0 || (x == 0.0 && x.is_sign_negative()) {
        quote!(-#lit)
    } else {
        quote!(#lit)
    }
}

struct Ctx<'a> {
    spec: &'a FnSpec,
    support: &'a TokenStream,
    /// Where a temp is read from in the current function.
    temp_ref: &'a dyn Fn(usize) -> TokenStream,
    param_ident: HashMap<u32, Ident>,
    /// The function writes the carry's stores (not a part of a split function).
    writes_carry: bool,
}

impl Ctx<'_> {
    /// `q3`, `qd0`, `v1`: the destructured element `joint` of the argument of `order`.
    fn input_ident(&self, joint: usize, order: u8) -> Ident {
        let name = self
            .spec
            .args
            .iter()
            .find_map(|a| match a {
                Arg::Joints { order: o, name, .. } if *o == order => Some(*name),
                _ => None,
            })
            .unwrap_or(ARG_NAMES[usize::from(order).min(ARG_NAMES.len() - 1)]);
        format_ident!("{}{}", name, joint)
    }

    fn leaf(&self, l: &Leaf) -> TokenStream {
        match *l {
            Leaf::Const(x) => float(x),
            Leaf::Input { joint, order } => {
                let id = self.input_ident(joint, order);
                quote!(#id)
            }
            Leaf::Param(k) if let Some(c) = &self.spec.carry => {
                let id = format_ident!("{}", c.names[k as usize]);
                quote!(#id)
            }
            Leaf::Param(k) => {
                let id = &self.param_ident[&k];
                quote!(#id)
            }
            Leaf::Temp(k) => (self.temp_ref)(k),
        }
    }

    fn expr(&self, e: &Expr) -> TokenStream {
        let support = self.support;
        match e {
            Expr::Leaf(l) => self.leaf(l),
            Expr::Sin(l) => {
                let x = self.leaf(l);
                quote!(#support::math::sin(#x))
            }
            Expr::Cos(l) => {
                let x = self.leaf(l);
                quote!(#support::math::cos(#x))
            }
            Expr::Sum { terms, constant } => {
                let mut out = TokenStream::new();
                let mut first = true;
                if *constant != 0.0 {
                    out.extend(float(*constant));
                    first = false;
                }
                for (t, k) in terms {
                    let x = self.operand(t);
                    let mag = k.abs();
                    // A coefficient within round-off of 1 is emitted as 1: no `1.0 *`.
                    let body = if crate::lower::emitted_value(mag) == 1.0 {
                        x
                    } else {
                        let m = float(mag);
                        quote!(#m * #x)
                    };
                    out.extend(match (first, *k < 0.0) {
                        (true, false) => body,
                        (true, true) => quote!(-#body),
                        (false, false) => quote!(+ #body),
                        (false, true) => quote!(- #body),
                    });
                    first = false;
                }
                out
            }
            Expr::Prod(f) => {
                let mut num = Vec::new();
                let mut den = Vec::new();
                for (x, p) in f {
                    let t = self.factor(x);
                    let side = if *p > 0 { &mut num } else { &mut den };
                    for _ in 0..p.unsigned_abs() {
                        side.push(t.clone());
                    }
                }
                let num = if num.is_empty() { quote!(1.0) } else { join_mul(&num) };
                match den.len() {
                    0 => num,
                    1 => {
                        let d = &den[0];
                        quote!(#num / #d)
                    }
                    _ => {
                        let den = join_mul(&den);
                        quote!(#num / (#den))
                    }
                }
            }
        }
    }

    /// An expression used as an operand of `*`: parenthesised when it is a sum.
    fn operand(&self, e: &Expr) -> TokenStream {
        let t = self.expr(e);
        match e {
            Expr::Sum { .. } => quote!((#t)),
            _ => t,
        }
    }

    /// A factor of a product: parenthesised when it is a sum or itself a product, so that
    /// `a * (b * c)` keeps the association the run-time backend computes.
    fn factor(&self, e: &Expr) -> TokenStream {
        let t = self.expr(e);
        match e {
            Expr::Sum { .. } | Expr::Prod(_) => quote!((#t)),
            _ => t,
        }
    }

    /// The `let`s of statements `range`; `store(k)` names the scratch slot statement k is
    /// also written to. sin and cos of one argument, adjacent, become one `sin_cos` call.
    fn statements(
        &self,
        names: &[Ident],
        range: std::ops::Range<usize>,
        store: impl Fn(usize) -> Option<usize>,
    ) -> Vec<TokenStream> {
        let stmts = &self.spec.program.stmts;
        let support = self.support;
        let stored = |k: usize| {
            store(k).map(|s| {
                let (id, s) = (&names[k], int(s));
                quote!(w[#s] = #id;)
            })
        };
        let mut out = Vec::new();
        let mut k = range.start;
        while k < range.end {
            if let (Expr::Sin(a), Some(Expr::Cos(b))) = (&stmts[k].expr, stmts.get(k + 1).map(|s| &s.expr))
                && a == b
                && k + 1 < range.end
            {
                let (s, c, x) = (&names[k], &names[k + 1], self.leaf(a));
                let (ws, wc) = (stored(k), stored(k + 1));
                out.push(quote!(let (#s, #c) = #support::math::sin_cos(#x); #ws #wc));
                k += 2;
                continue;
            }
            let (id, e, w) = (&names[k], self.expr(&stmts[k].expr), stored(k));
            out.push(quote!(let #id = #e; #w));
            k += 1;
        }
        out
    }

    fn collect_leaves(e: &Expr, out: &mut Vec<Leaf>) {
        match e {
            Expr::Leaf(l) | Expr::Sin(l) | Expr::Cos(l) => out.push(*l),
            Expr::Sum { terms, .. } => terms.iter().for_each(|(t, _)| Self::collect_leaves(t, out)),
            Expr::Prod(f) => f.iter().for_each(|(t, _)| Self::collect_leaves(t, out)),
        }
    }

    /// Parameter list and the destructuring of the inputs that `leaves` read.
    /// With `all_named`, unused arguments keep their plain names (they are passed on).
    fn signature_and_prelude(&self, leaves: &[Leaf], all_named: bool) -> (Vec<TokenStream>, Vec<TokenStream>) {
        let mut params = Vec::new();
        let mut prelude = Vec::new();
        for arg in &self.spec.args {
            match arg {
                Arg::Joints { order, dof, name } => {
                    let used: Vec<bool> = (0..*dof)
                        .map(|j| {
                            leaves.iter().any(|l| {
                                *l == Leaf::Input {
                                    joint: j,
                                    order: *order,
                                }
                            })
                        })
                        .collect();
                    let any = used.iter().any(|u| *u);
                    let pname = if any || all_named {
                        format_ident!("{}", name)
                    } else {
                        format_ident!("_{}", name)
                    };
                    let dof = int(*dof);
                    params.push(quote!(#pname: &[f64; #dof]));
                    if any {
                        let pats = used.iter().enumerate().map(|(j, u)| {
                            if *u {
                                let id = self.input_ident(j, *order);
                                quote!(#id)
                            } else {
                                quote!(_)
                            }
                        });
                        prelude.push(quote!(let [#(#pats),*] = *#pname;));
                    }
                }
                Arg::Params { name, params: ps } => {
                    let used: Vec<bool> = ps.iter().map(|k| leaves.contains(&Leaf::Param(*k))).collect();
                    let any = used.iter().any(|u| *u);
                    let pname = if any || all_named {
                        format_ident!("{}", name)
                    } else {
                        format_ident!("_{}", name)
                    };
                    let len = int(ps.len());
                    params.push(quote!(#pname: &[f64; #len]));
                    if any {
                        let pats = ps.iter().zip(&used).map(|(k, u)| {
                            if *u {
                                let id = &self.param_ident[k];
                                quote!(#id)
                            } else {
                                quote!(_)
                            }
                        });
                        prelude.push(quote!(let [#(#pats),*] = *#pname;));
                    }
                }
            }
        }
        if let Some(c) = &self.spec.carry {
            let len = int(c.len);
            // The earlier stages' values this function reads, under their own names.
            let mut slots: Vec<u32> = (leaves.iter())
                .filter_map(|l| if let Leaf::Param(k) = l { Some(*k) } else { None })
                .collect();
            slots.sort_unstable();
            slots.dedup();
            for k in &slots {
                let (id, slot) = (format_ident!("{}", c.names[*k as usize]), int(*k as usize));
                prelude.push(quote!(let #id = carry[#slot];));
            }
            let reads = !slots.is_empty();
            let pname = if reads || all_named || (self.writes_carry && !c.stores.is_empty()) {
                format_ident!("carry")
            } else {
                format_ident!("_carry")
            };
            params.push(quote!(#pname: &mut [f64; #len]));
        }
        (params, prelude)
    }

    /// `carry[slot] = value;` for each value the stage hands on.
    fn stores(&self) -> Vec<TokenStream> {
        let Some(c) = &self.spec.carry else {
            return Vec::new();
        };
        (c.stores.iter())
            .map(|(slot, l)| {
                let (slot, x) = (int(*slot), self.leaf(l));
                quote!(carry[#slot] = #x;)
            })
            .collect()
    }
}

/// Emits one function (and its parts, when split) as tokens.
pub fn function(spec: &FnSpec, opts: &EmitOptions) -> TokenStream {
    let mut param_ident = HashMap::new();
    for arg in &spec.args {
        if let Arg::Params { name, params } = arg {
            for (i, k) in params.iter().enumerate() {
                param_ident.insert(*k, format_ident!("{}{}", name, i));
            }
        }
    }
    let prog = &spec.program;
    let name = format_ident!("{}", spec.name);
    let doc = format!(" {}", spec.doc);
    let ret = spec.shape.ty();
    let names: Vec<Ident> = prog.stmts.iter().map(|s| format_ident!("{}", s.name)).collect();

    if prog.stmts.len() <= opts.max_statements {
        let temp_ref = |k: usize| {
            let id = &names[k];
            quote!(#id)
        };
        let ctx = Ctx {
            spec,
            support: &opts.support,
            temp_ref: &temp_ref,
            param_ident,
            writes_carry: true,
        };
        let mut leaves = Vec::new();
        prog.stmts
            .iter()
            .for_each(|s| Ctx::collect_leaves(&s.expr, &mut leaves));
        leaves.extend(prog.outputs.iter().copied());
        if let Some(c) = &spec.carry {
            leaves.extend(c.stores.iter().map(|(_, l)| *l));
        }
        let (params, prelude) = ctx.signature_and_prelude(&leaves, false);
        let stmts = ctx.statements(&names, 0..prog.stmts.len(), |_| None);
        let stores = ctx.stores();
        let outs: Vec<TokenStream> = prog.outputs.iter().map(|l| ctx.leaf(l)).collect();
        let body = spec.shape.literal(&outs);
        return quote! {
            #[doc = #doc]
            #[inline]
            pub fn #name(#(#params),*) -> #ret {
                #(#prelude)*
                #(#stmts)*
                #(#stores)*
                #body
            }
        };
    }

    // Split: chunks of statements; values read by a later chunk live in the scratch array `w`.
    let chunk = opts.max_statements.max(1);
    let n = prog.stmts.len();
    let chunk_of = |k: usize| k / chunk;
    let n_chunks = n.div_ceil(chunk);
    let mut last_use = vec![0usize; n];
    for (k, s) in prog.stmts.iter().enumerate() {
        let mut leaves = Vec::new();
        Ctx::collect_leaves(&s.expr, &mut leaves);
        for l in leaves {
            if let Leaf::Temp(t) = l {
                last_use[t] = last_use[t].max(chunk_of(k));
            }
        }
    }
    let stored = spec.carry.iter().flat_map(|c| c.stores.iter().map(|(_, l)| l));
    for l in prog.outputs.iter().chain(stored) {
        if let Leaf::Temp(t) = l {
            last_use[*t] = n_chunks; // read by the assembling function
        }
    }
    let mut slot = vec![usize::MAX; n];
    let mut free: Vec<usize> = Vec::new();
    let mut n_slots = 0;
    let mut live: Vec<usize> = Vec::new();
    for c in 0..n_chunks {
        live.retain(|&t| {
            if last_use[t] < c {
                free.push(slot[t]);
                false
            } else {
                true
            }
        });
        free.sort_unstable_by(|a, b| b.cmp(a)); // reuse the lowest slot first: deterministic
        for t in (c * chunk)..((c + 1) * chunk).min(n) {
            if last_use[t] > c {
                slot[t] = free.pop().unwrap_or_else(|| {
                    n_slots += 1;
                    n_slots - 1
                });
                live.push(t);
            }
        }
    }
    let w_len = int(n_slots.max(1));
    let support = &opts.support;
    let mut parts = Vec::new();
    let mut calls = Vec::new();
    for c in 0..n_chunks {
        // Every temp is read under its own name; one of an earlier part is bound once from
        // its slot (`let t12 = w[3];`) before the part's statements.
        let temp_ref = |k: usize| {
            let id = &names[k];
            quote!(#id)
        };
        let ctx = Ctx {
            spec,
            support,
            temp_ref: &temp_ref,
            param_ident: param_ident.clone(),
            writes_carry: false,
        };
        let range = (c * chunk)..((c + 1) * chunk).min(n);
        let mut leaves = Vec::new();
        prog.stmts[range.clone()]
            .iter()
            .for_each(|s| Ctx::collect_leaves(&s.expr, &mut leaves));
        let (params, mut prelude) = ctx.signature_and_prelude(&leaves, false);
        let mut earlier: Vec<usize> = (leaves.iter())
            .filter_map(|l| match *l {
                Leaf::Temp(t) if chunk_of(t) < c => Some(t),
                _ => None,
            })
            .collect();
        earlier.sort_unstable();
        earlier.dedup();
        prelude.extend(earlier.into_iter().map(|t| {
            let (id, s) = (&names[t], int(slot[t]));
            quote!(let #id = w[#s];)
        }));
        let stmts = ctx.statements(&names, range.clone(), |k| (last_use[k] > c).then(|| slot[k]));
        let part = format_ident!("{}_part{}", spec.name, c);
        let part_doc = format!("Part {} of {} of [`{}`].", c + 1, n_chunks, spec.name);
        parts.push(quote! {
            #[doc = #part_doc]
            #[inline(never)]
            fn #part(#(#params,)* w: &mut [f64; #w_len]) {
                #(#prelude)*
                #(#stmts)*
            }
        });
        let arg_names = (spec.args.iter())
            .map(|a| match a {
                Arg::Joints { name, .. } => format_ident!("{}", name),
                Arg::Params { name, .. } => format_ident!("{}", name),
            })
            .chain(spec.carry.as_ref().map(|_| format_ident!("carry")));
        calls.push(quote!(#part(#(#arg_names,)* &mut w);));
    }
    let temp_ref = |k: usize| {
        let s = int(slot[k]);
        quote!(w[#s])
    };
    let ctx = Ctx {
        spec,
        support,
        temp_ref: &temp_ref,
        param_ident,
        writes_carry: true,
    };
    let mut read = prog.outputs.clone();
    read.extend(spec.carry.iter().flat_map(|c| c.stores.iter().map(|(_, l)| *l)));
    let (params, prelude) = ctx.signature_and_prelude(&read, true);
    let stores = ctx.stores();
    let outs: Vec<TokenStream> = prog.outputs.iter().map(|l| ctx.leaf(l)).collect();
    let body = spec.shape.literal(&outs);
    quote! {
        #[doc = #doc]
        pub fn #name(#(#params),*) -> #ret {
            let mut w = [0.0f64; #w_len];
            #(#calls)*
            #(#prelude)*
            #(#stores)*
            #body
        }
        #(#parts)*
    }
}

/// Text safe inside a comment (`//!`, `/** */`, `#`) or a Markdown line: control,
/// bidirectional-text and line-separator characters are written as escapes (rustc rejects
/// bidi controls in comments) and `*/` is broken up, so a name cannot end the comment or
/// start a new line of code. String literals need none of this: they are emitted escaped.
pub fn one_line(s: &str) -> String {
    flexjoint_model::text::escape_line(&s.replace("*/", "* /")).into_owned()
}

/// Formats an emitted file.
pub fn format_file(tokens: TokenStream) -> Result<String, crate::GenerateError> {
    syn::parse2::<syn::File>(tokens)
        .map(|file| prettyplease::unparse(&file))
        .map_err(|e| crate::GenerateError::Internal {
            what: "the emitted code does not parse",
            message: e.to_string(),
        })
}
