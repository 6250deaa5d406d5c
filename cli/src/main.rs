//! `flexjoint`: load, generate, evaluate and study elastic-joint robots.

use clap::Parser;
use flexjoint_cli::args::{Cli, Command, load_robot};
use flexjoint_cli::numbers;
use std::process::ExitCode;

mod analysis;
mod bench;
mod check;
mod eval;
mod fl;
mod study;

mod output;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Check { robot } => robot.load().map(|m| print!("{}", check::summary(&m))),
        Command::Generate {
            robot,
            out,
            force,
            support_dependency,
        } => generate(&robot, &out, force, support_dependency),
        Command::Eval {
            robot,
            q,
            qd,
            qdd,
            q3,
            backend,
        } => (|| {
            let model = robot.load()?;
            let n = model.dof();
            let vec = |name: &str, v: &Option<String>| match v {
                None => Ok(vec![0.0; n]),
                Some(text) => numbers::list(name, text, n),
            };
            let state = eval::State {
                q: numbers::list("--q", &q, n)?,
                qd: vec("--qd", &qd)?,
                qdd: vec("--qdd", &qdd)?,
                q3: vec("--q3", &q3)?,
            };
            // Built-in robots default to their generated code, anything else to the interpreter.
            let backend = backend.unwrap_or_else(|| {
                if robot.urdf.is_some() {
                    "symbolic".into()
                } else {
                    "generated".into()
                }
            });
            let v = eval::run(&model, &backend, &state)?;
            println!("{}", serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?);
            Ok(())
        })(),
        Command::Fl {
            robot,
            law,
            q,
            qd,
            theta,
            thetad,
            v,
        } => (|| {
            let model = load_robot(&robot)?;
            let out = fl::fl(
                &model,
                &fl::FlArgs {
                    law,
                    q,
                    qd,
                    theta,
                    thetad,
                    v,
                },
            )?;
            println!("{out}");
            Ok(())
        })(),
        Command::Tf {
            robot,
            q0,
            pair,
            output,
            omega,
        } => (|| {
            let model = load_robot(&robot)?;
            let tf = analysis::transfer(
                &model,
                &q0,
                pair.as_deref(),
                flexjoint_runtime::linear::Output::parse(&output)?,
            )?;
            let omegas = match &omega {
                None => Vec::new(),
                Some(t) => {
                    let n = t.split(',').count();
                    numbers::list("--omega", t, n)?
                }
            };
            println!("{}", analysis::tf_json(&tf, &omegas));
            Ok(())
        })(),
        Command::Analyze {
            robot,
            q0,
            pair,
            output,
            decoupler,
            omega_min,
            omega_max,
            points,
            csv,
        } => (|| {
            let model = load_robot(&robot)?;
            let tf = analysis::transfer(
                &model,
                &q0,
                pair.as_deref(),
                flexjoint_runtime::linear::Output::parse(&output)?,
            )?;
            print!(
                "{}",
                analysis::analyze(&tf, &decoupler, omega_min, omega_max, points, csv)?
            );
            if !csv {
                println!();
            }
            Ok(())
        })(),
        Command::Study {
            robot,
            out,
            force,
            quick,
            period,
        } => load_robot(&robot).and_then(|m| study::study(&m, &out, force, quick, period)),
        Command::Bench { robot, json, seconds } => (|| {
            let model = load_robot(&robot)?;
            if cfg!(debug_assertions) {
                eprintln!("warning: a debug build; time with `cargo run --release -p flexjoint-cli -- bench ...`");
            }
            let v = bench::bench(&model, seconds)?;
            if json {
                println!("{v}")
            } else {
                print!("{}", bench::table(&v))
            }
            Ok(())
        })(),
        Command::Simulate {
            robot,
            plant,
            controller,
            law,
            reference,
            target,
            duration,
            t_end,
            rate,
            poles,
            kp,
            kd,
            integrator,
            out,
            force,
        } => (|| {
            let model = load_robot(&robot)?;
            if out.exists() && !force {
                return Err(format!("{} exists; pass --force to replace it", out.display()));
            }
            let args = fl::SimArgs {
                plant,
                controller,
                law,
                reference,
                target,
                duration,
                t_end,
                rate,
                poles,
                kp,
                kd,
                integrator,
            };
            let csv = fl::sim(&model, &args)?;
            output::write_new(&out, &csv, force)?;
            eprintln!("wrote {} ({} samples)", out.display(), csv.lines().count() - 1);
            Ok(())
        })(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn generate(robot: &str, out: &std::path::Path, force: bool, support: Option<String>) -> Result<(), String> {
    let model = load_robot(robot)?;
    let support = support.unwrap_or_else(|| {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../generated");
        let p = p.canonicalize().unwrap_or(p);
        format!("path = {:?}", p.display().to_string())
    });
    let t = std::time::Instant::now();
    let files = flexjoint_codegen::scaffold::standalone_crate(&model, &support)?;
    let seconds = t.elapsed().as_secs_f64();
    flexjoint_codegen::scaffold::write_crate(out, &files, force)?;
    let lines = files
        .iter()
        .find(|(p, _)| p.ends_with("lib.rs"))
        .map_or(0, |(_, t)| t.lines().count());
    eprintln!(
        "wrote the crate for '{}' to {} (generated in {seconds:.3} s, src/lib.rs {lines} lines)",
        model.name,
        out.display()
    );
    Ok(())
}
