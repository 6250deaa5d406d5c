//! Emission of an unrolled LDLᵀ solve of M x = b (no inverse, no heap, no indexing).

use crate::emit::float;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

/// A pivot below this fraction of its diagonal entry means M is not positive definite.
pub const PIVOT_TOLERANCE: f64 = 1e-12;

/// `pub fn solve_mass_matrix(m: &[[f64; N]; N], b: &[f64; N]) -> Option<[f64; N]>`.
pub fn solve_mass_matrix(n: usize) -> TokenStream {
    let m = |i: usize, j: usize| format_ident!("m{}_{}", i.min(j), i.max(j));
    let l = |i: usize, j: usize| format_ident!("l{}_{}", i, j);
    let d = |i: usize| format_ident!("d{}", i);
    let rows = (0..n).map(|i| {
        let cells = (0..n).map(|j| {
            if j >= i {
                let id = m(i, j);
                quote!(#id)
            } else {
                quote!(_)
            }
        });
        quote!([#(#cells),*])
    });
    let bs: Vec<_> = (0..n).map(|i| format_ident!("b{}", i)).collect();
    let tol = float(PIVOT_TOLERANCE);
    let mut body = Vec::new();
    for j in 0..n {
        let dj = d(j);
        let mjj = m(j, j);
        let sub = (0..j).map(|k| {
            let (ljk, dk) = (l(j, k), d(k));
            quote!(- #ljk * #ljk * #dk)
        });
        body.push(quote! {
            let #dj = #mjj #(#sub)*;
            if #dj <= #tol * #mjj || #dj.is_nan() {
                return None;
            }
        });
        for i in (j + 1)..n {
            let lij = l(i, j);
            let mij = m(i, j);
            let sub: Vec<_> = (0..j)
                .map(|k| {
                    let (lik, ljk, dk) = (l(i, k), l(j, k), d(k));
                    quote!(- #lik * #ljk * #dk)
                })
                .collect();
            body.push(if sub.is_empty() {
                quote!(let #lij = #mij / #dj;)
            } else {
                quote!(let #lij = (#mij #(#sub)*) / #dj;)
            });
        }
    }
    // L y = b, then Lᵀ x = D⁻¹ y.
    let ys: Vec<_> = (0..n).map(|i| format_ident!("y{}", i)).collect();
    for i in 0..n {
        let (yi, bi) = (&ys[i], &bs[i]);
        let sub = (0..i).map(|k| {
            let (lik, yk) = (l(i, k), &ys[k]);
            quote!(- #lik * #yk)
        });
        body.push(quote!(let #yi = #bi #(#sub)*;));
    }
    let xs: Vec<_> = (0..n).map(|i| format_ident!("x{}", i)).collect();
    for i in (0..n).rev() {
        let (xi, yi, di) = (&xs[i], &ys[i], d(i));
        let sub = ((i + 1)..n).map(|k| {
            let (lki, xk) = (l(k, i), &xs[k]);
            quote!(- #lki * #xk)
        });
        body.push(quote!(let #xi = #yi / #di #(#sub)*;));
    }
    let nn = crate::emit::int(n);
    quote! {
        /// Solves M x = b by an unrolled LDLᵀ factorization (M symmetric; the upper triangle is read).
        /// `None` when a pivot is not positive (M not positive definite, or not finite).
        #[inline]
        pub fn solve_mass_matrix(m: &[[f64; #nn]; #nn], b: &[f64; #nn]) -> Option<[f64; #nn]> {
            let [#(#rows),*] = *m;
            let [#(#bs),*] = *b;
            #(#body)*
            Some([#(#xs),*])
        }
    }
}
