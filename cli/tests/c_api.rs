//! `generate --c-api` checked by a real C client: the crate builds as a static and a shared
//! library, a C99 program compiled with `cc -std=c99 -Wall -Werror` against its header calls
//! M(q), g(q), n(q, q̇), two laws and the transfer coefficients, and every number equals
//! `flexjoint eval`, `fl` and `tf` to 1e-15 relative; NULL pointers and a pair without closed
//! forms are status codes.

mod common;
use common::flexjoint;
use serde_json::Value;
use std::path::Path;
use std::process::Command;

/// The C compiler: `$CC`, else `cc`; `None` (skipped, saying why) when there is none, unless
/// `$FLEXJOINT_REQUIRE_CLIENTS` is set.
fn c_compiler() -> Option<String> {
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    if Command::new(&cc)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
    {
        return Some(cc);
    }
    common::skip(&format!("no C compiler `{cc}` (set CC)"));
    None
}

/// The client: reads q, q̇, θ, θ̇, v from its arguments, prints one `name: values` line per result.
fn program(p: &str) -> String {
    let up = p.to_ascii_uppercase();
    format!(
        r#"#include <stdio.h>
#include <stdlib.h>
#include "{p}.h"

#define N {up}_JOINTS

static void print(const char *name, const double *x, size_t k) {{
    size_t i;
    printf("%s:", name);
    for (i = 0; i < k; i++) printf(" %.17g", x[i]);
    printf("\n");
}}

/* The outer loop: v from the context, whatever q̈ and q⁽³⁾ are. */
static void constant(void *context, const double *qdd, const double *q3, double *v) {{
    const double *given = (const double *)context;
    size_t i;
    (void)qdd;
    (void)q3;
    for (i = 0; i < N; i++) v[i] = given[i];
}}

int main(int argc, char **argv) {{
    double x[5 * N], m[N * N], g[N], nl[N], tau[N], qdd[N], q3[N];
    double den[FLEXJOINT_TRANSFER_CAPACITY], num[4 * FLEXJOINT_TRANSFER_CAPACITY];
    size_t den_len = 0, num_len = 0, i;
    const double *q = x, *qd = x + N, *theta = x + 2 * N, *thetad = x + 3 * N, *v = x + 4 * N;
    if (argc != 1 + 5 * N) return 2;
    for (i = 0; i < 5 * N; i++) x[i] = strtod(argv[i + 1], NULL);
    if ({p}_mass_matrix(q, m) != FLEXJOINT_OK) return 3;
    if ({p}_gravity_torque(q, g) != FLEXJOINT_OK) return 3;
    if ({p}_nonlinear_effects(q, qd, nl) != FLEXJOINT_OK) return 3;
    print("M", m, N * N);
    print("g", g, N);
    print("n", nl, N);
    if ({p}_elastic_law_state(q, qd, theta, thetad, constant, (void *)v, tau, qdd, q3) != FLEXJOINT_OK) return 4;
    print("tau_elastic", tau, N);
    print("qdd_elastic", qdd, N);
    if ({p}_ejm_law_state(q, qd, theta, thetad, constant, (void *)v, 0, tau, NULL, NULL) != FLEXJOINT_OK) return 4;
    print("tau_ejm", tau, N);
    if ({p}_transfer_pair(q, 0, 1, 0, den, &den_len, num, &num_len) != FLEXJOINT_OK) return 5;
    print("den", den, den_len);
    print("num00", num, num_len);
    print("num01", num + FLEXJOINT_TRANSFER_CAPACITY, num_len);
    print("num11", num + 3 * FLEXJOINT_TRANSFER_CAPACITY, num_len);
    printf("null: %d\n", {p}_mass_matrix(NULL, m));
    printf("no_pair: %d\n", {p}_transfer_pair(q, 1, 0, 0, den, &den_len, num, &num_len));
    for (i = 0; i < N * N; i++) m[i] = 0.0;
    printf("not_pd: %d\n", {p}_solve_mass_matrix(m, g, nl) == FLEXJOINT_NOT_POSITIVE_DEFINITE);
    return 0;
}}
"#
    )
}

fn values(out: &str, name: &str) -> Vec<f64> {
    let line = out
        .lines()
        .find(|l| l.starts_with(&format!("{name}:")))
        .unwrap_or_else(|| panic!("no {name} in {out}"));
    line.split_whitespace().skip(1).map(|v| v.parse().unwrap()).collect()
}

fn flat(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(flat).collect(),
        Value::Number(x) => vec![x.as_f64().unwrap()],
        other => panic!("not numeric: {other}"),
    }
}

fn json(args: &[&str]) -> Value {
    let (ok, out, err) = flexjoint(args);
    assert!(ok, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap()
}

/// The worst |a − b| / |b| (exact zeros must match exactly).
fn worst(a: &[f64], b: &[f64], what: &str) -> f64 {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    a.iter().zip(b).fold(0.0, |w: f64, (x, y)| {
        if *y == 0.0 {
            assert_eq!(*x, 0.0, "{what}");
            w
        } else {
            w.max((x - y).abs() / y.abs())
        }
    })
}

/// Generates the crate with `--c-api` into `dir/crate` (rustfmt-clean) and builds it without
/// a warning; returns its target folder.
fn build(robot_flags: &[&str], dir: &Path) -> std::path::PathBuf {
    let krate = dir.join("crate");
    let mut args = vec!["generate"];
    args.extend(robot_flags);
    args.extend(["--out", krate.to_str().unwrap(), "--c-api"]);
    let (ok, _, err) = flexjoint(&args);
    assert!(ok, "{err}");
    let fmt = Command::new("rustfmt")
        .args(["--edition", "2021", "--check"])
        .arg(krate.join("src/c_api.rs"))
        .output()
        .unwrap();
    assert!(
        fmt.status.success(),
        "src/c_api.rs is not rustfmt's layout: {}",
        String::from_utf8_lossy(&fmt.stdout)
    );
    let target = dir.join("target");
    let build = Command::new(env!("CARGO"))
        .args(["build", "--offline", "--release"])
        .current_dir(&krate)
        .env("CARGO_TARGET_DIR", &target)
        .env_remove("RUSTFLAGS")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&build.stderr);
    assert!(build.status.success(), "{stderr}");
    assert!(
        !stderr.contains("warning"),
        "the C interface builds without a warning: {stderr}"
    );
    target
}

fn check(robot: &str, state: [&str; 5], shared_too: bool) {
    let dir = tempfile::tempdir().unwrap();
    let target = build(&["--robot", robot], dir.path());
    let krate = dir.path().join("crate");
    let lib = format!("{robot}_dynamics");
    let main = dir.path().join("main.c");
    let n = state[0].split(',').count();
    std::fs::write(&main, program(robot)).unwrap();
    let Some(cc) = c_compiler() else { return };
    let include = krate.join("include");
    let mut runs = vec![];
    let static_exe = dir.path().join("static");
    let link_static = Command::new(&cc)
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"])
        .arg(&main)
        .arg("-I")
        .arg(&include)
        .arg(target.join("release").join(format!("lib{lib}.a")))
        .args(["-lm", "-lpthread", "-ldl", "-o"])
        .arg(&static_exe)
        .output()
        .unwrap();
    assert!(
        link_static.status.success(),
        "{}",
        String::from_utf8_lossy(&link_static.stderr)
    );
    runs.push((static_exe, None));
    if shared_too {
        let shared_exe = dir.path().join("shared");
        let link = Command::new(&cc)
            .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"])
            .arg(&main)
            .arg("-I")
            .arg(&include)
            .arg("-L")
            .arg(target.join("release"))
            .arg(format!("-l{lib}"))
            .arg("-o")
            .arg(&shared_exe)
            .output()
            .unwrap();
        assert!(link.status.success(), "{}", String::from_utf8_lossy(&link.stderr));
        runs.push((shared_exe, Some(target.join("release"))));
    }
    let numbers: Vec<&str> = state.iter().flat_map(|s| s.split(',')).collect();
    let [q, qd, theta, thetad, v] = state;
    let eval = json(&["eval", "--robot", robot, "--q", q, "--qd", qd]);
    let fl = |law: &str| {
        json(&[
            "fl", "--robot", robot, "--law", law, "--q", q, "--qd", qd, "--theta", theta, "--thetad", thetad, "--v", v,
        ])
    };
    let (elastic, ejm) = (fl("elastic"), fl("ejm"));
    let tf = json(&["tf", "--robot", robot, "--q", q, "--pair", "1,2"]);
    for (exe, library_path) in runs {
        let mut cmd = Command::new(&exe);
        cmd.args(&numbers);
        if let Some(p) = &library_path {
            cmd.env("LD_LIBRARY_PATH", p);
        }
        let run = cmd.output().unwrap();
        let out = String::from_utf8_lossy(&run.stdout);
        assert!(
            run.status.success(),
            "{}: status {:?}: {out}",
            exe.display(),
            run.status.code()
        );
        let pairs = [
            ("M", flat(&eval["M"])),
            ("g", flat(&eval["g"])),
            ("n", flat(&eval["n"])),
            ("tau_elastic", flat(&elastic["tau"])),
            ("qdd_elastic", flat(&elastic["qdd"])),
            ("tau_ejm", flat(&ejm["tau"])),
            ("den", flat(&tf["den"])),
            ("num00", flat(&tf["num"][0][0])),
            ("num01", flat(&tf["num"][0][1])),
            ("num11", flat(&tf["num"][1][1])),
        ];
        for (name, reference) in pairs {
            let e = worst(&values(&out, name), &reference, name);
            assert!(e <= 1e-15, "{robot} {name}: {e:e}");
        }
        assert!(out.contains("null: 1\n"), "{out}");
        assert!(out.contains("no_pair: 5\n"), "{out}");
        assert!(out.contains("not_pd: 1\n"), "{out}");
        eprintln!(
            "{robot}: {} ({}) equals eval, fl and tf",
            exe.display(),
            if library_path.is_some() { "shared" } else { "static" }
        );
    }
    let header = std::fs::read_to_string(include.join(format!("{robot}.h"))).unwrap();
    assert!(header.contains(&format!("#define {}_JOINTS {n}", robot.to_ascii_uppercase())));
    assert!(Path::new(&target.join("release").join(format!("lib{lib}.so"))).is_file());
}

#[test]
fn a_c_program_calls_the_generated_dynamics_and_gets_flexjoint_s_numbers() {
    check("scara2", ["0.1,0.2", "0.3,-0.1", "0.11,0.19", "0.2,0", "1,2"], true);
    check(
        "ur5",
        [
            "0.1,-0.4,0.8,0.3,-1.2,0.5",
            "1,0.2,-0.3,0.4,0,0.1",
            "0.1001,-0.4002,0.8003,0.3,-1.2,0.5001",
            "0.9,0.2,-0.3,0.4,0.1,0",
            "1,2,3,-1,0,0.5",
        ],
        false,
    );
}

#[test]
fn a_rigid_robot_gets_the_quantities_without_the_laws() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("../robot-descriptions/ur5/robot.urdf");
    build(&["--urdf", urdf.to_str().unwrap()], dir.path());
    let header = std::fs::read_to_string(dir.path().join("crate/include/ur5.h")).unwrap();
    assert!(header.contains("int ur5_mass_matrix(const double *q, double *out);"));
    assert!(header.contains("int ur5_gravity_stiffness(const double *q, double *out);"));
    assert!(
        !header.contains("_law") && !header.contains("transfer_pair"),
        "{header}"
    );
}
