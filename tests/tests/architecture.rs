//! The crate split holds: the runtime depends on the model and the symbolic core, never on
//! the code generator or its syn/quote/prettyplease/tera.

fn dependencies(manifest: &str) -> Vec<String> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(manifest);
    let t: toml::Table = toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    ["dependencies", "dev-dependencies", "build-dependencies"]
        .iter()
        .filter_map(|s| t.get(*s).and_then(|v| v.as_table()))
        .flat_map(|d| d.keys().cloned())
        .collect()
}

#[test]
fn the_runtime_does_not_depend_on_the_generator() {
    let deps = dependencies("runtime/Cargo.toml");
    for banned in [
        "flexjoint-codegen",
        "syn",
        "quote",
        "prettyplease",
        "tera",
        "proc-macro2",
    ] {
        assert!(
            !deps.iter().any(|d| d == banned),
            "runtime depends on {banned}: {deps:?}"
        );
    }
    assert!(deps.iter().any(|d| d == "flexjoint-model") && deps.iter().any(|d| d == "flexjoint-symbolic"));
    for krate in ["model/Cargo.toml", "symbolic/Cargo.toml"] {
        let deps = dependencies(krate);
        assert!(
            !deps
                .iter()
                .any(|d| ["flexjoint-codegen", "syn", "quote", "prettyplease", "tera"].contains(&d.as_str())),
            "{krate}: {deps:?}"
        );
    }
}

/// Every `.rs` file under the given workspace folders, with its text.
fn sources(dirs: &[&str]) -> Vec<(std::path::PathBuf, String)> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut out = Vec::new();
    let mut stack: Vec<std::path::PathBuf> = dirs.iter().map(|d| root.join(d)).collect();
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let text = std::fs::read_to_string(&path).unwrap();
                out.push((path, text));
            }
        }
    }
    out
}

/// One implementation per algorithm: one RK4 step, one zero-order-hold discretization (the
/// only matrix exponential), one phase unwrapping, across the runtime and the CLI.
#[test]
fn each_algorithm_is_implemented_once() {
    let files = sources(&["runtime/src", "study/src", "cli/src"]);
    for (what, needle, home) in [
        ("an RK4 stage", "let k4 = ", "integrate.rs"),
        ("a matrix exponential", ".exp()", "discretize.rs"),
        ("a phase unwrapping", "360.0 * ((", "frequency.rs"),
    ] {
        let hits: Vec<_> = files
            .iter()
            .filter(|(_, text)| text.contains(needle))
            .map(|(p, _)| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(hits, [home], "{what} (`{needle}`) appears in {hits:?}");
    }
    // The linear-systems code lives in one module tree.
    for (path, text) in &files {
        let inside = path.components().any(|c| c.as_os_str() == "lti");
        for item in [
            "pub struct Poly",
            "pub struct Rational",
            "pub struct StateSpace",
            "pub struct Tf2",
            "pub fn margins",
        ] {
            assert!(
                inside || !text.contains(item),
                "{item} outside runtime/src/lti: {}",
                path.display()
            );
        }
    }
}

/// Errors cross the crates' boundaries as typed enums (thiserror), never as strings: no
/// function of the model, symbolic core, generator, runtime or CLI returns `Result<_, String>`
/// (the proc-macro's diagnostic text is the one string error, and it stays inside the macro).
#[test]
fn errors_are_typed() {
    for (path, text) in sources(&[
        "runtime/src",
        "study/src",
        "cli/src",
        "model/src",
        "symbolic/src",
        "codegen/src",
    ]) {
        for (k, line) in text.lines().enumerate() {
            let string_error = line.contains("Result<") && line.contains(", String>") && !line.contains("Map<");
            assert!(!string_error, "{}:{}: {}", path.display(), k + 1, line.trim());
        }
    }
}
