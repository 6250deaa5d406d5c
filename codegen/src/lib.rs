//! flexjoint's generator: robot description → validated [`RobotModel`] →
// Loading errors carry file, line, item and value; they are cold and rare, so their size is fine.
#![allow(clippy::result_large_err)]
//! symbolic dynamics → allocation-free Rust.

pub mod error;
pub mod model;
pub mod table;
pub mod urdf;

pub use error::{ErrorKind, ModelError};
pub use model::{Body, Joint, JointKind, Pose, RobotModel, builtin_descriptions_dir, resolve_robot};
pub use table::Transmission;
