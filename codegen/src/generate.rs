//! A robot's generated module: one function per quantity, and the trait impls.

use crate::dynamics::{DeriveOptions, RigidDynamics};

/// Expansion limits tried by the generator (see [`crate::sym::Pool::expand_limit`]).
pub const EXPAND_LIMITS: [usize; 2] = [1, 8];
use crate::emit::{self, Arg, EmitOptions, FnSpec, Shape};
use crate::lower::Program;
use crate::model::RobotModel;
use crate::sym::Id;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

/// What one generated function computes.
struct Quantity {
    name: &'static str,
    doc: &'static str,
    orders: u8,
    shape: Shape,
    roots: Vec<Id>,
}

fn flat(m: &[Vec<Id>]) -> Vec<Id> {
    m.iter().flatten().copied().collect()
}

fn quantities(d: &RigidDynamics) -> Vec<Quantity> {
    let n = d.dof;
    let mut q = vec![
        Quantity {
            name: "mass_matrix",
            doc: "M(q), the joint-space inertia of (2.10) (Σ mᵢ J_Lᵢᵀ J_Lᵢ + J_Aᵢᵀ Rᵢ Iᵢ Rᵢᵀ J_Aᵢ), by the composite-rigid-body recursion; symmetric.",
            orders: 1,
            shape: Shape::Matrix(n, n),
            roots: flat(&d.mass_matrix),
        },
        Quantity {
            name: "christoffel",
            doc: "Christoffel symbols of the first kind (2.22), `[i][j][k]` = c_ijk = ½(∂m_ij/∂q_k + ∂m_ik/∂q_j − ∂m_jk/∂q_i); c_ijk = c_ikj.",
            orders: 1,
            shape: Shape::Tensor3(n),
            roots: d.christoffel.iter().flat_map(|p| p.iter().flatten().copied()).collect(),
        },
        Quantity {
            name: "coriolis_matrix",
            doc: "C(q, q̇) (2.22): C_ij = Σ_k c_ijk q̇_k, so that Ṁ − 2C is skew-symmetric.",
            orders: 2,
            shape: Shape::Matrix(n, n),
            roots: flat(&d.coriolis_matrix),
        },
        Quantity {
            name: "gravity_torque",
            doc: "g(q) = ∂U/∂q (2.23), by the Newton–Euler recursion at rest.",
            orders: 1,
            shape: Shape::Vector(n),
            roots: d.gravity_torque.clone(),
        },
        Quantity {
            name: "potential_energy",
            doc: "U(q) = −Σ mᵢ g₀ᵀ x_cᵢ.",
            orders: 1,
            shape: Shape::Scalar,
            roots: vec![d.potential_energy],
        },
        Quantity {
            name: "nonlinear_effects",
            doc: "n(q, q̇) = C(q, q̇) q̇ + g(q), by the Newton–Euler recursion with q̈ = 0.",
            orders: 2,
            shape: Shape::Vector(n),
            roots: d.nonlinear_effects.clone(),
        },
    ];
    if !d.mass_matrix_dot.is_empty() {
        q.extend([
            Quantity {
                name: "mass_matrix_dot",
                doc: "Ṁ(q, q̇) = dM/dt.",
                orders: 2,
                shape: Shape::Matrix(n, n),
                roots: flat(&d.mass_matrix_dot),
            },
            Quantity {
                name: "mass_matrix_ddot",
                doc: "M̈(q, q̇, q̈) = d²M/dt².",
                orders: 3,
                shape: Shape::Matrix(n, n),
                roots: flat(&d.mass_matrix_ddot),
            },
            Quantity {
                name: "nonlinear_effects_dot",
                doc: "ṅ(q, q̇, q̈) = dn/dt.",
                orders: 3,
                shape: Shape::Vector(n),
                roots: d.nonlinear_effects_dot.clone(),
            },
            Quantity {
                name: "nonlinear_effects_ddot",
                doc: "n̈(q, q̇, q̈, q⁽³⁾) = d²n/dt².",
                orders: 4,
                shape: Shape::Vector(n),
                roots: d.nonlinear_effects_ddot.clone(),
            },
        ]);
    }
    q
}

/// Statistics of a generated module.
#[derive(Debug, Clone, Default)]
pub struct ModuleStats {
    /// (function, statements, flops)
    pub functions: Vec<(String, usize, usize)>,
}

/// Checks that a robot name can be a Rust module name.
pub fn module_ident(name: &str) -> Result<proc_macro2::Ident, String> {
    syn::parse_str::<proc_macro2::Ident>(name)
        .ok()
        .filter(|_| !name.starts_with("r#"))
        .ok_or_else(|| format!("robot name '{name}' is not a valid Rust module name (use letters, digits and _)"))
}

/// The `pub mod <robot> { … }` item for a model.
pub fn robot_module(model: &RobotModel, opts: &EmitOptions) -> Result<(TokenStream, ModuleStats), String> {
    let module = module_ident(&model.name)?;
    // Expanding products of sums reaches sin/cos normal forms (short for small robots)
    // but repeats shared factors (long for large ones): keep the cheaper of the two.
    let lowered = EXPAND_LIMITS
        .iter()
        .map(|&expand_limit| -> Result<_, String> {
            let d = RigidDynamics::derive_with(
                model,
                DeriveOptions {
                    expand_limit,
                    ..DeriveOptions::default()
                },
            )
            .map_err(|e| e.to_string())?;
            let progs: Vec<(Quantity, Program)> = quantities(&d)
                .into_iter()
                .map(|q| {
                    let p = Program::lower(&d.pool, &q.roots);
                    (q, p)
                })
                .collect();
            let flops: usize = progs.iter().map(|(_, p)| p.flops()).sum();
            Ok((flops, progs))
        })
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .min_by_key(|(flops, _)| *flops)
        .map(|(_, progs)| progs)
        .ok_or("no expansion setting")?;
    let n = emit::int(model.dof());
    let support = &opts.support;
    let mut fns = Vec::new();
    let mut stats = ModuleStats::default();
    let mut trait_fns = Vec::new();
    for (qty, program) in lowered {
        stats
            .functions
            .push((qty.name.to_string(), program.stmts.len(), program.flops()));
        let args: Vec<Arg> = (0..qty.orders)
            .map(|order| Arg::Joints {
                order,
                dof: model.dof(),
            })
            .collect();
        let spec = FnSpec {
            name: qty.name.to_string(),
            doc: qty.doc.to_string(),
            args,
            shape: qty.shape,
            program,
        };
        fns.push(emit::function(&spec, opts));
        let name = format_ident!("{}", qty.name);
        let params: Vec<_> = (0..qty.orders)
            .map(|o| format_ident!("{}", emit::ARG_NAMES[o as usize]))
            .collect();
        let ret = qty.shape.ty();
        trait_fns.push(quote! {
            #[inline]
            fn #name(#(#params: &[f64; #n]),*) -> #ret { #name(#(#params),*) }
        });
    }
    let solve = crate::solve::solve_mass_matrix(model.dof());
    trait_fns.push(quote! {
        #[inline]
        fn solve_mass_matrix(m: &[[f64; #n]; #n], b: &[f64; #n]) -> Option<[f64; #n]> { solve_mass_matrix(m, b) }
    });
    let elastic = elastic_impl(model, support);
    let transfer = transfer_items(model, opts)?;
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
                const NAME: &'static str = #robot_name;
                const JOINT_NAMES: [&'static str; #n] = JOINT_NAMES;
                #(#trait_fns)*
            }
            #(#fns)*
            #solve
            #elastic
            #transfer
        }
    };
    Ok((tokens, stats))
}

/// A generated file holding the modules of several robots, formatted, and the macro
/// `for_each_builtin_robot!(m)` that invokes `m!(module, DOF)` for each of them.
pub fn robots_file(models: &[RobotModel], opts: &EmitOptions) -> Result<String, String> {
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

/// Table constants and the `ElasticDynamics` impl, for a robot with a transmission table.
fn elastic_impl(model: &RobotModel, support: &TokenStream) -> TokenStream {
    let Some(ts) = &model.transmissions else {
        return TokenStream::new();
    };
    let n = emit::int(model.dof());
    let arr = |f: &dyn Fn(&crate::Transmission) -> f64| {
        let v = ts.iter().map(|t| emit::float(f(t)));
        quote!([#(#v),*])
    };
    let gear = arr(&|t| t.gear_ratio);
    let b = arr(&|t| t.reflected_rotor_inertia());
    let k = arr(&|t| t.stiffness);
    let dml = arr(&|t| t.transmission_damping);
    let dl = arr(&|t| t.link_damping);
    let dm = arr(&|t| t.reflected_motor_damping());
    let kt = arr(&|t| t.torque_constant);
    let fmax = arr(&|t| t.friction_max);
    let wf = arr(&|t| t.friction_speed);
    quote! {
        /// Gear ratios k_r.
        pub const GEAR_RATIO: [f64; #n] = #gear;
        /// B = diag(I_m k_r²) (2.29), link side.
        pub const ROTOR_INERTIA: [f64; #n] = #b;
        /// K, link side.
        pub const STIFFNESS: [f64; #n] = #k;
        /// D_ml, on θ̇ − q̇.
        pub const TRANSMISSION_DAMPING: [f64; #n] = #dml;
        /// D_l, on q̇.
        pub const LINK_DAMPING: [f64; #n] = #dl;
        /// D_m = d_m k_r², link side.
        pub const MOTOR_DAMPING: [f64; #n] = #dm;
        /// K_t [N m/A].
        pub const TORQUE_CONSTANT: [f64; #n] = #kt;
        /// f_max [N m] at the motor shaft (5.2).
        pub const FRICTION_MAX: [f64; #n] = #fmax;
        /// ω_f [rad/s] at the motor shaft (5.2).
        pub const FRICTION_SPEED: [f64; #n] = #wf;
        impl #support::ElasticDynamics<#n> for Robot {
            const GEAR_RATIO: [f64; #n] = GEAR_RATIO;
            const ROTOR_INERTIA: [f64; #n] = ROTOR_INERTIA;
            const STIFFNESS: [f64; #n] = STIFFNESS;
            const TRANSMISSION_DAMPING: [f64; #n] = TRANSMISSION_DAMPING;
            const LINK_DAMPING: [f64; #n] = LINK_DAMPING;
            const MOTOR_DAMPING: [f64; #n] = MOTOR_DAMPING;
            const TORQUE_CONSTANT: [f64; #n] = TORQUE_CONSTANT;
            const FRICTION_MAX: [f64; #n] = FRICTION_MAX;
            const FRICTION_SPEED: [f64; #n] = FRICTION_SPEED;
        }
    }
}

/// Closed-form 2×2 transfer functions (SPEC-NOTES §4) for every pair of joints of a robot
/// with a table, as functions of q (the other joints locked) and of (m_ii, m_ij, m_jj).
fn transfer_items(model: &RobotModel, opts: &EmitOptions) -> Result<TokenStream, String> {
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
            let pt = crate::transfer::PairTransfer::derive([&ts[i], &ts[j]])
                .map_err(|e| format!("robot '{}', joints {i}, {j}: {e}", model.name))?;
            for (label, form) in [("q", &pt.q), ("theta", &pt.theta)] {
                let d = form.den.len();
                let k = form.num[0][0].len();
                let mut roots: Vec<Id> = form.den.clone();
                for row in &form.num {
                    for num in row {
                        roots.extend(num.iter().copied());
                    }
                }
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
