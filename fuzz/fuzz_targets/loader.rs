//! The URDF + transmission-table loader on arbitrary bytes: an error is fine, a panic is not.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    // One input holds both files, split at the first NUL byte.
    let text = String::from_utf8_lossy(data);
    let (urdf, table) = match text.split_once('\0') {
        Some((u, t)) => (u.to_string(), Some(t.to_string())),
        None => (text.to_string(), None),
    };
    let result = flexjoint_codegen::RobotModel::from_sources(
        Path::new("fuzz.urdf"),
        &urdf,
        table.as_deref().map(|t| (Path::new("fuzz.toml"), t)),
    );
    if let Ok(model) = result {
        // A valid model must also derive and evaluate without panicking.
        if model.dof() <= 3
            && let Ok(d) = flexjoint_codegen::dynamics::RigidDynamics::derive(&model)
        {
            let q = vec![0.3; model.dof()];
            let orders: [&[f64]; 1] = [&q];
            let _ = d.pool.eval(&d.gravity_torque, &flexjoint_codegen::dynamics::joint_env(&orders));
        }
    }
});
