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
        "dynamics/src",
        "runtime/src",
        "study/src",
        "cli/src",
        "model/src",
        "symbolic/src",
        "codegen/src",
        "fmu/src",
        "python/src",
    ]) {
        for (k, line) in text.lines().enumerate() {
            let string_error = line.contains("Result<") && line.contains(", String>") && !line.contains("Map<");
            assert!(!string_error, "{}:{}: {}", path.display(), k + 1, line.trim());
        }
    }
}

/// The module a source file is, as a path below its crate root (`lti::poly`, `lti` for
/// `lti/mod.rs`, `` for `lib.rs`).
fn module_of(src: &std::path::Path, file: &std::path::Path) -> String {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if matches!(parts.last().map(String::as_str), Some("mod" | "lib" | "main")) {
        parts.pop();
    }
    parts.join("::")
}

/// The module paths a file's code names: `crate::a::b…` and `super::…`, resolved to the
/// longest known module; comments and the trailing `#[cfg(test)]` module are not read.
fn imports(
    module: &str,
    text: &str,
    modules: &std::collections::BTreeSet<String>,
) -> std::collections::BTreeSet<String> {
    let code = text.split("#[cfg(test)]").next().unwrap_or("");
    let parent = module.rsplit_once("::").map_or("", |(p, _)| p);
    let mut out = std::collections::BTreeSet::new();
    for line in code.lines().map(str::trim).filter(|l| !l.starts_with("//")) {
        for (prefix, base) in [("crate::", ""), ("super::", parent)] {
            let mut rest = line;
            while let Some(at) = rest.find(prefix) {
                let after = &rest[at + prefix.len()..];
                let path: String = after
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                    .collect();
                let mut segments: Vec<&str> = if base.is_empty() {
                    vec![]
                } else {
                    base.split("::").collect()
                };
                let mut best = None;
                for seg in path.split("::").filter(|s| !s.is_empty()) {
                    segments.push(seg);
                    let candidate = segments.join("::");
                    if modules.contains(&candidate) {
                        best = Some(candidate);
                    }
                }
                if let Some(target) = best.filter(|t| t != module) {
                    out.insert(target);
                }
                rest = after;
            }
        }
    }
    out
}

/// No import circles between the files of a crate (a file naming another's items while the
/// other names its own): each crate's modules form a directed acyclic graph.
#[test]
fn no_import_circles() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for krate in [
        "dynamics",
        "model",
        "symbolic",
        "codegen",
        "generated",
        "runtime",
        "study",
        "fmu",
        "cli",
        "macros",
    ] {
        let src = root.join(krate).join("src");
        let files = sources(&[&format!("{krate}/src")]);
        let modules: std::collections::BTreeSet<String> = files.iter().map(|(p, _)| module_of(&src, p)).collect();
        let graph: std::collections::BTreeMap<String, std::collections::BTreeSet<String>> = files
            .iter()
            .map(|(p, text)| {
                let m = module_of(&src, p);
                let deps = imports(&m, text, &modules);
                (m, deps)
            })
            .collect();
        // Depth-first search with colours; a grey node reached again closes a circle.
        fn visit<'a>(
            node: &'a str,
            graph: &'a std::collections::BTreeMap<String, std::collections::BTreeSet<String>>,
            colour: &mut std::collections::BTreeMap<&'a str, u8>,
            path: &mut Vec<&'a str>,
        ) -> Option<Vec<String>> {
            colour.insert(node, 1);
            path.push(node);
            for next in graph.get(node).into_iter().flatten() {
                match colour.get(next.as_str()) {
                    Some(1) => {
                        let start = path.iter().position(|p| *p == next).unwrap();
                        let mut circle: Vec<String> = path[start..].iter().map(|s| s.to_string()).collect();
                        circle.push(next.clone());
                        return Some(circle);
                    }
                    Some(_) => {}
                    None => {
                        if let Some(c) = visit(next, graph, colour, path) {
                            return Some(c);
                        }
                    }
                }
            }
            path.pop();
            colour.insert(node, 2);
            None
        }
        let mut colour = std::collections::BTreeMap::new();
        for node in graph.keys() {
            if !colour.contains_key(node.as_str()) {
                let circle = visit(node, &graph, &mut colour, &mut Vec::new());
                assert!(
                    circle.is_none(),
                    "{krate}: import circle {}",
                    circle.unwrap().join(" -> ")
                );
            }
        }
    }
}

/// The repository explains itself: no source, manifest, template or description comment
/// cites a file outside it (the notes and the thesis beside the checkout), and every
/// `docs/…` page a comment cites exists.
#[test]
fn comments_cite_only_the_repository() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut stack = vec![root.clone()];
    let mut checked = 0;
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if path.is_dir() {
                if !name.starts_with('.') && name != "target" {
                    stack.push(path);
                }
                continue;
            }
            let ext = path
                .extension()
                .map(|e| e.to_string_lossy().into_owned())
                .unwrap_or_default();
            if !["rs", "toml", "tera", "py", "sh", "c", "cpp", "urdf"].contains(&ext.as_str()) {
                continue;
            }
            let Ok(text) = std::fs::read_to_string(&path) else {
                continue;
            };
            checked += 1;
            for (k, line) in text.lines().enumerate() {
                // Spelled in pieces so that this line does not cite them itself.
                for outside in [
                    concat!("SPEC", "-NOTES"),
                    concat!("../", "shared"),
                    concat!("shared", "/seed"),
                ] {
                    assert!(
                        !line.contains(outside),
                        "{}:{}: cites `{outside}`: {}",
                        path.display(),
                        k + 1,
                        line.trim()
                    );
                }
                let mut rest = line;
                while let Some(at) = rest.find("docs/") {
                    let page: String = rest[at..]
                        .chars()
                        .take_while(|c| c.is_alphanumeric() || "/_-.".contains(*c))
                        .collect();
                    let page = page.trim_end_matches('.');
                    if page.ends_with(".md") {
                        assert!(
                            root.join(page).is_file(),
                            "{}:{}: cites {page}, which does not exist",
                            path.display(),
                            k + 1
                        );
                    }
                    rest = &rest[at + 5..];
                }
            }
        }
    }
    assert!(checked > 100, "only {checked} files read");
}

/// One dynamics interface: the quantities are listed once (`QuantityKind`, in the dynamics
/// crate), the typed methods are written once (the trait's provided methods, on top of its
/// one entry point `evaluate`), and no second trait for "what a plant integrates" exists.
/// The generator emits its overrides from the table; hand-written backends (the run-time
/// tape, the numeric reference, joint-pair views, diagnostic plants, tests) implement
/// `evaluate` only.
#[test]
fn the_dynamics_interface_is_written_once() {
    let files = sources(&[
        "dynamics/src",
        "generated/src",
        "runtime/src",
        "study/src",
        "cli/src",
        "tests/tests",
    ]);
    for (what, needle, home) in [
        ("a typed quantity method", concat!("fn mass_", "matrix(&self"), "lib.rs"),
        (
            "a typed quantity method",
            concat!("fn inverse_dynamics_", "ddot("),
            "lib.rs",
        ),
        (
            "the list of quantities",
            concat!("enum Quantity", "Kind"),
            "quantity.rs",
        ),
    ] {
        let hits: Vec<_> = files
            .iter()
            .filter(|(_, text)| text.contains(needle))
            .map(|(p, _)| {
                p.strip_prefix(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(".."))
                    .unwrap_or(p)
                    .display()
                    .to_string()
            })
            .collect();
        assert_eq!(hits.len(), 1, "{what} (`{needle}`) is written in {hits:?}");
        assert!(
            hits[0].ends_with(home) && hits[0].starts_with("dynamics/src/"),
            "{what} lives in {hits:?}"
        );
    }
    for (path, text) in &files {
        assert!(
            !text.contains(concat!("trait ", "Dynamics<")),
            "{}: a second dynamics trait (plants take RigidDynamics)",
            path.display()
        );
    }
    // The interface crate is no_std and depends on nothing but libm.
    let deps = dependencies("dynamics/Cargo.toml");
    assert_eq!(deps, ["libm"], "flexjoint-dynamics depends on {deps:?}");
}

/// The CLI renders, the study computes: the CLI's study module (`cli/src/commands/study/`)
/// runs the study through its one entry point (`flexjoint_study::session`) and otherwise
/// names only result types, their views and the renderers — no design, simulation,
/// robustness run, finding, statistic or frequency-response algorithm of the runtime or the
/// study crate.
#[test]
fn the_cli_study_module_calls_no_computation() {
    // Paths the module may name: the session, result types and their views, formatting.
    // `a::b::{c, d}` names `a::b::c` and `a::b::d` (one level of braces, on one line).
    fn paths(after: &str) -> Vec<String> {
        let head: String = after
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
            .collect();
        match after[head.len()..].strip_prefix('{') {
            Some(list) => list
                .split('}')
                .next()
                .unwrap_or("")
                .split(',')
                .map(|item| item.split_whitespace().collect::<String>())
                .filter(|item| !item.is_empty())
                .map(|item| format!("{head}{item}"))
                .collect(),
            None => vec![head],
        }
    }
    let allowed_study = [
        "session",
        "axes::AxesConfig",
        "axes::AxesResult",
        "axes::CouplingMap",
        "axes::HoldsBest",
        "axes::Interaction",
        "axes::ROUND_OFF",
        "axes::Undecided",
        "Actuators",
        "LoopSetting",
        "Experiment",
        "OUTPUTS",
        "Scheme",
        "StudyConfig",
        "StudyResult",
        "Subject",
        "System",
        "Trace",
        "num",
        "output_name",
        "Progress",
        "findings::Finding",
        "findings::Topic",
        "findings::KeyNumber",
        "findings::ThesisFinding",
        "findings::Findings",
        "findings::profile_name",
        "findings::NONLINEAR_GOAL",
        "loops::TuningRow",
        "frequency::Mat2",
        "frequency::bode",
        "frequency::BodeEntry",
        "frequency::self",
        "robustness::",
        "thesis::",
        "stats::BoxPlot",
        "verdict::",
        "records::",
        "Verdict",
    ];
    let allowed_runtime = [
        "lti::Output",
        "lti::C64",
        "metrics::StepMetrics",
        "pid::",
        "trajectory::Profile",
        "tune::Tuned",
        "tune::Spec",
        "lti::Margins",
        "pair::JointPair",
        "csv::",
    ];
    // Study functions that compute, named anywhere (`robustness::` is otherwise allowed
    // for its result types).
    let computing = [
        concat!("robustness::", "run"),
        concat!("design_", "all"),
        concat!("quan", "tile("),
        concat!("unwrap_", "degrees"),
        concat!("findings::", "findings("),
        concat!("findings::", "thesis_findings("),
        concat!("findings::", "key_numbers("),
        concat!("thesis::", "comparison("),
        concat!("flexjoint_study::", "run("),
        concat!("axes::", "run("),
    ];
    let files = sources(&["cli/src/commands/study"]);
    assert!(files.len() >= 5, "the CLI's study module moved: {}", files.len());
    for (path, text) in &files {
        let code = text.split("#[cfg(test)]").next().unwrap_or("");
        // The code without comments, on one line (imports span lines).
        let flat: String = code
            .lines()
            .filter(|l| !l.trim_start().starts_with("//"))
            .collect::<Vec<_>>()
            .join(" ");
        for (krate, allowed) in [
            ("flexjoint_study::", &allowed_study[..]),
            ("flexjoint_runtime::", &allowed_runtime[..]),
        ] {
            let mut rest = flat.as_str();
            while let Some(at) = rest.find(krate) {
                let after = &rest[at + krate.len()..];
                for named in paths(after) {
                    assert!(
                        allowed.iter().any(|a| named.starts_with(a)),
                        "{}: the CLI's study module names `{krate}{named}`, not a result type or renderer",
                        path.display(),
                    );
                }
                rest = after;
            }
        }
        for (k, line) in code
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim_start().starts_with("//"))
        {
            for c in computing {
                assert!(
                    !line.contains(c),
                    "{}:{}: the CLI's study module computes (`{c}`): {}",
                    path.display(),
                    k + 1,
                    line.trim()
                );
            }
        }
    }
}
