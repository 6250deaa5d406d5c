//! flexjoint's robot model: a URDF and a transmission table read, checked and turned into a
//! [`RobotModel`], the single input of the generator, the run-time backend and the numeric
//! reference algorithms.

// Loading errors carry file, line, item and value; they are cold and rare, so their size is fine.
#![allow(clippy::result_large_err)]

pub mod error;
pub mod model;
pub mod table;
pub mod text;
pub mod urdf;
pub mod xml_limits;

pub use error::{ErrorKind, ModelError, ModelWarning};
pub use model::{Body, Coordinate, Joint, JointKind, Pose, RobotModel};
pub use table::Transmission;
