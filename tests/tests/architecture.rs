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
