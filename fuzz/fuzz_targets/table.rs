//! The transmission-table reader on arbitrary text, attached to a fixed two-joint URDF:
//! an error is fine, a panic is not, and an accepted table has only finite, bounded values.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

const URDF: &str = include_str!("../../robot-descriptions/scara2/robot.urdf");

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let result = flexjoint_codegen::RobotModel::from_sources(
        Path::new("robot.urdf"),
        URDF,
        Some((Path::new("fuzz.toml"), &text)),
    );
    if let Ok(model) = result {
        for t in model.transmissions.iter().flatten() {
            assert!(t.reflected_rotor_inertia().is_finite() && t.reflected_motor_damping().is_finite());
        }
        assert!(model.gravity.iter().all(|g| g.is_finite()));
    }
});
