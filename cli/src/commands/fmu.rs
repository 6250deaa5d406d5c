//! `flexjoint fmu`: an FMI 2.0 co-simulation FMU of a robot's plant (docs/fmu.md). The
//! archive holds the prebuilt library of `flexjoint-fmu` (built with the CLI), the
//! description as the library reads it, and the model description `flexjoint_fmu` writes.

use crate::CliError;
use crate::args::RobotArg;
use crate::console::{escape, note};
use crate::output;
use crate::robot::{Backend, BackendChoice, RobotCommand, dispatch};
use crate::zip::{Entry, archive};
use clap::Args;
use flexjoint_codegen::RobotModel;
use flexjoint_fmu::Config;
use flexjoint_generated::{ElasticDynamics, RigidDynamics};
use flexjoint_runtime::lti::StateSpace;
use flexjoint_runtime::plant::Model;
use std::path::{Path, PathBuf};

/// The flags of `fmu`.
#[derive(Args, Debug, Clone)]
pub struct FmuArgs {
    #[command(flatten)]
    pub robot: RobotArg,
    /// The plant model inside the FMU.
    #[arg(long, value_enum)]
    pub plant: Model,
    /// The FMU file to write (conventionally `NAME.fmu`).
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an existing --out file.
    #[arg(long)]
    pub force: bool,
    /// The default of the FMU's `step_size` parameter, the longest RK4 step inside a
    /// communication step [s] (default: 0.25 ms, shortened to 1/|λ| of the fastest mode of
    /// the linearized model at q = 0, rounded down to 1, 2 or 5 × 10ᵏ).
    #[arg(long, value_parser = crate::numbers::positive)]
    pub step_size: Option<f64>,
    /// The FMU library to pack (default: the one built beside this executable).
    #[arg(long)]
    pub library: Option<PathBuf>,
}

/// The step `simulate` takes by default (1 kHz, 4 RK4 steps a period) [s].
const DEFAULT_STEP: f64 = 2.5e-4;

/// The largest library packed [bytes].
const MAX_LIBRARY_BYTES: u64 = 512 << 20;

/// The longest RK4 step of the elastic plant: 1/|λ| of its fastest linearized mode at q = 0.
struct FastestMode;

impl RobotCommand for FastestMode {
    type Output = Option<f64>;
    fn elastic<R: ElasticDynamics<N>, const N: usize>(self, robot: &R, _: Backend) -> Result<Option<f64>, CliError> {
        let ss = StateSpace::of_robot(robot, &[0.0; N])
            .map_err(|e| CliError::Usage(format!("linearizing at q = 0: {e}")))?;
        let eig = flexjoint_runtime::decouple::axes::eigenvalues(ss.a.clone());
        Ok(eig.and_then(|l| l.iter().map(|z| z.norm()).reduce(f64::max)))
    }
    fn rigid<R: RigidDynamics<N>, const N: usize>(self, _: &R, _: Backend) -> Result<Option<f64>, CliError> {
        Ok(None)
    }
}

/// The largest of 1, 2, 5 × 10ᵏ at most `x`.
fn round_down_125(x: f64) -> f64 {
    let decade = 10f64.powf(x.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * decade)
        .find(|v| *v <= x * (1.0 + 1e-12))
        .unwrap_or(decade)
}

/// The FMU library: `--library`, else the newer of the one beside the executable (`cargo
/// build -p flexjoint-fmu`) and the one in its `deps/` (built with the CLI, as a dependency).
fn library(given: &Option<PathBuf>) -> Result<PathBuf, CliError> {
    if let Some(p) = given {
        return Ok(p.clone());
    }
    let file = flexjoint_fmu::library_file();
    let exe = std::env::current_exe().map_err(|e| CliError::Usage(format!("locating this executable: {e}")))?;
    let dir = exe.parent().unwrap_or(Path::new("."));
    let candidates = [dir.join(&file), dir.join("deps").join(&file)];
    let modified = |p: &PathBuf| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    let found = candidates.iter().filter(|p| p.is_file()).max_by_key(|p| modified(p));
    found.cloned().ok_or_else(|| {
        CliError::Usage(format!(
            "the FMU library {file} is not beside {} (nor in its deps/); build it with `cargo build --release -p flexjoint-fmu` and pass --library target/release/{file}",
            exe.display()
        ))
    })
}

fn read(path: &Path, max: u64) -> Result<Vec<u8>, CliError> {
    Ok(flexjoint_codegen::model::read_bounded(path, max)?)
}

/// A C identifier from the robot's name (the FMU's modelIdentifier names its library).
pub fn model_identifier(name: &str) -> String {
    let mut id: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if !id.starts_with(|c: char| c.is_ascii_alphabetic()) {
        id.insert_str(0, "fmu_");
    }
    id
}

/// The GUID: a digest of the model, the plant and the step, in the 8-4-4-4-12 form.
fn guid(model: &RobotModel, plant: Model, step: f64) -> String {
    let f = flexjoint_codegen::generate::model_fingerprint(model);
    let text = format!("{f:016x}|{}|{step:e}|{}", plant.as_str(), env!("CARGO_PKG_VERSION"));
    let g = text.bytes().fold(0x6c62_272e_07bb_0142u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    let h = format!("{f:016x}{g:016x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    )
}

pub fn run(a: &FmuArgs) -> Result<(), CliError> {
    let model = a.robot.load()?;
    if a.plant != Model::Rigid && model.transmissions.is_none() {
        return Err(CliError::NoTable {
            robot: model.name.clone(),
            needs: "an elastic plant needs one (or use --plant rigid)",
        });
    }
    let Some(platform) = flexjoint_fmu::platform() else {
        return Err(CliError::Usage(format!(
            "FMI 2.0 names no binaries/ folder for {} on {}",
            std::env::consts::OS,
            std::env::consts::ARCH
        )));
    };
    let lib_path = library(&a.library)?;
    let step = match (a.step_size, a.plant) {
        (Some(s), _) => s,
        (None, Model::Rigid) => DEFAULT_STEP,
        (None, _) => match dispatch(&model, BackendChoice::Auto, FastestMode)? {
            Some(l) if l > 0.0 && l.is_finite() => DEFAULT_STEP.min(round_down_125(1.0 / l)),
            _ => DEFAULT_STEP,
        },
    };
    let id = model_identifier(&model.name);
    let config = Config {
        guid: guid(&model, a.plant, step),
        plant: a.plant.as_str().into(),
        step_size: step,
        robot: model.name.clone(),
    };
    let tool = format!("flexjoint {}", env!("CARGO_PKG_VERSION"));
    let description = flexjoint_fmu::model_description(&model, a.plant, &id, &config, &tool);
    let urdf = read(&model.urdf_path, flexjoint_fmu::description::MAX_URDF_BYTES)?;
    // The table also for a rigid plant: it may set the gravity vector.
    let table = match &model.table_path {
        Some(p) => Some(read(p, flexjoint_fmu::description::MAX_TABLE_BYTES)?),
        None => None,
    };
    let lib = read(&lib_path, MAX_LIBRARY_BYTES)?;
    let binary = format!("binaries/{platform}/{id}{}", std::env::consts::DLL_SUFFIX);
    let config_text = config.to_toml();
    let config_name = format!("resources/{}", flexjoint_fmu::description::CONFIG_FILE);
    let table_name = format!("resources/{}", flexjoint_codegen::model::TABLE_FILE);
    let urdf_name = format!("resources/{}", flexjoint_codegen::model::URDF_FILE);
    let mut entries = vec![
        Entry {
            name: "modelDescription.xml",
            data: description.as_bytes(),
            mode: 0o644,
        },
        Entry {
            name: &binary,
            data: &lib,
            mode: 0o755,
        },
        Entry {
            name: &config_name,
            data: config_text.as_bytes(),
            mode: 0o644,
        },
        Entry {
            name: &urdf_name,
            data: &urdf,
            mode: 0o644,
        },
    ];
    if let Some(t) = &table {
        entries.push(Entry {
            name: &table_name,
            data: t,
            mode: 0o644,
        });
    }
    let bytes = archive(&entries).map_err(|e| CliError::Usage(e.to_string()))?;
    output::write_file(&a.out, &bytes, a.force)?;
    let inputs = model.dof();
    note(&format!(
        "wrote {} (FMI 2.0 co-simulation, {} plant of '{}': {inputs} inputs tau, {} outputs, RK4 steps ≤ {step:e} s)",
        a.out.display(),
        a.plant.as_str(),
        escape(&model.name),
        4 * inputs
    ));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_round_down_to_1_2_5_and_identifiers_are_c_names() {
        let cases = [(1.59e-5, 1e-5), (2.0e-4, 2e-4), (4.99e-3, 2e-3), (7.0, 5.0), (1.0, 1.0)];
        for (x, want) in cases {
            assert!(
                (round_down_125(x) - want).abs() < 1e-15 * want,
                "{x} -> {}",
                round_down_125(x)
            );
        }
        assert_eq!(model_identifier("ur5"), "ur5");
        assert_eq!(model_identifier("my-arm.v2"), "my_arm_v2");
        assert_eq!(model_identifier("6axis"), "fmu_6axis");
    }

    #[test]
    fn the_plant_names_in_files_are_the_command_line_s() {
        use clap::ValueEnum;
        for m in Model::ALL {
            let name = m.to_possible_value().map(|v| v.get_name().to_string());
            assert_eq!(name.as_deref(), Some(m.as_str()));
            assert_eq!(Model::from_name(m.as_str()), Some(m));
        }
        assert_eq!(Model::value_variants().len(), Model::ALL.len());
        assert_eq!(Model::from_name("ejm"), Some(Model::Industrial));
    }
}
