//! flexjoint's runtime: numeric reference algorithms, simulation and control on top
//! of the generated dynamics.

pub mod crba;
pub mod kinematics;
pub mod rnea;

pub use flexjoint_generated::RigidDynamics;
