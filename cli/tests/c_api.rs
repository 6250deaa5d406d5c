//! `generate --c-api` checked by a real C client: the crate builds as a static and a shared
//! library, a C99 program compiled with `cc -std=c99 -Wall -Werror` against its header calls
//! M(q), g(q), n(q, q̇), two laws and the transfer coefficients, and every number equals
//! `flexjoint eval`, `fl` and `tf` to 1e-15 relative; the closed-form decouplers it reads
//! satisfy their defining identities with `tf`'s G_q at several jω; NULL pointers, an unknown
//! structure and a pair without closed forms are status codes.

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
    {{
        static const int structures[2] = {{FLEXJOINT_DECOUPLER_SIMPLIFIED, FLEXJOINT_DECOUPLER_INVERTED}};
        static const char *names[2] = {{"simplified", "inverted"}};
        double dden[4 * FLEXJOINT_TRANSFER_CAPACITY], dnum[4 * FLEXJOINT_TRANSFER_CAPACITY], dff[4];
        size_t order[4], k;
        char name[32];
        int s;
        for (s = 0; s < 2; s++) {{
            if ({p}_decoupler_pair(q, 0, 1, structures[s], order, dden, dnum, dff) != FLEXJOINT_OK) return 6;
            for (k = 0; k < 4; k++) {{
                sprintf(name, "%s_den%u", names[s], (unsigned)k);
                print(name, dden + k * FLEXJOINT_TRANSFER_CAPACITY, order[k]);
                sprintf(name, "%s_num%u", names[s], (unsigned)k);
                print(name, dnum + k * FLEXJOINT_TRANSFER_CAPACITY, order[k]);
            }}
            sprintf(name, "%s_d", names[s]);
            print(name, dff, 4);
        }}
        printf("bad_structure: %d\n", {p}_decoupler_pair(q, 0, 1, 99, order, dden, dnum, dff));
        printf("no_decoupler_pair: %d\n", {p}_decoupler_pair(q, 1, 0, FLEXJOINT_DECOUPLER_IDEAL, order, dden, dnum, dff));
        printf("null_decoupler: %d\n", {p}_decoupler_pair(q, 0, 1, FLEXJOINT_DECOUPLER_IDEAL, NULL, dden, dnum, dff));
    }}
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

/// p(s) at s = jω, p in descending powers; (re, im).
fn at_jw(p: &[f64], w: f64) -> (f64, f64) {
    p.iter().fold((0.0, 0.0), |(re, im), c| (-im * w + c, re * w))
}

fn mul(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}

fn div(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let d = b.0 * b.0 + b.1 * b.1;
    ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
}

fn abs(a: (f64, f64)) -> f64 {
    a.0.hypot(a.1)
}

/// The decoupler `name` the C client printed, checked against G_q from `tf` by the identities
/// that define it at several jω: G D diagonal (simplified), d12 = G12/G11 and d21 = G21/G22
/// with a unit diagonal (inverted). Returns the worst relative residual.
fn decoupler_identities(out: &str, name: &str, tf: &Value) -> f64 {
    let entry = |k: usize, w: f64| {
        let (a, c) = (
            values(out, &format!("{name}_den{k}")),
            values(out, &format!("{name}_num{k}")),
        );
        let d = values(out, &format!("{name}_d"))[k];
        let a: Vec<f64> = std::iter::once(1.0).chain(a).collect();
        let f = div(at_jw(&c, w), at_jw(&a, w));
        (f.0 + d, f.1)
    };
    let g = |r: usize, c: usize, w: f64| at_jw(&flat(&tf["num"][r][c]), w);
    let mut worst: f64 = 0.0;
    for w in [0.3, 2.0, 17.0, 140.0, 900.0] {
        // The common denominator of G cancels from every identity: numerators suffice.
        let (g00, g01, g10, g11) = (g(0, 0, w), g(0, 1, w), g(1, 0, w), g(1, 1, w));
        let (d00, d01, d10, d11) = (entry(0, w), entry(1, w), entry(2, w), entry(3, w));
        let residuals = if name == "inverted" {
            let (x, y) = (mul(g00, d01), mul(g11, d10));
            [
                abs((x.0 - g01.0, x.1 - g01.1)) / abs(g01),
                abs((y.0 - g10.0, y.1 - g10.1)) / abs(g10),
                abs((d00.0 - 1.0, d00.1)) + abs((d11.0 - 1.0, d11.1)),
            ]
        } else {
            let (x, y) = (mul(g00, d01), mul(g01, d11));
            let (u, v) = (mul(g10, d00), mul(g11, d10));
            [
                abs((x.0 + y.0, x.1 + y.1)) / (abs(x) + abs(y)),
                abs((u.0 + v.0, u.1 + v.1)) / (abs(u) + abs(v)),
                0.0,
            ]
        };
        worst = residuals.into_iter().fold(worst, f64::max);
    }
    worst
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
        for name in ["simplified", "inverted"] {
            let e = decoupler_identities(&out, name, &tf);
            assert!(e <= 1e-12, "{robot} {name} decoupler: residual {e:e}");
            eprintln!("{robot}: {name} decoupler identities hold to {e:.1e}");
        }
        assert!(out.contains("bad_structure: 6\n"), "{out}");
        assert!(out.contains("no_decoupler_pair: 5\n"), "{out}");
        assert!(out.contains("null_decoupler: 1\n"), "{out}");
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
        !header.contains("_law") && !header.contains("transfer_pair") && !header.contains("decoupler_pair"),
        "{header}"
    );
}
