//! `flexjoint generate`: a standalone crate with a robot's generated dynamics.

use crate::CliError;
use crate::args::RobotArg;
use crate::console::note;
use crate::output::OutputDir;
use clap::Args;
use std::path::PathBuf;

/// The flags of `generate`.
#[derive(Args, Debug, Clone)]
pub struct GenerateArgs {
    #[command(flatten)]
    pub robot: RobotArg,
    /// Output folder (refused when not empty, unless --force).
    #[arg(long)]
    pub out: PathBuf,
    /// Write into a non-empty output folder: files flexjoint wrote there before are
    /// replaced or removed, nothing else is touched.
    #[arg(long)]
    pub force: bool,
    /// How the crate depends on flexjoint-generated: a version (`0.1`) or an inline TOML
    /// table body (`git = "…"`); default: a path to this checkout's generated/.
    #[arg(long)]
    pub support_dependency: Option<String>,
    /// The package name (default `<robot>-dynamics`).
    #[arg(long)]
    pub name: Option<String>,
}

pub fn run(a: &GenerateArgs) -> Result<(), CliError> {
    let model = &a.robot.load()?;
    let (out, force, support, name) = (&a.out, a.force, a.support_dependency.as_deref(), a.name.as_deref());
    use flexjoint_codegen::scaffold::Support;
    let support = match support {
        Some(text) => Support::parse(text)?,
        None => {
            let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../generated");
            Support::Path(p.canonicalize().unwrap_or(p))
        }
    };
    let protect: Vec<&std::path::Path> = std::iter::once(&model.urdf_path)
        .chain(&model.table_path)
        .filter_map(|p| p.parent())
        .collect();
    let mut dir = OutputDir::create(out, force, &protect)?;
    let t = std::time::Instant::now();
    let files = flexjoint_codegen::scaffold::standalone_crate(model, &support, name)?;
    let seconds = t.elapsed().as_secs_f64();
    for (rel, text) in &files {
        dir.write(&rel.to_string_lossy(), text.as_bytes())?;
    }
    dir.commit()?;
    let lines = files
        .iter()
        .find(|(p, _)| p.ends_with("lib.rs"))
        .map_or(0, |(_, t)| t.lines().count());
    note(&format!(
        "wrote the crate for '{}' to {} (generated in {seconds:.3} s, src/lib.rs {lines} lines)",
        model.name,
        out.display()
    ));
    Ok(())
}
