//! An FMI 2.0 co-simulation FMU of a flexjoint plant (docs/fmu.md).
//!
//! The shared library is the same for every robot: at `fmi2Instantiate` it reads the
//! description (`robot.urdf`, `transmissions.toml`) and [`description::CONFIG_FILE`] from the
//! FMU's `resources/`, derives the dynamics on the run-time backend and integrates the plant
//! model (`Plant`, the same equations as `flexjoint simulate`) with RK4 inside `fmi2DoStep`.
//! `flexjoint fmu` packs it with the model description this crate writes.

pub mod description;
mod ffi;
pub mod instance;
pub mod variables;

pub use description::{Config, model_description};
pub use instance::{FmuError, Instance};
pub use variables::{Role, Variable, variables};

/// The library's file name as cargo builds it for this platform (`libflexjoint_fmu.so`).
pub fn library_file() -> String {
    format!(
        "{}flexjoint_fmu{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    )
}

/// The FMI 2.0 platform folder under `binaries/` for this build, `None` where FMI names none.
pub fn platform() -> Option<&'static str> {
    match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86_64" | "aarch64") => Some("linux64"),
        ("linux", "x86") => Some("linux32"),
        ("macos", _) => Some("darwin64"),
        ("windows", "x86_64") => Some("win64"),
        ("windows", "x86") => Some("win32"),
        _ => None,
    }
}
