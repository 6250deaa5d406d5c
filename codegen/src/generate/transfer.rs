//! The closed-form 2×2 transfer functions of every joint pair, emitted.

use crate::decoupler::{self, LPV_CLOSED_FORM_MAX_JOINTS};
use crate::emit::{self, Arg, EmitOptions, FnSpec, Shape};
use crate::lower::Program;
use crate::model::RobotModel;
use flexjoint_dynamics::DecouplerStructure;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

/// Closed-form 2×2 transfer functions (docs/model.md §4) for every pair of joints of a robot
/// with a table, as functions of q (the other joints locked) and of (m_ii, m_ij, m_jj) — and
/// of the pair's block of ∂g/∂q where gravity loads the pair.
pub(super) fn transfer_items(
    model: &RobotModel,
    gravity_stiffness: Option<&Program>,
    opts: &EmitOptions,
) -> Result<TokenStream, crate::GenerateError> {
    let Some(ts) = &model.transmissions else {
        return Ok(TokenStream::new());
    };
    let n = model.dof();
    let support = &opts.support;
    let nn = emit::int(n);
    let mut items = Vec::new();
    let mut arms = Vec::new();
    let mut lpv_arms = Vec::new();
    for i in 0..n {
        for j in (i + 1)..n {
            let (fq, ft) = (
                format_ident!("transfer_q_{}_{}", i, j),
                format_ident!("transfer_theta_{}_{}", i, j),
            );
            let (iu, ju) = (emit::int(i), emit::int(j));
            arms.push(quote!((#iu, #ju, false) => Some(#fq(q).into()), (#iu, #ju, true) => Some(#ft(q).into()),));
            let gravity = gravity_stiffness.is_some_and(|g| crate::transfer::gravity_loads_pair(&g.outputs, n, i, j));
            let mut pt = crate::transfer::PairTransfer::derive([&ts[i], &ts[j]], gravity).map_err(|source| {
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
                        "Flat [den; num₁₁; num₁₂; num₂₁; num₂₂] of G_{label} for joints ({i}, {j}) from {}.",
                        parameters_doc(gravity)
                    ),
                    args: parameter_args(&pt),
                    shape: Shape::Vector(roots.len()),
                    program,
                    carry: None,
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
                let mass = block(quote!(m), i, j);
                let what = if label == "q" {
                    "link positions q"
                } else {
                    "motor positions θ (link side)"
                };
                let (given, cancelled) = if gravity {
                    (
                        "m_ii, m_ij, m_jj and the gravity stiffness kg = (∂g_i/∂q_i, ∂g_i/∂q_j, ∂g_j/∂q_j)",
                        "a factor s common to all entries where kg makes det P vanish at 0 is left in (`TransferCoefficients` cancels it)",
                    )
                } else {
                    ("m_ii, m_ij, m_jj", "common factors cancelled")
                };
                let doc_mass = format!(
                    " G(s) from motor torques τ_m to {what} of joints ({i}, {j}), the others locked, given {given}: descending powers, den monic, {cancelled}."
                );
                let doc_q = format!(
                    " G(s) from motor torques τ_m to {what} of joints ({i}, {j}) at configuration q (the others locked)."
                );
                let (mass_args, mass_call, blocks) = if gravity {
                    let kg = block(quote!(kg), i, j);
                    (
                        quote!(m: &[f64; 3], kg: &[f64; 3]),
                        quote!(#coeff_ident(m, kg)),
                        quote! {
                            let kg = gravity_stiffness(q);
                            #from_mass(&#mass, &#kg)
                        },
                    )
                } else {
                    (
                        quote!(m: &[f64; 3]),
                        quote!(#coeff_ident(m)),
                        quote!(#from_mass(&#mass)),
                    )
                };
                items.push(quote! {
                    #coeff_fn
                    #[doc = #doc_mass]
                    #[inline]
                    pub fn #from_mass(#mass_args) -> #support::PairTransfer<#dl, #kl> {
                        let [#(#flat),*] = #mass_call;
                        #support::PairTransfer {
                            den: [#(#den_ids),*],
                            num: [[[#(#n11),*], [#(#n12),*]], [[#(#n21),*], [#(#n22),*]]],
                        }
                    }
                    #[doc = #doc_q]
                    #[inline]
                    pub fn #from_q(q: &[f64; #nn]) -> #support::PairTransfer<#dl, #kl> {
                        let m = mass_matrix(q);
                        #blocks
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
            if n <= LPV_CLOSED_FORM_MAX_JOINTS {
                for structure in DecouplerStructure::ALL {
                    // A structure improper for this pair has no closed form (the run-time
                    // re-design refuses it with the same cause).
                    let Ok(form) = decoupler::derive(&mut pt, structure) else {
                        continue;
                    };
                    let (item, arm) = lpv_items(&pt, &form, n, (i, j), gravity, opts);
                    items.push(item);
                    lpv_arms.push(arm);
                }
            }
        }
    }
    let doc = " The closed form for joints (i, j) (0-based, i < j; the others locked): G_q, or G_θ with `theta`. `None` for another pair.";
    let lpv_doc = format!(
        " The closed-form coefficients of the dynamic decoupler `structure` designed on G_q of joints (i, j) at q (0-based, i < j; the others locked). `None` for another pair or structure{}.",
        if n > LPV_CLOSED_FORM_MAX_JOINTS {
            format!(" (none are emitted above {LPV_CLOSED_FORM_MAX_JOINTS} joints)")
        } else {
            String::new()
        }
    );
    let lpv_body = if lpv_arms.is_empty() {
        quote! {
            let _ = (q, i, j, structure);
            None
        }
    } else {
        quote! {
            match (i, j, structure) {
                #(#lpv_arms)*
                _ => None,
            }
        }
    };
    Ok(quote! {
        #(#items)*
        #[doc = #doc]
        pub fn transfer_pair(q: &[f64; #nn], i: usize, j: usize, theta: bool) -> Option<#support::TransferCoefficients> {
            match (i, j, theta) {
                #(#arms)*
                _ => None,
            }
        }
        #[doc = #lpv_doc]
        pub fn decoupler_pair(q: &[f64; #nn], i: usize, j: usize, structure: #support::DecouplerStructure) -> Option<#support::DecouplerCoefficients> {
            #lpv_body
        }
    })
}

/// What a pair's coefficient functions take: m = (m_ii, m_ij, m_jj) and, for a pair that
/// gravity loads, kg (the pair's block of ∂g/∂q).
fn parameter_args(pt: &crate::transfer::PairTransfer) -> Vec<Arg> {
    [("m", &pt.params[..3]), ("kg", &pt.params[3..])]
        .into_iter()
        .filter(|(_, ps)| !ps.is_empty())
        .map(|(name, ps)| Arg::Params {
            name: name.into(),
            params: ps.to_vec(),
        })
        .collect()
}

/// The parameters in a coefficient function's doc.
fn parameters_doc(gravity: bool) -> &'static str {
    if gravity {
        "m = (m_ii, m_ij, m_jj) and kg = (∂g_i/∂q_i, ∂g_i/∂q_j, ∂g_j/∂q_j)"
    } else {
        "m = (m_ii, m_ij, m_jj)"
    }
}

/// The path of a structure in the support crate.
fn structure_path(s: DecouplerStructure, support: &TokenStream) -> TokenStream {
    match s {
        DecouplerStructure::Ideal => quote!(#support::DecouplerStructure::Ideal),
        DecouplerStructure::Inverted => quote!(#support::DecouplerStructure::Inverted),
        DecouplerStructure::Simplified(v) => {
            let v = format_ident!("{}", format!("{v:?}"));
            quote!(#support::DecouplerStructure::Simplified(#support::SimplifiedVariant::#v))
        }
    }
}

/// One structure's closed form of one pair: the coefficient function of (m, kg), the
/// function of q, and the dispatch arm.
fn lpv_items(
    pt: &crate::transfer::PairTransfer,
    form: &decoupler::DecouplerForm,
    n: usize,
    (i, j): (usize, usize),
    gravity: bool,
    opts: &EmitOptions,
) -> (TokenStream, TokenStream) {
    let support = &opts.support;
    let name = form.structure.name();
    let (roots, orders) = form.flat();
    let coeff_name = format!("lpv_{name}_coefficients_{i}_{j}");
    let spec = FnSpec {
        name: coeff_name.clone(),
        doc: format!(
            "Flat [a; c; D] of each entry (row order) of the {name} decoupler of G_q for joints ({i}, {j}) from {}.",
            parameters_doc(gravity)
        ),
        args: parameter_args(pt),
        shape: Shape::Vector(roots.len()),
        program: Program::lower(&pt.pool, &roots),
        carry: None,
    };
    let coeff_fn = emit::function(&spec, opts);
    let coeff_ident = format_ident!("{}", coeff_name);
    let from_q = format_ident!("lpv_{}_{}_{}", name, i, j);
    let flat: Vec<_> = (0..roots.len()).map(|c| format_ident!("c{}", c)).collect();
    let mut at = 0;
    let entries: Vec<TokenStream> = orders
        .iter()
        .flatten()
        .map(|&k| {
            let (a, c, d) = (&flat[at..at + k], &flat[at + k..at + 2 * k], &flat[at + 2 * k]);
            at += 2 * k + 1;
            quote!(#support::ProperFraction::from_arrays([#(#a),*], [#(#c),*], #d))
        })
        .collect();
    let (e00, e01, e10, e11) = (&entries[0], &entries[1], &entries[2], &entries[3]);
    let mass = block(quote!(m), i, j);
    let (call, kg_binding) = if gravity {
        let kg = block(quote!(kg), i, j);
        (
            quote!(#coeff_ident(&#mass, &#kg)),
            quote!(let kg = gravity_stiffness(q);),
        )
    } else {
        (quote!(#coeff_ident(&#mass)), TokenStream::new())
    };
    let pattern = structure_path(form.structure, support);
    let nn = emit::int(n);
    let doc = format!(
        " The {name} decoupler designed on G_q of joints ({i}, {j}) at configuration q (the others locked), realization-ready (docs/decouplers.md)."
    );
    let item = quote! {
        #coeff_fn
        #[doc = #doc]
        // Not inlined into `decoupler_pair`: its arms would each build the ~1 KB result
        // in a frame of their own and copy it out.
        #[inline(never)]
        pub fn #from_q(q: &[f64; #nn]) -> #support::DecouplerCoefficients {
            let m = mass_matrix(q);
            #kg_binding
            let [#(#flat),*] = #call;
            #support::DecouplerCoefficients {
                structure: #pattern,
                entries: [[#e00, #e01], [#e10, #e11]],
            }
        }
    };
    let (iu, ju) = (emit::int(i), emit::int(j));
    let arm = quote!((#iu, #ju, #pattern) => Some(#from_q(q)),);
    (item, arm)
}

/// The (i, i), (i, j), (j, j) entries of the symmetric matrix `matrix`, as an array.
fn block(matrix: TokenStream, i: usize, j: usize) -> TokenStream {
    let (i, j) = (emit::int(i), emit::int(j));
    quote!([#matrix[#i][#i], #matrix[#i][#j], #matrix[#j][#j]])
}
