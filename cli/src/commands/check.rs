//! `flexjoint check`: a validated model's summary (joints, bodies, transmissions), in the
//! output convention of `crate::format` (default a Markdown table).

use crate::CliError;
use crate::args::RobotArg;
use crate::format::{Format, FormatArgs, emit};
use clap::Args;
use flexjoint_codegen::Coordinate;
use flexjoint_codegen::RobotModel;
use serde_json::{Value, json};

/// The flags of `check`.
#[derive(Args, Debug, Clone)]
pub struct CheckArgs {
    #[command(flatten)]
    pub robot: RobotArg,
    #[command(flatten)]
    pub format: FormatArgs,
}

pub fn run(a: &CheckArgs) -> Result<(), CliError> {
    let format = a.format.resolve(Format::Table)?;
    emit(&summary(&a.robot.load()?), format, a.format.pretty)
}

/// The model as a document: files, gravity, one record per joint (with its body) and per
/// transmission.
pub fn summary(m: &RobotModel) -> Value {
    let g = m.gravity;
    let driven = m.joint_names();
    let joints: Vec<Value> = m
        .joints
        .iter()
        .map(|j| {
            // The coordinate's number (the order of --q), or how a mimic joint follows one.
            let (number, follows) = match j.coordinate {
                Coordinate::Driven(k) => (json!(k + 1), json!("driven")),
                Coordinate::Mimic {
                    master,
                    multiplier,
                    offset,
                } => (
                    Value::Null,
                    json!(format!(
                        "{multiplier} · {} + {offset}",
                        driven.get(master).copied().unwrap_or("?")
                    )),
                ),
            };
            let mut r = json!({
                "number": number, "name": j.name, "type": j.kind.as_str(), "position": follows,
                "parent": j.parent.map_or("base", |p| m.joints[p].name.as_str()),
                "axis": [j.axis.x, j.axis.y, j.axis.z], "mass": j.body.mass,
                "com": [j.body.com.x, j.body.com.y, j.body.com.z], "links": j.links,
            });
            if let Some((lo, hi)) = j.limits {
                r["limits"] = json!([lo, hi]);
            }
            r
        })
        .collect();
    let mut doc = json!({
        "inputs": {"robot": m.name},
        "urdf": m.urdf_path.display().to_string(),
        "joint_count": m.dof(),
        "mimic_joint_count": m.joints.len() - m.dof(),
        "gravity": [g.x, g.y, g.z],
        "fixed_to_base": m.ground_links,
        "joints": joints,
        "units": {
            "joint_count": "1", "mimic_joint_count": "1", "gravity": "m/s²", "joints.number": "1", "joints.axis": "1 (unit vector)",
            "joints.mass": "kg", "joints.com": "m", "joints.limits": "rad (m for prismatic)",
        },
    });
    if let Some(t) = &m.table_path {
        doc["table"] = t.display().to_string().into();
    }
    if let Some(ts) = &m.transmissions {
        doc["transmissions"] = m
            .driven_joints()
            .zip(ts)
            .map(|(j, t)| {
                let mut r = json!({
                    "joint": j.name, "gear_ratio": t.gear_ratio, "rotor_inertia": t.rotor_inertia,
                    "stiffness": t.stiffness, "transmission_damping": t.transmission_damping,
                    "link_damping": t.link_damping, "motor_damping": t.motor_damping,
                    "torque_constant": t.torque_constant, "friction_max": t.friction_max,
                    "friction_speed": t.friction_speed, "reflected_rotor_inertia": t.reflected_rotor_inertia(),
                    // The values the industrial loop uses: the table's, or the defaults.
                    "current_bandwidth_hz": t.current_bandwidth_hz.unwrap_or(flexjoint_codegen::table::DEFAULT_CURRENT_BANDWIDTH_HZ),
                    "encoder_counts": t.encoder_resolution(),
                });
                if let Some(tm) = t.torque_max {
                    r["torque_max"] = tm.into();
                }
                r
            })
            .collect();
        for (field, unit) in [
            ("gear_ratio", "1"),
            ("rotor_inertia", "kg m²"),
            ("stiffness", "N m/rad"),
            ("transmission_damping", "N m s/rad"),
            ("link_damping", "N m s/rad"),
            ("motor_damping", "N m s/rad"),
            ("torque_constant", "N m/A"),
            ("friction_max", "N m"),
            ("friction_speed", "rad/s"),
            ("reflected_rotor_inertia", "kg m²"),
            ("torque_max", "N m"),
            ("current_bandwidth_hz", "Hz"),
            ("encoder_counts", "1/rev"),
        ] {
            doc["units"][format!("transmissions.{field}")] = unit.into();
        }
    }
    doc
}
