//! flexjoint's runtime: numeric reference algorithms, plants, integrators, simulation and
//! control on top of the generated dynamics.

pub mod cabinet;
pub mod control;
pub mod crba;
pub mod csv;
pub mod decouple;
pub mod dynamics;
pub mod experiment;
pub mod failure;
pub mod feedforward;
pub mod integrate;
pub mod kinematics;
pub mod lti;
pub mod metrics;
pub mod outer;
pub mod pair;
pub mod pid;
pub mod plant;
pub mod program;
pub mod rnea;
pub mod sample;
pub mod sim;
pub mod trajectory;
pub mod tune;

pub use flexjoint_generated::{
    DecouplerCoefficients, DecouplerStructure, ElasticDynamics, EvalError, Layout, ProperFraction, QuantityKind,
    RigidDynamics, check_shape, not_evaluated, write_outputs,
};
