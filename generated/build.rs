//! Generates the dynamics of every robot under `robot-descriptions/` into `OUT_DIR`.

fn main() {
    #[cfg(feature = "builtin")]
    builtin::generate();
}

#[cfg(feature = "builtin")]
mod builtin {
    use flexjoint_codegen::emit::EmitOptions;
    use flexjoint_codegen::{RobotModel, generate};
    use std::path::{Path, PathBuf};

    pub fn generate() {
        let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
        let dir = manifest.join("..").join("robot-descriptions");
        // A directory: cargo rescans it, so added or removed robots also trigger a rebuild.
        println!("cargo:rerun-if-changed={}", dir.display());
        let mut models = Vec::new();
        for folder in robot_folders(&dir) {
            for f in ["robot.urdf", "transmissions.toml"] {
                println!("cargo:rerun-if-changed={}", folder.join(f).display());
            }
            match RobotModel::load_dir(&folder) {
                Ok(m) => models.push(m),
                Err(e) => fail(&format!("{e}")),
            }
        }
        let opts = EmitOptions {
            support: quote_crate(),
            ..EmitOptions::default()
        };
        let src = generate::robots_file(&models, &opts).unwrap_or_else(|e| fail(&e.to_string()));
        let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR")).join("robots.rs");
        // Write only on change, so dependants are not rebuilt for nothing.
        if std::fs::read_to_string(&out).ok().as_deref() != Some(src.as_str()) {
            std::fs::write(&out, src).unwrap_or_else(|e| fail(&format!("{}: {e}", out.display())));
        }
    }

    fn quote_crate() -> proc_macro2::TokenStream {
        "crate".parse().expect("a path")
    }

    /// Folders holding a robot.urdf, sorted by name (deterministic output).
    fn robot_folders(dir: &Path) -> Vec<PathBuf> {
        let Ok(rd) = std::fs::read_dir(dir) else {
            fail(&format!("{}: cannot read the robot descriptions", dir.display()))
        };
        let mut v: Vec<PathBuf> = rd
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .filter(|p| p.join("robot.urdf").is_file())
            .collect();
        v.sort();
        v
    }

    fn fail(msg: &str) -> ! {
        eprintln!("flexjoint: cannot generate the built-in robots: {msg}");
        std::process::exit(1)
    }
}
