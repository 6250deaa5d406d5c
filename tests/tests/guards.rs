//! Numerical guards (issue 8): each failure mode gives a clear error, never a panic or garbage.

use flexjoint_cli::robot::builtin_descriptions_dir;
use flexjoint_codegen::RobotModel;
use flexjoint_generated::{ElasticDynamics, LawError, QuantityKind, RigidDynamics};
use flexjoint_runtime::control::Law;
use flexjoint_runtime::dynamics::{Drive, Numeric};
use flexjoint_runtime::outer::PoleError;
use flexjoint_runtime::plant::{Model, Plant, PlantError, State};
use flexjoint_runtime::sim::Failure;
use flexjoint_runtime::sim::{SimConfig, simulate};

/// scara2 with one table change, to reach guards the built-in robots never trigger.
macro_rules! variant {
    ($name:ident, mass_scale = $ms:expr, damping = $d:expr) => {
        #[derive(Default)]
        struct $name;
        impl RigidDynamics<2> for $name {
            fn name(&self) -> &str {
                "variant"
            }
            fn joint_names(&self) -> [&str; 2] {
                S2.joint_names()
            }
            fn evaluate(
                &self,
                quantity: QuantityKind,
                args: &[&[f64; 2]],
                out: &mut [f64],
            ) -> Result<(), flexjoint_generated::EvalError> {
                S2.evaluate(quantity, args, out)?;
                if quantity == QuantityKind::MassMatrix {
                    out.iter_mut().for_each(|v| *v *= $ms);
                }
                Ok(())
            }
        }
        impl ElasticDynamics<2> for $name {
            fn drive(&self) -> &Drive<2> {
                const D: Drive<2> = Drive {
                    transmission_damping: $d,
                    ..flexjoint_generated::scara2::DRIVE
                };
                &D
            }
            fn transfer_pair(
                &self,
                q: &[f64; 2],
                i: usize,
                j: usize,
                theta: bool,
            ) -> Option<flexjoint_generated::TransferCoefficients> {
                S2.transfer_pair(q, i, j, theta)
            }
            fn decoupler_pair(
                &self,
                q: &[f64; 2],
                i: usize,
                j: usize,
                structure: flexjoint_generated::DecouplerStructure,
            ) -> Option<flexjoint_generated::DecouplerCoefficients> {
                S2.decoupler_pair(q, i, j, structure)
            }
        }
    };
}

variant!(
    Massless,
    mass_scale = 0.0,
    damping = flexjoint_generated::scara2::TRANSMISSION_DAMPING
);
variant!(NoTransmissionDamping, mass_scale = 1.0, damping = [0.0, 12.0]);

const S2: flexjoint_generated::scara2::Robot = flexjoint_generated::scara2::Robot;

fn x0() -> State<2> {
    State {
        q: [0.2, 0.4],
        qd: [0.1, -0.1],
        theta: [0.21, 0.39],
        thetad: [0.0, 0.0],
    }
}

#[test]
fn mass_matrix_not_positive_definite_is_an_error() {
    for law in [Law::Elastic, Law::DirectDamped, Law::RelativeDamped, Law::Ejm] {
        let e = law.torque(&Massless, &x0(), |_, _| [0.0; 2], false).unwrap_err();
        assert_eq!(e, LawError::MassMatrixNotPositiveDefinite, "{law:?}");
        assert_eq!(e.to_string(), "M(q) is not positive definite at this configuration");
    }
    let plant = Plant::new(Massless, *S2.drive(), Model::Elastic);
    assert_eq!(
        plant.derivative(&x0(), &[0.0; 2]),
        Err(PlantError::MassMatrixNotPositiveDefinite)
    );
    // The same through the simulation loop: an error naming the time.
    let mut c = |_t: f64, _x: &State<2>| Ok([0.0; 2]);
    let e = simulate(&plant, x0(), &mut c, &SimConfig::default()).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.starts_with("t = 0.000000 s: M(q) is not positive definite (inside the period from this sample: q = ["),
        "{msg}"
    );
    // A model whose links have no mass gives the same through the numeric reference.
    let mut m = RobotModel::load_dir(&builtin_descriptions_dir().join("scara2")).unwrap();
    m.joints
        .iter_mut()
        .for_each(|j| j.body = flexjoint_codegen::Body::massless());
    let plant = Plant::new(Numeric::new(m), *S2.drive(), Model::Rigid);
    assert_eq!(
        plant.derivative(&x0(), &[1.0; 2]),
        Err(PlantError::MassMatrixNotPositiveDefinite)
    );
}

#[test]
fn a_law_that_divides_by_zero_damping_is_an_error() {
    for law in [Law::RelativeDamped, Law::Ejm] {
        let e = law
            .torque(&NoTransmissionDamping, &x0(), |_, _| [0.0; 2], false)
            .unwrap_err();
        assert_eq!(e, LawError::ZeroDamping(0), "{law:?}");
        assert_eq!(e.to_string(), "joint 1: the law divides by a damping that is zero");
    }
    let e = NoTransmissionDamping
        .ejm_law(&[0.0; 2], &[0.0; 2], &[0.0; 2], &[0.0; 2], &[0.0; 2])
        .unwrap_err();
    assert_eq!(e, LawError::ZeroDamping(0));
    // The relative-degree-4 laws do not divide by it and still work.
    assert!(
        Law::Elastic
            .torque(&NoTransmissionDamping, &x0(), |_, _| [0.0; 2], false)
            .is_ok()
    );
}

#[test]
fn non_finite_or_diverging_simulations_stop_with_the_time_and_variable() {
    let plant = Plant::new(S2, *S2.drive(), Model::Elastic);
    let mut nan = |t: f64, _x: &State<2>| Ok(if t > 0.0105 { [0.0, f64::NAN] } else { [0.0; 2] });
    let e = simulate(&plant, x0(), &mut nan, &SimConfig::default()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "t = 0.011000 s: the controller's output u[2] is not finite (NaN)"
    );

    let mut huge = |_t: f64, _x: &State<2>| Ok([1e9, 0.0]);
    let cfg = SimConfig {
        bound: 1e3,
        ..SimConfig::default()
    };
    let e = simulate(&plant, x0(), &mut huge, &cfg).unwrap_err();
    assert_eq!(e.failure, Failure::Diverging { bound: 1e3 }, "{e}");
    assert!(e.to_string().contains("left the bound 1000 (diverging)"), "{e}");
    assert!(e.time > 0.0 && e.time < 1.0, "{e}");

    let mut ok = |_t: f64, _x: &State<2>| Ok([0.0; 2]);
    let mut start = x0();
    start.thetad[1] = f64::INFINITY;
    let e = simulate(&plant, start, &mut ok, &SimConfig::default()).unwrap_err();
    assert_eq!(e.to_string(), "t = 0.000000 s: thetad[2] is not finite (inf)");

    let cfg = SimConfig {
        period: 0.0,
        ..SimConfig::default()
    };
    let e = simulate(&plant, x0(), &mut ok, &cfg).unwrap_err();
    assert_eq!(
        e.failure,
        Failure::InvalidTiming {
            period: 0.0,
            t_end: 1.0
        },
        "{e}"
    );
    assert!(e.to_string().contains("invalid timing"), "{e}");
}

#[test]
fn outer_loop_poles_must_be_stable() {
    let e = flexjoint_runtime::outer::chain_gains(&[-10.0, 3.0, -5.0]).unwrap_err();
    assert_eq!(e, PoleError::Unstable { pole: 3.0 });
    assert!(e.to_string().contains("pole 3 is not a finite negative number"), "{e}");
    let e = flexjoint_runtime::control::FeedbackLinearization::<_, flexjoint_runtime::trajectory::Step<2>, 2>::new(
        S2,
        Law::Elastic,
        &[-1.0, -2.0, -3.0],
        flexjoint_runtime::trajectory::Step {
            from: [0.0; 2],
            to: [1.0; 2],
            t0: 0.0,
        },
    )
    .err()
    .unwrap();
    assert!(matches!(e, PoleError::Count { needed: 4, got: 3, .. }), "{e}");
    assert!(e.to_string().contains("needs 4 poles, got 3"), "{e}");
}
