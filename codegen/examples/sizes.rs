//! Operations per generated function and per form tried: `cargo run --release -p flexjoint-codegen --example sizes -- ur5 path/to/robot`.
use flexjoint_codegen::{RobotModel, emit::EmitOptions, generate};
fn main() {
    for name in std::env::args().skip(1) {
        // A built-in robot's name or a description folder.
        let dir = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../robot-descriptions")).join(&name);
        let dir = if dir.is_dir() {
            dir
        } else {
            std::path::PathBuf::from(&name)
        };
        let m = RobotModel::load_dir(&dir).unwrap();
        let t = std::time::Instant::now();
        let (_, stats) = generate::robot_module(&m, &EmitOptions::default()).unwrap();
        println!("{name}: generated in {:?}", t.elapsed());
        for f in stats.functions {
            let forms: Vec<String> = f
                .flops_by_form
                .iter()
                .map(|(form, n)| format!("{} {n}", form.name()))
                .collect();
            println!(
                "  {:24} {:7} stmts {:8} flops ({}; {})",
                f.name,
                f.statements,
                f.flops,
                f.form.name(),
                forms.join(", ")
            );
        }
    }
}
