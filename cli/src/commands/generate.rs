//! `flexjoint generate`: a standalone crate with a robot's generated dynamics, and the check
//! that a committed crate is still what its description produces.

use crate::CliError;
use crate::args::RobotArg;
use crate::console::{self, note};
use crate::output::{self, OutputDir};
use clap::Args;
use flexjoint_codegen::scaffold::{CrateOptions, Support};
use std::path::{Component, Path, PathBuf};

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
    #[arg(long, conflicts_with_all = ["check", "diff"])]
    pub force: bool,
    /// Write nothing: exit with status 1 and a unified diff on stdout when the crate in --out
    /// is not what the description produces now (status 0 when it is).
    #[arg(long, conflicts_with = "diff")]
    pub check: bool,
    /// Write nothing: print the unified diff between the crate in --out and what the
    /// description produces now (status 0 either way).
    #[arg(long)]
    pub diff: bool,
    /// Depend on flexjoint-generated — a version (`0.1`) or an inline TOML table body
    /// (`git = "…"`, `path = "…"`) — instead of vendoring the interface into the crate
    /// (default: vendored, the crate builds anywhere with no path back into flexjoint; with a
    /// dependency its robot works with flexjoint's runtime).
    #[arg(long)]
    pub support_dependency: Option<String>,
    /// The package name (default `<robot>-dynamics`).
    #[arg(long)]
    pub name: Option<String>,
    /// A member of an enclosing workspace: no `[workspace]` table of its own.
    #[arg(long)]
    pub member: bool,
    /// Add a C interface: `extern "C"` functions for every quantity, the four laws and the
    /// transfer coefficients (`src/c_api.rs`), a header (`include/<robot>.h`), and build the
    /// crate as a static and a shared library as well (with the `std` feature).
    #[arg(long)]
    pub c_api: bool,
}

/// The largest file `--check` reads back (a generated lib.rs of a 24-joint arm is a few MB).
const MAX_COMPARED_BYTES: u64 = 256 << 20;

pub fn run(a: &GenerateArgs) -> Result<(), CliError> {
    let model = &a.robot.load()?;
    let support = match a.support_dependency.as_deref() {
        Some(text) => Support::parse(text)?,
        None => Support::Vendored,
    };
    let options = CrateOptions {
        c_api: a.c_api,
        support,
        package: a.name.as_deref(),
        member: a.member,
        description: description_from(&a.out, model),
    };
    let t = std::time::Instant::now();
    let files = flexjoint_codegen::scaffold::standalone_crate(model, &options)?;
    let seconds = t.elapsed().as_secs_f64();
    if a.check || a.diff {
        return compare(&a.out, &files, a.check);
    }
    let protect: Vec<&Path> = std::iter::once(&model.urdf_path)
        .chain(&model.table_path)
        .filter_map(|p| p.parent())
        .collect();
    let mut dir = OutputDir::create(&a.out, a.force, &protect)?;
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
        a.out.display()
    ));
    Ok(())
}

/// The description folder as a path from the crate's folder (relative when both are
/// relative to the same place or both absolute; else absolute), for the regeneration
/// command the crate prints.
fn description_from(out: &Path, model: &flexjoint_codegen::RobotModel) -> String {
    let desc = model.urdf_path.parent().unwrap_or(Path::new("."));
    let (f, t) = (lexical(out), lexical(desc));
    let (Some(f), Some(t)) = (f, t) else {
        return desc.display().to_string();
    };
    let common = f.iter().zip(&t).take_while(|(a, b)| a == b).count();
    let mut rel = PathBuf::new();
    for _ in common..f.len() {
        rel.push("..");
    }
    for c in &t[common..] {
        rel.push(c);
    }
    if rel.as_os_str().is_empty() {
        ".".into()
    } else {
        rel.display().to_string()
    }
}

/// The absolute form of `p` with `.` and `..` resolved by name (`None` when `..` climbs
/// above the root): what the two paths are compared in.
fn lexical(p: &Path) -> Option<Vec<std::ffi::OsString>> {
    let abs = std::path::absolute(p).ok()?;
    let mut parts: Vec<std::ffi::OsString> = Vec::new();
    for c in abs.components() {
        match c {
            Component::Normal(n) => parts.push(n.to_os_string()),
            Component::ParentDir => {
                parts.pop()?;
            }
            Component::RootDir | Component::CurDir | Component::Prefix(_) => {}
        }
    }
    Some(parts)
}

/// Compares the crate in `out` with `files`; prints the unified diff; with `fail`, a
/// difference is an error (exit status 1).
fn compare(out: &Path, files: &[(PathBuf, String)], fail: bool) -> Result<(), CliError> {
    let rels: Vec<PathBuf> = files.iter().map(|(p, _)| p.clone()).collect();
    let now = output::present(out, &rels, MAX_COMPARED_BYTES)?;
    let mut text = String::new();
    let mut differing = Vec::new();
    for ((rel, new), (_, old)) in files.iter().zip(&now.files) {
        let name = rel.to_string_lossy();
        let old_text = old.as_deref().map(String::from_utf8_lossy);
        if old_text.as_deref() == Some(new.as_str()) {
            continue;
        }
        differing.push(name.to_string());
        let before = old_text.as_deref().unwrap_or("");
        let diff = similar::TextDiff::from_lines(before, new.as_str());
        let old_name = if old.is_some() {
            format!("a/{name}")
        } else {
            "/dev/null".into()
        };
        text += &diff
            .unified_diff()
            .context_radius(3)
            .header(&old_name, &format!("b/{name}"))
            .to_string();
    }
    for rel in &now.stale {
        let name = rel.to_string_lossy();
        differing.push(name.to_string());
        text += &format!("--- a/{name}\n+++ /dev/null\n(written by flexjoint before, no longer produced)\n");
    }
    console::print(&text)?;
    if differing.is_empty() {
        note(&format!("{}: up to date", out.display()));
        Ok(())
    } else if fail {
        Err(CliError::GeneratedCrateDiffers {
            folder: out.to_path_buf(),
            files: differing,
        })
    } else {
        note(&format!("{}: {} files differ", out.display(), differing.len()));
        Ok(())
    }
}
