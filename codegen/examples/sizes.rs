use flexjoint_codegen::{RobotModel, emit::EmitOptions, generate};
fn main() {
    for name in std::env::args().skip(1) {
        let m = RobotModel::load_dir(
            &std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../robot-descriptions")).join(&name),
        )
        .unwrap();
        let t = std::time::Instant::now();
        let (_, stats) = generate::robot_module(&m, &EmitOptions::default()).unwrap();
        println!("{name}: generated in {:?}", t.elapsed());
        for (f, s, fl) in stats.functions {
            println!("  {f:24} {s:7} stmts {fl:8} flops");
        }
    }
}
