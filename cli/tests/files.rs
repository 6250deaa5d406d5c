//! Nothing the user has is lost: every file safety rule of `output.rs`, tried from the
//! command line in a temporary folder.

mod common;
use common::{copy_description, flexjoint_in, tree};
use std::path::Path;
use std::process::{Command, Stdio};

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn no_temporaries(dir: &Path) {
    let left: Vec<String> = tree(dir)
        .into_iter()
        .filter(|p| p.contains("flexjoint-tmp") || p.contains("flexjoint-lock"))
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

/// A user's working folder: a description, notes, a git folder.
fn workspace() -> (tempfile::TempDir, std::path::PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let work = tmp.path().join("work");
    copy_description("scara2", &work, "myarm");
    std::fs::write(work.join("notes.txt"), "my notes").unwrap();
    std::fs::create_dir_all(work.join(".git")).unwrap();
    std::fs::write(work.join(".git/HEAD"), "ref: refs/heads/main\n").unwrap();
    (tmp, work)
}

#[test]
fn force_into_the_current_folder_or_over_the_description_is_refused_and_loses_nothing() {
    let (tmp, work) = workspace();
    let before = tree(&work);
    let o = flexjoint_in(&work, &["generate", "--robot", "myarm", "--out", ".", "--force"]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("refusing to write into the current folder"),
        "{}",
        stderr(&o)
    );
    let o = flexjoint_in(
        &work.join("myarm"),
        &["generate", "--robot", ".", "--out", ".", "--force"],
    );
    assert!(!o.status.success(), "{}", stderr(&o));
    let o = flexjoint_in(
        tmp.path(),
        &["generate", "--robot", "work/myarm", "--out", "work", "--force"],
    );
    assert!(
        stderr(&o).contains("a folder holding the robot description being read"),
        "{}",
        stderr(&o)
    );
    let o = flexjoint_in(
        tmp.path(),
        &[
            "study",
            "--robot",
            "work/myarm",
            "--out",
            "work/myarm",
            "--force",
            "--quick",
        ],
    );
    assert!(stderr(&o).contains("robot description being read"), "{}", stderr(&o));
    assert_eq!(tree(&work), before);
    assert_eq!(std::fs::read_to_string(work.join("notes.txt")).unwrap(), "my notes");
    assert_eq!(
        std::fs::read_to_string(work.join(".git/HEAD")).unwrap(),
        "ref: refs/heads/main\n"
    );
    no_temporaries(tmp.path());
}

#[test]
fn force_replaces_or_removes_only_what_flexjoint_wrote() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("crate");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("user.txt"), "keep me").unwrap();
    std::fs::write(out.join("README.md"), "the user's own readme").unwrap();
    let generate = |force: bool| {
        let mut args = vec!["generate", "--robot", "scara2", "--out", "crate"];
        if force {
            args.push("--force");
        }
        flexjoint_in(tmp.path(), &args)
    };
    // Without --force: the folder is not empty.
    let o = generate(false);
    assert!(stderr(&o).contains("is not empty; pass --force"), "{}", stderr(&o));
    // With --force: README.md is the user's (not in a manifest), so nothing is written at all.
    let o = generate(true);
    assert!(
        stderr(&o).contains("`README.md` is there and was not written by flexjoint"),
        "{}",
        stderr(&o)
    );
    assert_eq!(tree(&out), ["README.md", "user.txt"]);
    assert_eq!(
        std::fs::read_to_string(out.join("README.md")).unwrap(),
        "the user's own readme"
    );

    std::fs::remove_file(out.join("README.md")).unwrap();
    let o = generate(true);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(tree(&out), [common::GENERATED_CRATE.as_slice(), &["user.txt"]].concat());
    assert_eq!(std::fs::read_to_string(out.join("user.txt")).unwrap(), "keep me");

    // A file an older run wrote (listed in the manifest) is removed when no longer written;
    // an entry pointing outside the folder stops the command before anything changes.
    std::fs::write(out.join("src/old.rs"), "// stale").unwrap();
    std::fs::write(tmp.path().join("victim.txt"), "outside").unwrap();
    let manifest = out.join(".flexjoint-manifest");
    let clean = std::fs::read_to_string(&manifest).unwrap() + "src/old.rs\n";
    std::fs::write(&manifest, clean.clone() + "../victim.txt\n/etc/hostname\n").unwrap();
    let before = tree(&out);
    let o = generate(true);
    assert!(
        stderr(&o).contains("`../victim.txt`: not a plain relative path"),
        "{}",
        stderr(&o)
    );
    assert_eq!(tree(&out), before);
    std::fs::write(&manifest, clean).unwrap();
    let o = generate(true);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!out.join("src/old.rs").exists());
    assert_eq!(
        std::fs::read_to_string(tmp.path().join("victim.txt")).unwrap(),
        "outside"
    );
    assert_eq!(std::fs::read_to_string(out.join("user.txt")).unwrap(), "keep me");
    no_temporaries(tmp.path());
}

#[cfg(unix)]
#[test]
fn links_fifos_and_devices_are_refused_without_force_and_written_through_with_it() {
    use std::os::unix::fs::FileTypeExt;
    let tmp = tempfile::tempdir().unwrap();
    let sim = |out: &str, force: bool| {
        let mut args = vec![
            "simulate", "--robot", "scara2", "--plant", "ejm", "--t-end", "0.01", "--out", out,
        ];
        if force {
            args.push("--force");
        }
        flexjoint_in(tmp.path(), &args)
    };
    // A link to an existing file.
    std::fs::write(tmp.path().join("target.csv"), "old").unwrap();
    std::os::unix::fs::symlink("target.csv", tmp.path().join("link.csv")).unwrap();
    let o = sim("link.csv", false);
    assert!(
        stderr(&o).contains("link.csv: is a symbolic link; refused without --force"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read_to_string(tmp.path().join("target.csv")).unwrap(), "old");
    let o = sim("link.csv", true);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::symlink_metadata(tmp.path().join("link.csv"))
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(
        std::fs::read_to_string(tmp.path().join("target.csv"))
            .unwrap()
            .starts_with("t_s,q1_rad,q2_rad,")
    );
    // A dangling link is not followed into creating a file.
    std::os::unix::fs::symlink("nowhere/x.csv", tmp.path().join("dangling.csv")).unwrap();
    let o = sim("dangling.csv", true);
    assert!(stderr(&o).contains("is a link to a missing file"), "{}", stderr(&o));

    // A character device stays one.
    let o = sim("/dev/null", false);
    assert!(
        stderr(&o).contains("/dev/null: is a character device"),
        "{}",
        stderr(&o)
    );
    let o = sim("/dev/null", true);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::metadata("/dev/null").unwrap().file_type().is_char_device());

    // A FIFO receives the bytes and stays a FIFO.
    let fifo = tmp.path().join("pipe.csv");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let o = sim("pipe.csv", false);
    assert!(stderr(&o).contains("is a FIFO"), "{}", stderr(&o));
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let o = sim("pipe.csv", true);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(reader.join().unwrap().starts_with("t_s,q1_rad,q2_rad,"));
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());

    // A full disk is an error, not a panic.
    let o = sim("/dev/full", true);
    assert!(
        !o.status.success() && stderr(&o).contains("No space left on device"),
        "{}",
        stderr(&o)
    );
    assert!(!stderr(&o).contains("panicked"));
    no_temporaries(tmp.path());
}

#[test]
fn an_existing_file_is_kept_and_a_failed_run_leaves_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("log.csv"), "mine").unwrap();
    let args = [
        "simulate", "--robot", "scara2", "--plant", "ejm", "--t-end", "0.01", "--out", "log.csv",
    ];
    let o = flexjoint_in(tmp.path(), &args);
    assert!(
        stderr(&o).contains("log.csv: exists; pass --force to replace it"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read_to_string(tmp.path().join("log.csv")).unwrap(), "mine");
    // Feedback linearization on a rigid plant fails after the output was opened.
    let o = flexjoint_in(
        tmp.path(),
        &["simulate", "--robot", "scara2", "--plant", "rigid", "--out", "new.csv"],
    );
    assert!(!o.status.success());
    assert!(!tmp.path().join("new.csv").exists());
    no_temporaries(tmp.path());
}

#[cfg(unix)]
#[test]
fn a_folder_another_run_is_writing_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    // Hold the lock as a concurrent study would.
    let lock = std::fs::File::create(tmp.path().join(".study.flexjoint-lock")).unwrap();
    lock.try_lock().unwrap();
    let o = flexjoint_in(tmp.path(), &["study", "--robot", "scara2", "--quick", "--out", "study"]);
    assert!(
        stderr(&o).contains("study: another flexjoint command is writing there"),
        "{}",
        stderr(&o)
    );
    assert!(!tmp.path().join("study").exists());
    drop(lock);
}

/// Runs `flexjoint args` in `dir`, sends SIGINT once its first temporary exists, and
/// returns its exit status.
#[cfg(unix)]
fn interrupted(dir: &Path, args: &[&str]) -> std::process::ExitStatus {
    let mut child = Command::new(env!("CARGO_BIN_EXE_flexjoint"))
        .current_dir(dir)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while !tree(dir).iter().any(|p| p.contains("flexjoint-tmp")) {
        assert!(started.elapsed().as_secs() < 60, "{args:?} never started");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    assert!(
        Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status()
            .unwrap()
            .success()
    );
    child.wait().unwrap()
}

#[cfg(unix)]
#[test]
fn an_interrupted_run_removes_its_temporaries() {
    let tmp = tempfile::tempdir().unwrap();
    let args = [
        "simulate", "--robot", "scara2", "--plant", "ejm", "--t-end", "50000", "--out", "long.csv",
    ];
    assert_eq!(interrupted(tmp.path(), &args).code(), Some(130));
    assert!(!tmp.path().join("long.csv").exists());
    no_temporaries(tmp.path());
}

#[cfg(unix)]
#[test]
fn an_interrupted_study_leaves_no_folder_no_stage_and_no_lock() {
    let tmp = tempfile::tempdir().unwrap();
    let args = ["study", "--robot", "scara2", "--out", "study"];
    assert_eq!(interrupted(tmp.path(), &args).code(), Some(130));
    assert!(!tmp.path().join("study").exists());
    no_temporaries(tmp.path());
}

#[cfg(unix)]
#[test]
fn a_closed_stdout_ends_quietly_and_a_full_one_is_an_error() {
    // The reader goes away before the command writes its (large) output.
    let mut child = Command::new(env!("CARGO_BIN_EXE_flexjoint"))
        .args(["analyze", "--robot", "scara2", "--q0", "0,0", "--points", "20000"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(141), "{}", stderr(&out));
    // Only the backend note: no error, no panic.
    assert!(
        stderr(&out).lines().all(|l| l.starts_with("backend: ")),
        "{}",
        stderr(&out)
    );

    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_flexjoint"))
        .args(["check", "--robot", "scara2"])
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("stdout: No space left on device"),
        "{}",
        stderr(&out)
    );
}
