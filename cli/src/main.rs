//! `flexjoint`: load, generate, evaluate and study elastic-joint robots.

use clap::Parser;
use flexjoint_cli::args::{Cli, Command};
use flexjoint_cli::console::{self, note};
use flexjoint_cli::output::{self, AtomicFile, OutputDir};
use flexjoint_cli::{CliError, numbers};
use std::process::ExitCode;

mod analysis;
mod bench;
mod check;
mod eval;
mod fl;
mod study;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            // Help and version go to stdout, usage errors to stderr; neither may panic, and
            // the values clap echoes are the user's text (escaped like every message).
            let text = e.render().to_string();
            if e.use_stderr() {
                note(text.trim_end());
            } else if console::print(&text).is_err() {
                return ExitCode::from(141);
            }
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    output::install_interrupt_cleanup();
    let pretty = cli.pretty;
    let result: Result<(), CliError> = match cli.command {
        Command::Check { robot } => robot.load().and_then(|m| console::print(&check::summary(&m))),
        Command::Generate {
            robot,
            out,
            force,
            support_dependency,
            name,
        } => robot
            .load()
            .and_then(|m| generate(&m, &out, force, support_dependency.as_deref(), name.as_deref())),
        Command::Eval {
            robot,
            q,
            qd,
            qdd,
            q3,
            backend,
        } => (|| -> Result<(), CliError> {
            let model = robot.load()?;
            let n = model.dof();
            let vec = |name: &str, v: &Option<String>| match v {
                None => Ok(vec![0.0; n]),
                Some(text) => numbers::list(name, text, n),
            };
            let q_values = numbers::list("--q", &q, n)?;
            flexjoint_cli::warn_outside_limits(&model, "--q", &q_values);
            let state = eval::State {
                q: q_values,
                qd: vec("--qd", &qd)?,
                qdd: vec("--qdd", &qdd)?,
                q3: vec("--q3", &q3)?,
            };
            let v = eval::run(&model, backend, &state)?;
            let inputs = [
                ("--q", Some(&q)),
                ("--qd", qd.as_ref()),
                ("--qdd", qdd.as_ref()),
                ("--q3", q3.as_ref()),
            ]
            .iter()
            .filter_map(|(f, v)| v.map(|v| format!("{f} {v}")))
            .collect::<Vec<_>>()
            .join(" ");
            flexjoint_cli::reject_non_finite(&v, &inputs)?;
            let mut v = v;
            v["inputs"] = serde_json::json!({
                "robot": model.name, "q": state.q, "qd": state.qd, "qdd": state.qdd, "q3": state.q3,
            });
            v["units"] = serde_json::json!({
                "q": "rad or m", "qd": "rad/s or m/s", "M": "kg m² (kg for prismatic)", "g": "N m or N",
                "n": "N m or N", "christoffel": "kg m²", "time derivatives": "per second of each order",
            });
            console::json(&v, pretty)
        })(),
        Command::Fl {
            robot,
            law,
            q,
            qd,
            theta,
            thetad,
            v,
            backend,
        } => (|| -> Result<(), CliError> {
            let model = robot.load()?;
            if let Ok(values) = numbers::list("--q", &q, model.dof()) {
                flexjoint_cli::warn_outside_limits(&model, "--q", &values);
            }
            let mut out = fl::fl(
                &model,
                backend,
                &fl::FlArgs {
                    law,
                    q: q.clone(),
                    qd: qd.clone(),
                    theta: theta.clone(),
                    thetad: thetad.clone(),
                    v: v.clone(),
                },
            )?;
            out["inputs"] = serde_json::json!({
                "robot": model.name, "law": format!("{law:?}"), "q": q, "qd": qd, "theta": theta, "thetad": thetad, "v": v,
            });
            out["units"] = serde_json::json!({
                "tau": "N m or N, link side", "qdd": "rad/s² or m/s²", "q3": "rad/s³ or m/s³",
            });
            console::json(&out, pretty)
        })(),
        Command::Tf {
            robot,
            q0,
            pair,
            output,
            omega,
            backend,
        } => (|| -> Result<(), CliError> {
            let model = robot.load()?;
            let (tf, used) = analysis::transfer(&model, backend, &q0, pair.as_deref(), output.into())?;
            let omegas = match &omega {
                None => analysis::DEFAULT_OMEGAS.to_vec(),
                Some(t) => numbers::free_list("--omega", t, |w| w >= 0.0, "must be ≥ 0 rad/s")?,
            };
            let mut v = analysis::tf_json(&tf, &omegas);
            v["backend"] = used.as_str().into();
            flexjoint_cli::reject_non_finite(&v, &format!("--q {q0} --omega {}", omega.as_deref().unwrap_or("")))?;
            v["inputs"] = serde_json::json!({
                "robot": model.name, "q": q0, "pair": pair, "output": format!("{output:?}"), "omega": omegas,
            });
            v["units"] = serde_json::json!({
                "den": "coefficients, highest power of s first", "num": "coefficients, highest power first",
                "omega": "rad/s", "G": "complex {re, im}: output unit (rad, rad/s) per N m of motor torque",
            });
            console::json(&v, pretty)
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
            backend,
        } => (|| -> Result<(), CliError> {
            if omega_max <= omega_min {
                return Err(CliError::Usage(format!(
                    "--omega-max {omega_max} rad/s must be above --omega-min {omega_min} rad/s"
                )));
            }
            let model = robot.load()?;
            let (tf, _) = analysis::transfer(&model, backend, &q0, pair.as_deref(), output.into())?;
            let (mut v, text) = analysis::analyze(&tf, decoupler, omega_min, omega_max, points)?;
            if csv {
                return console::print(&text);
            }
            v["inputs"] = serde_json::json!({
                "robot": model.name, "q": q0, "pair": pair, "output": format!("{output:?}"),
                "decoupler": decoupler.name(), "omega_min": omega_min, "omega_max": omega_max, "points": points,
            });
            v["units"] = serde_json::json!({
                "omega": "rad/s", "rga": "complex {re, im}, dimensionless",
                "rga_number": "‖Λ − I‖_sum (Skogestad), dimensionless", "radii": "output unit per N m", "ratios": "dimensionless",
            });
            console::json(&v, pretty)
        })(),
        Command::Study(a) => study_command(&a, true),
        Command::Robustness(a) => study_command(&a, false),
        Command::Bench {
            robot,
            json,
            seconds,
            backend,
        } => (|| -> Result<(), CliError> {
            let model = robot.load()?;
            if cfg!(debug_assertions) {
                note("warning: a debug build; time with `cargo run --release -p flexjoint-cli -- bench ...`");
            }
            let v = bench::bench(&model, backend, seconds)?;
            if json {
                console::json(&v, pretty)
            } else {
                console::print(&bench::table(&v))
            }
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
            period,
            rate,
            poles,
            kp,
            kd,
            integrator,
            out,
            force,
            backend,
        } => (|| -> Result<(), CliError> {
            let model = robot.load()?;
            let rate = match (period, rate) {
                (Some(p), _) => 1.0 / p,
                (None, Some(r)) => r,
                (None, None) => 1000.0,
            };
            // The run's length in periods, checked before the log file is created.
            let periods = t_end * rate;
            if periods.is_nan() || periods > flexjoint_runtime::sim::MAX_STEPS {
                let given = match (period, rate) {
                    (Some(p), _) => format!("--period {p} s"),
                    _ => format!("--rate {rate} Hz"),
                };
                return Err(CliError::Usage(format!(
                    "--t-end {t_end} s at {given} is {periods:e} control periods; at most {:e} per run",
                    flexjoint_runtime::sim::MAX_STEPS
                )));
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
            if out.as_os_str() == "-" {
                let stdout = std::io::stdout();
                let mut w = std::io::BufWriter::new(stdout.lock());
                let n = fl::sim(&model, backend, &args, &mut w).map_err(|e| match e {
                    CliError::Log(e) => CliError::from_stdout(e),
                    e => e,
                })?;
                std::io::Write::flush(&mut w).map_err(CliError::from_stdout)?;
                note(&format!("wrote {n} samples to stdout"));
                return Ok(());
            }
            // Checked (and the temporary created) before the run, so a refusal costs nothing.
            let mut file = AtomicFile::create(&out, force)?;
            let samples = {
                let mut w = std::io::BufWriter::new(&mut file);
                let n = fl::sim(&model, backend, &args, &mut w)?;
                std::io::Write::flush(&mut w).map_err(|source| CliError::Write {
                    path: out.clone(),
                    source,
                })?;
                n
            };
            file.commit()?;
            note(&format!("wrote {} ({samples} samples)", out.display()));
            Ok(())
        })(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(CliError::BrokenPipe) => ExitCode::from(141),
        Err(e) => {
            console::error(&e);
            ExitCode::FAILURE
        }
    }
}

fn generate(
    model: &flexjoint_codegen::RobotModel,
    out: &std::path::Path,
    force: bool,
    support: Option<&str>,
    name: Option<&str>,
) -> Result<(), CliError> {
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

/// `study` (the experiments and the robustness study) or `robustness` (the latter alone).
fn study_command(a: &flexjoint_cli::args::StudyArgs, experiments: bool) -> Result<(), CliError> {
    let m = a.robot.load_or(Some("scara2"))?;
    let default = if experiments { "study-out" } else { "robustness-out" };
    let out = a.out.clone().unwrap_or_else(|| std::path::PathBuf::from(default));
    study::study(
        &m,
        &study::StudyRun {
            out: &out,
            force: a.force,
            quick: a.quick,
            period: a.period,
            actuators: if a.no_limits {
                vec![flexjoint_study::Actuators::Ideal]
            } else {
                a.actuators.settings()
            },
            pair: a.pair.as_deref(),
            q0: a.q0.as_deref(),
            backend: a.backend,
            robustness: a.robustness.config(a.quick),
            experiments,
        },
    )
}
