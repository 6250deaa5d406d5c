//! The closed-form 2×2 transfer functions of every joint pair, emitted.

use crate::emit::{self, Arg, EmitOptions, FnSpec, Shape};
use crate::lower::Program;
use crate::model::RobotModel;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

/// Closed-form 2×2 transfer functions (docs/model.md §4) for every pair of joints of a robot
/// with a table, as functions of q (the other joints locked) and of (m_ii, m_ij, m_jj).
pub(super) fn transfer_items(model: &RobotModel, opts: &EmitOptions) -> Result<TokenStream, crate::GenerateError> {
    let Some(ts) = &model.transmissions else {
        return Ok(TokenStream::new());
    };
    let n = model.dof();
    let support = &opts.support;
    let nn = emit::int(n);
    let mut items = Vec::new();
    let mut arms = Vec::new();
    for i in 0..n {
        for j in (i + 1)..n {
            let (fq, ft) = (
                format_ident!("transfer_q_{}_{}", i, j),
                format_ident!("transfer_theta_{}_{}", i, j),
            );
            let (iu, ju) = (emit::int(i), emit::int(j));
            arms.push(quote!((#iu, #ju, false) => Some(#fq(q).into()), (#iu, #ju, true) => Some(#ft(q).into()),));
            let pt = crate::transfer::PairTransfer::derive([&ts[i], &ts[j]]).map_err(|source| {
                crate::GenerateError::Transfer {
                    robot: model.name.clone(),
                    i,
                    j,
                    source,
                }
            })?;
            for (label, form) in [("q", &pt.q), ("theta", &pt.theta)] {
                let (roots, d, k) = form.flat();
                let program = Program::lower(&pt.pool, &roots);
                let coeff_name = format!("transfer_{label}_coefficients_{i}_{j}");
                let spec = FnSpec {
                    name: coeff_name.clone(),
                    doc: format!(
                        "Flat [den; num₁₁; num₁₂; num₂₁; num₂₂] of G_{label} for joints ({i}, {j}) from m = (m_ii, m_ij, m_jj)."
                    ),
                    args: vec![Arg::Params {
                        name: "m".into(),
                        params: pt.params.to_vec(),
                    }],
                    shape: Shape::Vector(roots.len()),
                    program,
                };
                let coeff_fn = emit::function(&spec, opts);
                let coeff_ident = format_ident!("{}", coeff_name);
                let from_mass = format_ident!("transfer_{}_from_mass_{}_{}", label, i, j);
                let from_q = format_ident!("transfer_{}_{}_{}", label, i, j);
                let (dl, kl) = (emit::int(d), emit::int(k));
                let flat: Vec<_> = (0..roots.len()).map(|c| format_ident!("c{}", c)).collect();
                let den_ids = &flat[..d];
                let num_ids: Vec<_> = (0..4).map(|e| &flat[d + e * k..d + (e + 1) * k]).collect();
                let (n11, n12, n21, n22) = (num_ids[0], num_ids[1], num_ids[2], num_ids[3]);
                let pattern = (0..n).map(|r| {
                    let cells = (0..n).map(|c| match (r, c) {
                        (a, b) if a == i && b == i => quote!(mii),
                        (a, b) if a == i && b == j => quote!(mij),
                        (a, b) if a == j && b == j => quote!(mjj),
                        _ => quote!(_),
                    });
                    quote!([#(#cells),*])
                });
                let what = if label == "q" {
                    "link positions q"
                } else {
                    "motor positions θ (link side)"
                };
                let doc_mass = format!(
                    " G(s) from motor torques τ_m to {what} of joints ({i}, {j}), the others locked, given m_ii, m_ij, m_jj: descending powers, den monic, common factors cancelled."
                );
                let doc_q = format!(
                    " G(s) from motor torques τ_m to {what} of joints ({i}, {j}) at configuration q (the others locked)."
                );
                items.push(quote! {
                    #coeff_fn
                    #[doc = #doc_mass]
                    #[inline]
                    pub fn #from_mass(m: &[f64; 3]) -> #support::PairTransfer<#dl, #kl> {
                        let [#(#flat),*] = #coeff_ident(m);
                        #support::PairTransfer {
                            den: [#(#den_ids),*],
                            num: [[[#(#n11),*], [#(#n12),*]], [[#(#n21),*], [#(#n22),*]]],
                        }
                    }
                    #[doc = #doc_q]
                    #[inline]
                    pub fn #from_q(q: &[f64; #nn]) -> #support::PairTransfer<#dl, #kl> {
                        let [#(#pattern),*] = mass_matrix(q);
                        #from_mass(&[mii, mij, mjj])
                    }
                });
                if n == 2 {
                    let alias = format_ident!("transfer_{}", label);
                    let doc = format!(" G(s) from motor torques τ_m to {what} at configuration q.");
                    items.push(quote! {
                        #[doc = #doc]
                        #[inline]
                        pub fn #alias(q: &[f64; 2]) -> #support::PairTransfer<#dl, #kl> { #from_q(q) }
                    });
                }
            }
        }
    }
    let doc = " The closed form for joints (i, j) (0-based, i < j; the others locked): G_q, or G_θ with `theta`. `None` for another pair.";
    Ok(quote! {
        #(#items)*
        #[doc = #doc]
        pub fn transfer_pair(q: &[f64; #nn], i: usize, j: usize, theta: bool) -> Option<#support::TransferCoefficients> {
            match (i, j, theta) {
                #(#arms)*
                _ => None,
            }
        }
    })
}
