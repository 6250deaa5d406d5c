//! flexjoint's generator: robot description → validated [`RobotModel`] →
//! symbolic dynamics → allocation-free Rust.

// Loading errors carry file, line, item and value; they are cold and rare, so their size is fine.
#![allow(clippy::result_large_err)]

pub mod emit;
mod generate_error;
pub use generate_error::GenerateError;
pub mod c_api;
pub mod generate;
pub mod inline;
pub mod scaffold;
pub mod solve;

pub use flexjoint_symbolic::{decoupler, dynamics, lower, sym, transfer};

pub use flexjoint_model::{
    Body, Coordinate, ErrorKind, Joint, JointKind, ModelError, ModelWarning, Pose, RobotModel, Transmission, error,
    model, table, text, urdf,
};
