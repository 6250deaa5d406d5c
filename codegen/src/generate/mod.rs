//! A robot's generated module: one function per rigid quantity and the trait impls (here),
//! the table and the `ElasticDynamics` impl (`elastic.rs`), the transfer closed forms
//! (`transfer.rs`).

use crate::dynamics::{Layout, QuantityKind};

use crate::GenerateError;
pub use crate::dynamics::Form;
use crate::emit::{self, Arg, EmitOptions, FnSpec, Shape};
use crate::model::RobotModel;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

mod elastic;
mod transfer;

/// The emitted layout of a quantity's outputs.
fn shape(kind: QuantityKind, n: usize) -> Shape {
    match kind.layout() {
        Layout::Scalar => Shape::Scalar,
        Layout::Vector => Shape::Vector(n),
        Layout::Matrix => Shape::Matrix(n, n),
        Layout::Tensor3 => Shape::Tensor3(n),
    }
}

/// A law stage: emitted name, output shape, what it computes.
type LawStage = (&'static str, fn(usize) -> Shape, &'static str);

const LAW_STAGES: [LawStage; 3] = [
    ("law_stage_1", Shape::MatrixAndVector, "M(q) and n(q, q̇)"),
    ("law_stage_2", Shape::Vector, "Ṁ q̈ + ṅ, d/dt τ at q⁽³⁾ = 0"),
    ("law_stage_3", Shape::Vector, "d²/dt² τ = M q⁽⁴⁾ + 2 Ṁ q⁽³⁾ + M̈ q̈ + n̈"),
];

/// Statistics of one generated function.
#[derive(Debug, Clone)]
pub struct FunctionStats {
    pub name: &'static str,
    pub statements: usize,
    /// Operations of the emitted body ([`crate::lower::Program::flops`]).
    pub flops: usize,
    /// The form emitted, the one with the fewest operations.
    pub form: Form,
    /// Operations of every form tried.
    pub flops_by_form: Vec<(Form, usize)>,
}

/// Statistics of a generated module.
#[derive(Debug, Clone, Default)]
pub struct ModuleStats {
    pub functions: Vec<FunctionStats>,
}

/// Checks that a robot name can be a Rust module name.
pub fn module_ident(name: &str) -> Result<proc_macro2::Ident, GenerateError> {
    syn::parse_str::<proc_macro2::Ident>(name)
        .ok()
        .filter(|_| !name.starts_with("r#"))
        .ok_or_else(|| GenerateError::ModuleName(name.to_string()))
}

/// The `pub mod <robot> { … }` item for a model.
pub fn robot_module(model: &RobotModel, opts: &EmitOptions) -> Result<(TokenStream, ModuleStats), GenerateError> {
    let module = module_ident(&model.name)?;
    // Each quantity in the form with the fewest operations: expanded normal forms are short
    // for small robots, the recursions' DAG for large ones.
    let crate::dynamics::EntryPoints {
        quantities: lowered,
        combined,
        law_stages,
    } = crate::dynamics::lowered_entry_points(model)?;
    let gravity_stiffness = (lowered.iter())
        .find(|l| l.kind == QuantityKind::GravityStiffness)
        .map(|l| l.program.clone());
    let n = emit::int(model.dof());
    let support = &opts.support;
    let mut fns = Vec::new();
    let mut stats = ModuleStats::default();
    let mut trait_fns = Vec::new();
    let mut eval_arms = Vec::new();
    let mut provided = Vec::new();
    let provided_kinds: Vec<QuantityKind> = lowered.iter().map(|l| l.kind).collect();
    for lq in lowered {
        let (kind, program) = (lq.kind, lq.program);
        stats.functions.push(FunctionStats {
            name: kind.name(),
            statements: program.stmts.len(),
            flops: program.flops(),
            form: lq.form,
            flops_by_form: lq.flops_by_form,
        });
        let args: Vec<Arg> = (0..kind.orders())
            .map(|order| Arg::Joints {
                order,
                dof: model.dof(),
                name: kind.arg_names()[order as usize],
            })
            .collect();
        let spec = FnSpec {
            name: kind.name().to_string(),
            doc: kind.doc().to_string(),
            args,
            shape: shape(kind, model.dof()),
            program,
            carry: None,
        };
        fns.push(emit::function(&spec, opts));
        let name = format_ident!("{}", kind.name());
        let params: Vec<_> = (0..kind.orders())
            .map(|o| format_ident!("{}", kind.arg_names()[o as usize]))
            .collect();
        let ret = shape(kind, model.dof()).ty();
        trait_fns.push(quote! {
            #[inline]
            fn #name(&self, #(#params: &[f64; #n]),*) -> #ret { #name(#(#params),*) }
        });
        let variant = format_ident!("{kind:?}");
        let values = match kind.layout() {
            Layout::Scalar => quote!(&[#name(#(#params),*)]),
            Layout::Vector => quote!(&#name(#(#params),*)),
            Layout::Matrix => quote!(#name(#(#params),*).as_flattened()),
            Layout::Tensor3 => quote!(#name(#(#params),*).as_flattened().as_flattened()),
        };
        eval_arms.push(quote! {
            (K::#variant, [#(#params),*]) => #support::write_outputs(quantity, out, #values),
        });
        provided.push(quote!(K::#variant));
    }
    // Above CHRISTOFFEL_TABLE_MAX_JOINTS the table is not derived: c_ijk on demand from Ṁ.
    let derived = |k: QuantityKind| provided_kinds.contains(&k);
    if !derived(QuantityKind::Christoffel) && derived(QuantityKind::MassMatrixDot) {
        let kind = QuantityKind::Christoffel;
        let doc = format!(
            "{} Assembled on demand from {n_joints} calls of `mass_matrix_dot` (∂M/∂q_k = Ṁ(q, e_k)): above {} joints the table is not emitted.",
            kind.doc(),
            crate::dynamics::CHRISTOFFEL_TABLE_MAX_JOINTS,
            n_joints = model.dof(),
        );
        let ret = shape(kind, model.dof()).ty();
        fns.push(quote! {
            #[doc = #doc]
            pub fn christoffel(q: &[f64; #n]) -> #ret {
                #support::christoffel_from_mass_matrix_dot(q, mass_matrix_dot)
            }
        });
        trait_fns.push(quote! {
            #[inline]
            fn christoffel(&self, q: &[f64; #n]) -> #ret { christoffel(q) }
        });
        eval_arms.push(quote! {
            (K::Christoffel, [q]) => #support::write_outputs(quantity, out, christoffel(q).as_flattened().as_flattened()),
        });
        provided.push(quote!(K::Christoffel));
    }
    // Only a robot derived without some quantities (no time derivatives) says which it has.
    let provides = (provided.len() < QuantityKind::ALL.len()).then(|| {
        quote! {
            fn provides(&self, quantity: #support::QuantityKind) -> bool {
                use #support::QuantityKind as K;
                matches!(quantity, #(#provided)|*)
            }
        }
    });
    // Entry points computing several quantities in one pass (shared kinematics).
    for lc in combined {
        let c = lc.combined;
        stats.functions.push(FunctionStats {
            name: c.name(),
            statements: lc.program.stmts.len(),
            flops: lc.program.flops(),
            form: lc.form,
            flops_by_form: lc.flops_by_form,
        });
        let args: Vec<Arg> = (0..c.orders())
            .map(|order| Arg::Joints {
                order,
                dof: model.dof(),
                name: crate::dynamics::ARG_NAMES[order as usize],
            })
            .collect();
        let parts: Vec<&str> = c.parts().iter().map(|k| k.name()).collect();
        let spec = FnSpec {
            name: c.name().to_string(),
            doc: format!(
                "{} in one pass: one program over their expressions, sharing the kinematics, sin and cos.",
                parts.join(" and ")
            ),
            args,
            shape: match c {
                crate::dynamics::Combined::MassMatrixAndBias => Shape::MatrixAndVector(model.dof()),
            },
            program: lc.program,
            carry: None,
        };
        fns.push(emit::function(&spec, opts));
        let name = format_ident!("{}", c.name());
        let params: Vec<_> = (0..c.orders())
            .map(|o| format_ident!("{}", crate::dynamics::ARG_NAMES[o as usize]))
            .collect();
        let ret = spec.shape.ty();
        trait_fns.push(quote! {
            #[inline]
            fn #name(&self, #(#params: &[f64; #n]),*) -> #ret { #name(#(#params),*) }
        });
    }
    // The laws' three stages, handing their shared values on through one carry array.
    let mut law_stage_items = TokenStream::new();
    if let Some(ls) = law_stages {
        let carried = ls.staged.carried;
        let carried_names = ls.staged.names.clone();
        let k = emit::int(carried);
        for (s, stage) in ls.staged.stages.into_iter().enumerate() {
            let (name, shape, what) = LAW_STAGES[s];
            let orders = crate::dynamics::LAW_STAGE_ORDERS[s];
            stats.functions.push(FunctionStats {
                name,
                statements: stage.program.stmts.len(),
                flops: stage.program.flops(),
                form: ls.form,
                flops_by_form: ls.flops_by_form.clone(),
            });
            let spec = FnSpec {
                name: name.to_string(),
                doc: format!(
                    "Stage {} of the feedback-linearization laws (docs/model.md §3, Stages): {what}. Reads the earlier stages' shared values from `carry`{}.",
                    s + 1,
                    if stage.stores.is_empty() {
                        ""
                    } else {
                        " and writes its own for the next"
                    }
                ),
                args: (0..orders)
                    .map(|order| Arg::Joints {
                        order,
                        dof: model.dof(),
                        name: crate::dynamics::ARG_NAMES[order as usize],
                    })
                    .collect(),
                shape: shape(model.dof()),
                program: stage.program,
                carry: Some(emit::Carry {
                    len: carried,
                    stores: stage.stores,
                    names: carried_names.clone(),
                }),
            };
            law_stage_items.extend(emit::function(&spec, opts));
        }
        law_stage_items.extend(quote! {
            /// Values the laws' stages hand on (the length of their `carry` array).
            pub const LAW_STAGES_CARRIED: usize = #k;
        });
        trait_fns.push(quote! {
            #[inline]
            fn law_stages_rate(
                &self,
                q: &[f64; #n],
                qd: &[f64; #n],
                accel: impl FnOnce(&[[f64; #n]; #n], &[f64; #n]) -> Result<[f64; #n], #support::LawError>,
            ) -> Result<#support::RateStages<#n>, #support::LawError> {
                #support::stages::rate_stages(q, qd, accel, &mut [0.0; #k], law_stage_1, law_stage_2)
            }
            #[inline]
            fn law_stages(
                &self,
                q: &[f64; #n],
                qd: &[f64; #n],
                accel: impl FnOnce(&[[f64; #n]; #n], &[f64; #n]) -> Result<[f64; #n], #support::LawError>,
                jerk: impl FnOnce(&[[f64; #n]; #n], &[f64; #n], &[f64; #n]) -> Result<([f64; #n], [f64; #n]), #support::LawError>,
            ) -> Result<#support::LawStages<#n>, #support::LawError> {
                #support::stages::law_stages(q, qd, accel, jerk, &mut [0.0; #k], law_stage_1, law_stage_2, law_stage_3)
            }
        });
    }
    let solve = crate::solve::solve_mass_matrix(model.dof());
    trait_fns.push(quote! {
        #[inline]
        fn solve_mass_matrix(&self, m: &[[f64; #n]; #n], b: &[f64; #n]) -> Option<[f64; #n]> { solve_mass_matrix(m, b) }
    });
    let elastic = elastic::elastic_impl(model, support);
    let transfer = transfer::transfer_items(model, gravity_stiffness.as_ref(), opts)?;
    let robot_name = &model.name;
    let fingerprint = proc_macro2::Literal::u64_unsuffixed(model_fingerprint(model));
    let joint_names = model.joint_names();
    let doc = format!(
        " Dynamics of `{}` ({} joints: {}), generated by flexjoint from its robot description. Do not edit.",
        model.name,
        model.dof(),
        emit::one_line(&joint_names.join(", "))
    );
    let tokens = quote! {
        #[doc = #doc]
        #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::too_many_arguments, clippy::unreadable_literal, clippy::neg_multiply, clippy::let_and_return)]
        pub mod #module {
            /// Number of joints.
            pub const DOF: usize = #n;
            /// Joint names, in model order (depth-first from the root).
            pub const JOINT_NAMES: [&str; #n] = [#(#joint_names),*];
            /// [`model_fingerprint`](https://docs.rs/flexjoint-codegen) of the model this code was generated from.
            pub const MODEL_FINGERPRINT: u64 = #fingerprint;
            /// The robot, as a type implementing flexjoint's traits.
            #[derive(Debug, Clone, Copy, Default)]
            pub struct Robot;
            impl #support::RigidDynamics<#n> for Robot {
                fn name(&self) -> &str { #robot_name }
                fn joint_names(&self) -> [&str; #n] { JOINT_NAMES }
                // Always inlined: a call with a constant quantity (every typed method of a
                // view such as a joint pair) folds to the one emitted function.
                #[inline(always)]
                fn evaluate(&self, quantity: #support::QuantityKind, args: &[&[f64; #n]], out: &mut [f64]) -> Result<(), #support::EvalError> {
                    use #support::QuantityKind as K;
                    match (quantity, args) {
                        #(#eval_arms)*
                        _ => Err(#support::not_evaluated(quantity, args, out)),
                    }
                }
                #provides
                #(#trait_fns)*
            }
            #(#fns)*
            #law_stage_items
            #solve
            #elastic
            #transfer
        }
    };
    Ok((tokens, stats))
}

/// A generated file holding the modules of several robots, formatted, and the macro
/// `for_each_builtin_robot!(m)` that invokes `m!(module, DOF)` for each of them.
pub fn robots_file(models: &[RobotModel], opts: &EmitOptions) -> Result<String, GenerateError> {
    let mut items = Vec::new();
    let mut entries = Vec::new();
    for m in models {
        items.push(robot_module(m, opts)?.0);
        let id = module_ident(&m.name)?;
        let n = emit::int(m.dof());
        entries.push(quote!($m!(#id, #n);));
    }
    emit::format_file(quote! {
        #(#items)*
        /// Invokes `$m!(module, DOF)` for every built-in robot.
        #[macro_export]
        macro_rules! for_each_builtin_robot {
            ($m:ident) => { #(#entries)* };
        }
    })
}

/// A hash of everything in a model that the generated code depends on (not its paths):
/// lets a user of generated code detect that the description changed since generation.
pub fn model_fingerprint(model: &RobotModel) -> u64 {
    let text = format!("{:?}|{:?}|{:?}", model.joints, model.gravity, model.transmissions);
    // FNV-1a, 64 bit: stable across platforms and Rust versions.
    text.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}
