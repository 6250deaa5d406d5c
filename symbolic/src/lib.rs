//! flexjoint's symbolic core, shared by the code generator and the run-time backend:
//! a hash-consed expression DAG ([`sym`]), the derivation of the rigid dynamics and of the
//! closed-form transfer functions from a [`flexjoint_model::RobotModel`] ([`dynamics`],
//! [`transfer`]), the lowering of expressions to straight-line programs ([`lower`]) and
//! their allocation-free execution at run time ([`tape`]).

pub mod decoupler;
pub mod dynamics;
pub mod lower;
pub mod sym;
pub mod tape;
pub mod transfer;
