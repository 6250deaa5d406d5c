//! The table constants and the `ElasticDynamics` impl of a robot with a transmission table.

use crate::emit;
use crate::model::RobotModel;
use proc_macro2::TokenStream;
use quote::quote;

/// Table constants and the `ElasticDynamics` impl, for a robot with a transmission table.
pub(super) fn elastic_impl(model: &RobotModel, support: &TokenStream) -> TokenStream {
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
    let wc = arr(&|t| t.current_bandwidth());
    let counts = arr(&|t| t.encoder_resolution());
    let limit = {
        let v = model
            .motor_torque_limits()
            .unwrap_or_default()
            .into_iter()
            .map(emit::float);
        quote!([#(#v),*])
    };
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
        /// The largest motor torque [N m] at the motor shaft: the table's `torque_max`, else
        /// the URDF's effort / k_r; ∞ for none.
        pub const MOTOR_TORQUE_LIMIT: [f64; #n] = #limit;
        /// ω_c [rad/s]: the current loop's bandwidth.
        pub const CURRENT_BANDWIDTH: [f64; #n] = #wc;
        /// Motor encoder counts per motor revolution.
        pub const ENCODER_COUNTS: [f64; #n] = #counts;
        /// The table as the laws read it.
        pub const DRIVE: #support::Drive<#n> = #support::Drive {
            gear_ratio: GEAR_RATIO,
            rotor_inertia: ROTOR_INERTIA,
            stiffness: STIFFNESS,
            transmission_damping: TRANSMISSION_DAMPING,
            link_damping: LINK_DAMPING,
            motor_damping: MOTOR_DAMPING,
            torque_constant: TORQUE_CONSTANT,
            friction_max: FRICTION_MAX,
            friction_speed: FRICTION_SPEED,
            motor_torque_limit: MOTOR_TORQUE_LIMIT,
            current_bandwidth: CURRENT_BANDWIDTH,
            encoder_counts: ENCODER_COUNTS,
        };
        impl #support::ElasticDynamics<#n> for Robot {
            #[inline]
            fn drive(&self) -> &#support::Drive<#n> { &DRIVE }
            #[inline]
            fn transfer_pair(&self, q: &[f64; #n], i: usize, j: usize, theta: bool) -> Option<#support::TransferCoefficients> {
                transfer_pair(q, i, j, theta)
            }
            #[inline]
            fn decoupler_pair(&self, q: &[f64; #n], i: usize, j: usize, structure: #support::DecouplerStructure) -> Option<#support::DecouplerCoefficients> {
                decoupler_pair(q, i, j, structure)
            }
        }
    }
}
