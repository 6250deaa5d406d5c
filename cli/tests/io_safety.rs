//! Trustworthy I/O, one test per class of failure (a hostile user, an unlucky one):
//! 1. nothing outside `--out` is touched, whatever the manifest or the links inside say;
//! 2. every legal destination works (a mount point, a 240-byte name) and a failure leaves
//!    nothing behind;
//! 3. every size a flag or a file implies is bounded before allocation, with a named error;
//! 4. user text is escaped for every medium (CSV, terminal; Rust in `codegen_output.rs`);
//! 5. every numeric flag is validated where it is parsed, and messages blame the right thing.

mod common;
use common::{copy_description, flexjoint_in, tree};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn debris(dir: &Path) -> Vec<String> {
    tree(dir)
        .into_iter()
        .filter(|p| p.contains("flexjoint-tmp") || p.contains("flexjoint-lock") || p.contains("flexjoint-stage"))
        .collect()
}

/// Every file below `dir` with its bytes.
fn contents(dir: &Path) -> Vec<(String, Vec<u8>)> {
    tree(dir)
        .into_iter()
        .filter(|p| dir.join(p).is_file())
        .map(|p| {
            let bytes = std::fs::read(dir.join(&p)).unwrap();
            (p, bytes)
        })
        .collect()
}

// ---------------------------------------------------------------- 1. outside --out

#[test]
fn force_never_reaches_outside_the_output_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let (o, outside) = (tmp.path().join("o"), tmp.path().join("outside"));
    let reset = || {
        let _ = std::fs::remove_dir_all(&o);
        let _ = std::fs::remove_dir_all(&outside);
        std::fs::create_dir_all(&o).unwrap();
        std::fs::create_dir_all(outside.join("src")).unwrap();
        std::fs::write(outside.join("victim.txt"), "precious").unwrap();
        std::fs::write(outside.join("src/lib.rs"), "the user's code").unwrap();
    };
    let generate = || flexjoint_in(tmp.path(), &["generate", "--robot", "scara2", "--out", "o", "--force"]);
    // (what is planted inside o, the manifest, what the refusal says)
    type Plant = fn(&Path);
    let cases: [(&str, Plant, &str, &str); 7] = [
        (
            "a stale entry through a linked sub-folder",
            |o| std::os::unix::fs::symlink("../outside", o.join("sub")).unwrap(),
            "sub/victim.txt\n",
            ".flexjoint-manifest:1: `sub/victim.txt`: passes through `sub`, a symbolic link",
        ),
        (
            "a `..` entry",
            |_| {},
            "../outside/victim.txt\n",
            "not a plain relative path",
        ),
        (
            "an absolute entry",
            |_| {},
            "# comment\n/etc/passwd\n",
            ".flexjoint-manifest:2: `/etc/passwd`: not a plain relative path",
        ),
        ("a `.` component", |_| {}, "./victim.txt\n", "not a plain relative path"),
        (
            "new files through a linked sub-folder",
            |o| std::os::unix::fs::symlink("../outside/src", o.join("src")).unwrap(),
            "src/lib.rs\n",
            "is a symbolic link inside the output folder",
        ),
        (
            "a new file's name is a link out",
            |o| std::os::unix::fs::symlink("../outside/victim.txt", o.join("README.md")).unwrap(),
            "README.md\n",
            "is a symbolic link inside the output folder",
        ),
        (
            "the manifest is a link out",
            |o| {
                std::fs::remove_file(o.join(".flexjoint-manifest")).unwrap();
                std::os::unix::fs::symlink("../outside/victim.txt", o.join(".flexjoint-manifest")).unwrap()
            },
            "",
            "is a symbolic link inside the output folder",
        ),
    ];
    for (what, plant, manifest, says) in cases {
        reset();
        std::fs::write(o.join(".flexjoint-manifest"), manifest).unwrap();
        plant(&o);
        let before_outside = contents(&outside);
        let before_o = tree(&o);
        let out = generate();
        assert!(!out.status.success(), "{what}: accepted");
        assert!(stderr(&out).contains(says), "{what}: {}", stderr(&out));
        assert_eq!(contents(&outside), before_outside, "{what}: outside changed");
        assert_eq!(tree(&o), before_o, "{what}: the output folder changed");
        assert!(debris(tmp.path()).is_empty(), "{what}: {:?}", debris(tmp.path()));
    }
    // A sound manifest still works, and replaces what it lists.
    reset();
    std::fs::write(o.join(".flexjoint-manifest"), "Cargo.toml\nold.txt\n").unwrap();
    std::fs::write(o.join("Cargo.toml"), "old").unwrap();
    std::fs::write(o.join("old.txt"), "stale").unwrap();
    let out = generate();
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(tree(&o), common::GENERATED_CRATE);
    assert_eq!(std::fs::read_to_string(outside.join("victim.txt")).unwrap(), "precious");
}

// ---------------------------------------------------------------- 2. legal destinations

/// Mounts a tmpfs at `dir` (root only); unmounted on drop.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(dir: &Path) -> Option<Tmpfs> {
        std::fs::create_dir_all(dir).unwrap();
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", "size=64m", "flexjoint-test"])
            .arg(dir)
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        ok.then(|| Tmpfs(dir.to_path_buf()))
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_separate_file_system_and_the_longest_names_are_legal_destinations() {
    let tmp = tempfile::tempdir().unwrap();
    let long = "a".repeat(240);
    let out = flexjoint_in(tmp.path(), &["generate", "--robot", "scara2", "--out", &long]);
    assert!(out.status.success(), "{}", stderr(&out));
    let file = format!("{}.csv", "b".repeat(240));
    let out = flexjoint_in(
        tmp.path(),
        &[
            "simulate",
            "--robot",
            "scara2",
            "--plant",
            "ejm",
            "--controller",
            "pd",
            "--t-end",
            "0.01",
            "--out",
            &file,
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    // The same file again with --force: the temporary's name must fit too.
    let out = flexjoint_in(
        tmp.path(),
        &[
            "simulate",
            "--robot",
            "scara2",
            "--plant",
            "ejm",
            "--controller",
            "pd",
            "--t-end",
            "0.01",
            "--out",
            &file,
            "--force",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(debris(tmp.path()).is_empty(), "{:?}", debris(tmp.path()));

    // An empty mount point as --out (a container's `-v out:/out`): the staging folder must
    // live on its file system. The study's own run is in `a_robot_name_with_csv_and_formula_
    // characters_round_trips`, which writes into a mount point when it can.
    let Some(mnt) = Tmpfs::mount(&tmp.path().join("mnt")) else {
        eprintln!("skipped: mounting a tmpfs needs root (the mount-point case is not checked here)");
        return;
    };
    for force in [false, true] {
        let mut args = vec!["generate", "--robot", "scara2", "--out", "mnt"];
        if force {
            args.push("--force");
        }
        let out = flexjoint_in(tmp.path(), &args);
        assert!(out.status.success(), "force {force}: {}", stderr(&out));
    }
    assert_eq!(tree(&mnt.0), common::GENERATED_CRATE);
    assert!(debris(tmp.path()).is_empty(), "{:?}", debris(tmp.path()));
}

// ---------------------------------------------------------------- 3. sizes

#[test]
fn every_size_flag_is_bounded_before_anything_is_allocated_or_written() {
    let tmp = tempfile::tempdir().unwrap();
    let max = u64::MAX.to_string();
    let omegas = vec!["1"; 10_001].join(",");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["robustness", "--quick", "--samples", "100001"],
            "'--samples <SAMPLES>': at most 100000",
        ),
        (
            vec!["robustness", "--quick", "--samples", &max],
            "'--samples <SAMPLES>': at most 100000",
        ),
        (
            vec!["robustness", "--quick", "--sweep-points", "1002"],
            "'--sweep-points <SWEEP_POINTS>': at most 1001",
        ),
        (
            vec!["robustness", "--quick", "--sweep-points", &max],
            "'--sweep-points <SWEEP_POINTS>': at most 1001",
        ),
        (
            vec!["study", "--quick", "--period", "9.9e-6"],
            "'--period <PERIOD>': a control period in [1e-5, 0.1] s",
        ),
        (
            vec!["study", "--quick", "--period", "1e-8"],
            "'--period <PERIOD>': a control period in [1e-5, 0.1] s",
        ),
        (
            vec!["analyze", "--robot", "scara2", "--q", "0,0", "--points", "100001"],
            "'--points <POINTS>': at most 100000",
        ),
        (
            vec!["analyze", "--robot", "scara2", "--q", "0,0", "--points", &max],
            "'--points <POINTS>': at most 100000",
        ),
        (
            vec!["bench", "--robot", "scara2", "--seconds", "3601"],
            "'--seconds <SECONDS>': a time budget in (0, 3600] s",
        ),
        (
            vec!["tf", "--robot", "scara2", "--q", "0,0", "--omega", &omegas],
            "--omega has 10001 value(s); expected 10000",
        ),
        (
            vec![
                "simulate",
                "--robot",
                "scara2",
                "--plant",
                "ejm",
                "--controller",
                "pd",
                "--t-end",
                "100000.001",
                "--period",
                "1e-3",
                "--out",
                "x.csv",
            ],
            "control periods",
        ),
    ];
    for (args, says) in cases {
        let out = flexjoint_in(tmp.path(), &args);
        let code = out.status.code();
        assert!(
            matches!(code, Some(1 | 2)),
            "{args:?}: status {code:?}: {}",
            stderr(&out)
        );
        assert!(stderr(&out).contains(says), "{args:?}: {}", stderr(&out));
        assert!(tree(tmp.path()).is_empty(), "{args:?} left {:?}", tree(tmp.path()));
    }
}

#[test]
fn an_entity_expansion_urdf_is_refused_under_a_memory_cap() {
    let tmp = tempfile::tempdir().unwrap();
    let big = "x".repeat(1 << 20);
    let refs = "&big;".repeat(3000);
    std::fs::write(
        tmp.path().join("big.urdf"),
        format!("<?xml version=\"1.0\"?>\n<!DOCTYPE robot [\n<!ENTITY big \"{big}\">\n]>\n<robot name=\"r\"><link name=\"{refs}\"/></robot>\n"),
    )
    .unwrap();
    // 500 MB of address space: the expanded text (3 GB) could not even be allocated.
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v 500000 && exec {} check --urdf big.urdf",
            env!("CARGO_BIN_EXE_flexjoint")
        ))
        .current_dir(tmp.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("big.urdf:3: entity 'big': its references expand the text to"),
        "{}",
        stderr(&out)
    );
    // A file above the size bound is refused before it is read.
    let f = std::fs::File::create(tmp.path().join("huge.urdf")).unwrap();
    f.set_len((64 << 20) + 1).unwrap();
    let out = flexjoint_in(tmp.path(), &["check", "--urdf", "huge.urdf"]);
    assert!(
        stderr(&out).contains("huge.urdf: 67108865 bytes: larger than the 67108864 bytes flexjoint reads"),
        "{}",
        stderr(&out)
    );
}

// ---------------------------------------------------------------- 4. media

/// Bytes a terminal would act on: C0 controls other than line feed and tab, DEL, and the
/// UTF-8 of C1 controls and bidi controls.
fn raw_controls(text: &str) -> Vec<char> {
    text.chars()
        .filter(|&c| c != '\n' && c != '\t' && flexjoint_codegen::text::is_unsafe_for_display(c))
        .collect()
}

#[test]
fn names_with_control_and_bidi_characters_reach_the_terminal_escaped() {
    let tmp = tempfile::tempdir().unwrap();
    let desc = copy_description("scara2", tmp.path(), "arm");
    let urdf = std::fs::read_to_string(desc.join("robot.urdf"))
        .unwrap()
        .replace("name=\"joint1\"", "name=\"joint1&#x202E;&#x9B;31m&#x9;&#x7F;\"");
    std::fs::write(desc.join("robot.urdf"), urdf).unwrap();
    // The table names the joint by its new name, with a bad value to report.
    let table = std::fs::read_to_string(desc.join("transmissions.toml"))
        .unwrap()
        .replacen(
            "[joints.joint1]\ngear_ratio = 100.0",
            "[joints.\"joint1\\u202E\\u009B31m\\t\\u007F\"]\ngear_ratio = 0.0",
            1,
        );
    std::fs::write(desc.join("transmissions.toml"), table).unwrap();
    let out = flexjoint_in(tmp.path(), &["check", "--robot", "arm"]);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("joint1\\u{202e}\\u{9b}31m\\t\\u{7f}"), "{err}");
    assert!(raw_controls(&err).is_empty(), "{err:?}");
    // Without the table, check prints the name in its summary.
    std::fs::remove_file(desc.join("transmissions.toml")).unwrap();
    let out = flexjoint_in(tmp.path(), &["check", "--robot", "arm"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(raw_controls(&text).is_empty(), "{text:?}");
    assert!(text.contains("joint1\\u{202e}"), "{text}");
    // JSON keeps the value and escapes it.
    let out = flexjoint_in(tmp.path(), &["eval", "--robot", "arm", "--q", "0,0"]);
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(raw_controls(&text).is_empty(), "{text:?}");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["joints"][0], "joint1\u{202e}\u{9b}31m\t\u{7f}");
    // A flag value is the user's text too, echoed by clap.
    let out = flexjoint_in(
        tmp.path(),
        &[
            "eval",
            "--robot",
            "arm",
            "--q",
            "0,0",
            "--backend",
            "x\u{1b}]0;owned\u{7}",
        ],
    );
    assert!(raw_controls(&stderr(&out)).is_empty(), "{:?}", stderr(&out));
}

/// Reads a CSV with Python's csv module: the rows as lists of strings (JSON on stdout).
fn python_csv(path: &Path) -> Option<Vec<Vec<String>>> {
    let out = Command::new("python3")
        .arg("-c")
        .arg("import csv, json, sys; print(json.dumps(list(csv.reader(open(sys.argv[1], newline='')))))")
        .arg(path)
        .output()
        .ok()?;
    assert!(out.status.success(), "{}", stderr(&out));
    Some(serde_json::from_slice(&out.stdout).unwrap())
}

#[test]
fn a_robot_name_with_csv_and_formula_characters_round_trips() {
    let tmp = tempfile::tempdir().unwrap();
    let name = "=HYPERLINK(\"x\"),evil\nrow \u{202e}";
    copy_description("scara2", tmp.path(), name);
    // Into a mount point when the test may mount one (the study's staging must be there).
    let mnt = Tmpfs::mount(&tmp.path().join("mnt"));
    let out_dir = if mnt.is_some() { "mnt" } else { "out" };
    let out = flexjoint_in(
        tmp.path(),
        &["study", "--robot", name, "--quick", "--samples", "0", "--out", out_dir],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(raw_controls(&stderr(&out)).is_empty(), "{:?}", stderr(&out));
    let csv = tmp.path().join(out_dir).join("metrics.csv");
    let Some(rows) = python_csv(&csv) else {
        eprintln!("skipped: no python3 to read metrics.csv with its csv module");
        return;
    };
    let header = &rows[0];
    let robot = header.iter().position(|h| h == "robot").unwrap();
    assert!(rows.len() > 100, "{} rows", rows.len());
    for r in &rows[1..] {
        assert_eq!(r.len(), header.len(), "{r:?}");
        // The formula is neutralised with a leading ', the rest is the name itself.
        assert_eq!(r[robot], format!("'{name}"));
    }
    assert!(debris(tmp.path()).is_empty(), "{:?}", debris(tmp.path()));
}

// ---------------------------------------------------------------- 5. flags

#[test]
fn every_numeric_flag_is_validated_where_it_is_parsed_and_named() {
    let tmp = tempfile::tempdir().unwrap();
    let sim = |extra: &[&'static str]| {
        let mut v = vec!["simulate", "--robot", "scara2", "--plant", "ejm", "--out", "x.csv"];
        v.extend_from_slice(extra);
        v
    };
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["robustness", "--quick", "--payload", "nan"],
            "'--payload <PAYLOAD>': not a finite number",
        ),
        (
            vec!["robustness", "--quick", "--payload", "-5"],
            "'--payload <PAYLOAD>': must be ≥ 0",
        ),
        (
            vec!["robustness", "--quick", "--noise", "-1e-3"],
            "'--noise <NOISE>': must be ≥ 0",
        ),
        (
            vec!["robustness", "--quick", "--disturbance", "inf"],
            "'--disturbance <DISTURBANCE>': not a finite number",
        ),
        (
            vec!["robustness", "--quick", "--range", "stiffness=1.5"],
            "the range of stiffness must be in [0, 1)",
        ),
        (
            vec!["robustness", "--quick", "--range", "mass=nan"],
            "the range of mass must be in [0, 1)",
        ),
        (vec!["study", "--quick", "--period", "0"], "'--period <PERIOD>'"),
        (sim(&["--duration", "0"]), "'--duration <DURATION>': must be > 0"),
        (sim(&["--t-end", "-1"]), "'--t-end <T_END>': must be > 0"),
        (sim(&["--rate", "0"]), "'--rate <RATE>': must be > 0"),
        (sim(&["--period", "nan"]), "'--period <PERIOD>': not a finite number"),
        (
            sim(&["--rate", "1e12"]),
            "--t-end 2 s at --rate 1000000000000 Hz is 2e12 control periods; at most 1e8 per run",
        ),
        (sim(&["--controller", "pd", "--kp", "-1,2"]), "--kp: `-1` must be ≥ 0"),
        (
            sim(&["--poles", "-1,-2"]),
            "--poles has 2 value(s); expected 3 (one per order of the law's relative degree, 3)",
        ),
        (sim(&["--target", "1,nan"]), "--target: `nan` is not finite"),
        (
            vec!["tf", "--robot", "scara2", "--q", "0,0", "--omega", "-1"],
            "--omega: `-1` must be ≥ 0 rad/s",
        ),
        (
            vec!["tf", "--robot", "scara2", "--q", "0,0", "--omega", "1,-1e-9"],
            "--omega: `-1e-9` must be ≥ 0 rad/s",
        ),
        (
            vec!["analyze", "--robot", "scara2", "--q", "0,0", "--omega-min", "0"],
            "'--omega-min <OMEGA_MIN>': must be > 0 rad/s",
        ),
        (
            vec![
                "analyze",
                "--robot",
                "scara2",
                "--q",
                "0,0",
                "--omega-min",
                "10",
                "--omega-max",
                "1",
            ],
            "--omega-max 1 rad/s must be above --omega-min 10 rad/s",
        ),
        (
            vec!["analyze", "--robot", "scara4", "--q", "0,0,0,0", "--pair", "1,2,3"],
            "--pair has 3 value(s); expected 2 (two joint numbers, 1-based)",
        ),
        (
            vec!["eval", "--robot", "scara4", "--q", "0,0"],
            "--q has 2 value(s); expected 4 (one per joint; the robot has 4)",
        ),
        (
            vec!["bench", "--robot", "scara2", "--seconds", "0"],
            "'--seconds <SECONDS>': a time budget in (0, 3600] s",
        ),
    ];
    for (args, says) in cases {
        let out = flexjoint_in(tmp.path(), &args);
        let code = out.status.code();
        assert!(
            matches!(code, Some(1 | 2)),
            "{args:?}: status {code:?}: {}",
            stderr(&out)
        );
        assert!(stderr(&out).contains(says), "{args:?}: {}", stderr(&out));
        assert!(tree(tmp.path()).is_empty(), "{args:?} left {:?}", tree(tmp.path()));
    }
    // tf without --omega evaluates one frequency per decade, not an empty list.
    let out = flexjoint_in(tmp.path(), &["tf", "--robot", "scara2", "--q", "0,0"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["freq"].as_array().map(Vec::len), Some(7), "{v}");
}

#[test]
fn a_closed_stdout_ends_every_streaming_command_quietly() {
    for args in [
        vec![
            "simulate",
            "--robot",
            "scara2",
            "--plant",
            "ejm",
            "--controller",
            "pd",
            "--t-end",
            "20",
            "--out",
            "-",
        ],
        vec![
            "analyze", "--robot", "scara2", "--q", "0,0", "--points", "100000", "--format", "csv",
        ],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_flexjoint"))
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Read one line, then close the pipe (`| head -1`).
        {
            use std::io::BufRead;
            let mut line = String::new();
            std::io::BufReader::new(child.stdout.take().unwrap())
                .read_line(&mut line)
                .unwrap();
        }
        let out = child.wait_with_output().unwrap();
        assert_eq!(out.status.code(), Some(141), "{args:?}: {}", stderr(&out));
        assert!(!stderr(&out).contains("error"), "{args:?}: {}", stderr(&out));
    }
}

#[test]
fn a_joint_pair_of_a_robot_beyond_the_run_time_backend_is_studied() {
    let tmp = tempfile::tempdir().unwrap();
    let status = Command::new("python3")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/synthetic_arm.py"))
        .args(["14", "arm14"])
        .current_dir(tmp.path())
        .status();
    if !status.is_ok_and(|s| s.success()) {
        eprintln!("skipped: no python3 to write the 14-joint arm");
        return;
    }
    let q = vec!["0.1"; 14].join(",");
    let out = flexjoint_in(tmp.path(), &["tf", "--robot", "arm14", "--q", &q, "--pair", "2,3"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("joints 2 and 3 run as a 2-joint model"),
        "{}",
        stderr(&out)
    );
    let out = flexjoint_in(
        tmp.path(),
        &[
            "robustness",
            "--robot",
            "arm14",
            "--pair",
            "1,4",
            "--quick",
            "--samples",
            "1",
            "--out",
            "r",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    // The arm stands upright at q = 0: with joint 1 open, joint 2 (its whole arm above it)
    // falls, so the thesis's tuning on G_11 has no stable loop, and the error says why.
    let up = flexjoint_in(
        tmp.path(),
        &[
            "robustness",
            "--robot",
            "arm14",
            "--pair",
            "1,2",
            "--quick",
            "--samples",
            "1",
            "--out",
            "r2",
        ],
    );
    assert!(!up.status.success());
    assert!(
        stderr(&up).contains("the loop's plant is unstable here")
            && stderr(&up).contains("study the robot without --pair"),
        "{}",
        stderr(&up)
    );
    assert!(tmp.path().join("r/robustness.csv").is_file());
    // Without --pair, the message says how.
    let out = flexjoint_in(
        tmp.path(),
        &["robustness", "--robot", "arm14", "--quick", "--samples", "1"],
    );
    assert!(
        stderr(&out).contains("choose the two to study with --pair I,J"),
        "{}",
        stderr(&out)
    );
}
