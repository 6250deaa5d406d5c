//! flexjoint's generator: robot description → validated [`RobotModel`] →
//! symbolic dynamics → allocation-free Rust.

// Loading errors carry file, line, item and value; they are cold and rare, so their size is fine.
#![allow(clippy::result_large_err)]

pub mod dynamics;
pub mod emit;
pub mod error;
pub mod generate;
pub mod lower;
pub mod model;
pub mod scaffold;
pub mod solve;
pub mod sym;
pub mod table;
pub mod transfer;
pub mod urdf;

pub use error::{ErrorKind, ModelError};
pub use model::{Body, Joint, JointKind, Pose, RobotModel, builtin_descriptions_dir, resolve_robot};
pub use table::Transmission;
