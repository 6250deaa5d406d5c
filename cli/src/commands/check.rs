//! `flexjoint check`: a human-readable summary of a validated model.

use crate::args::RobotArg;
use crate::{CliError, console};
use clap::Args;
use flexjoint_codegen::RobotModel;
use std::fmt::Write;

/// The flags of `check`.
#[derive(Args, Debug, Clone)]
pub struct CheckArgs {
    #[command(flatten)]
    pub robot: RobotArg,
}

pub fn run(a: &CheckArgs) -> Result<(), CliError> {
    console::print(&summary(&a.robot.load()?))
}

/// A name in a Markdown table cell: `|` would end the cell.
fn cell(name: &str) -> String {
    name.replace('|', "\\|")
}

pub fn summary(m: &RobotModel) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "robot {} ({} joints) — {}", m.name, m.dof(), m.urdf_path.display());
    if let Some(t) = &m.table_path {
        let _ = writeln!(s, "transmission table: {}", t.display());
    } else {
        let _ = writeln!(s, "transmission table: none (rigid model)");
    }
    let g = m.gravity;
    let _ = writeln!(s, "gravity: [{}, {}, {}] m/s²", g.x, g.y, g.z);
    if !m.ground_links.is_empty() {
        let _ = writeln!(s, "fixed to the base: {}", m.ground_links.join(", "));
    }
    let _ = writeln!(
        s,
        "\n| # | joint | type | parent | axis | limits | mass [kg] | COM [m] | links |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    for (i, j) in m.joints.iter().enumerate() {
        let parent = j.parent.map_or("base".to_string(), |p| cell(&m.joints[p].name));
        let limits = j.limits.map_or("-".to_string(), |(lo, hi)| format!("[{lo}, {hi}]"));
        let a = j.axis;
        let c = j.body.com;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | [{:.4}, {:.4}, {:.4}] | {} | {:.6} | [{:.6}, {:.6}, {:.6}] | {} |",
            i + 1,
            cell(&j.name),
            j.kind.as_str(),
            parent,
            a.x,
            a.y,
            a.z,
            limits,
            j.body.mass,
            c.x,
            c.y,
            c.z,
            cell(&j.links.join(", "))
        );
    }
    if let Some(ts) = &m.transmissions {
        let _ = writeln!(
            s,
            "\n| joint | k_r | I_m | K | D_ml | D_l | d_m | K_t | f_max | ω_f | B = I_m k_r² |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
        for (j, t) in m.joints.iter().zip(ts) {
            let _ = writeln!(
                s,
                "| {} | {} | {:e} | {:e} | {} | {} | {:e} | {} | {} | {} | {:.6} |",
                cell(&j.name),
                t.gear_ratio,
                t.rotor_inertia,
                t.stiffness,
                t.transmission_damping,
                t.link_damping,
                t.motor_damping,
                t.torque_constant,
                t.friction_max,
                t.friction_speed,
                t.reflected_rotor_inertia()
            );
        }
    }
    s
}
