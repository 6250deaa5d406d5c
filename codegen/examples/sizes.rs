use flexjoint_codegen::{RobotModel, builtin_descriptions_dir, emit::EmitOptions, generate};
fn main() {
    for name in std::env::args().skip(1) {
        let m = RobotModel::load_dir(&builtin_descriptions_dir().join(&name)).unwrap();
        let t = std::time::Instant::now();
        let (_, stats) = generate::robot_module(&m, &EmitOptions::default()).unwrap();
        println!("{name}: generated in {:?}", t.elapsed());
        for (f, s, fl) in stats.functions {
            println!("  {f:24} {s:7} stmts {fl:8} flops");
        }
    }
}
