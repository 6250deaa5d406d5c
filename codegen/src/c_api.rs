//! The C interface of a generated crate (`generate --c-api`): `src/c_api.rs` with one
//! `extern "C"` function per quantity of the table, per law and for the transfer
//! coefficients, and `include/<robot>.h` declaring them. Both come from one list
//! ([`functions`]), so the header and the library cannot disagree.

use crate::GenerateError;
use crate::dynamics::{Layout, QuantityKind};
use crate::emit::one_line;
use crate::model::RobotModel;

/// A parameter of a C function: its C type and name.
struct Param {
    c_type: String,
    name: &'static str,
    rust_type: String,
}

/// One C function: its name after the robot's prefix, what it does, and the Rust body.
struct Function {
    name: String,
    doc: Vec<String>,
    params: Vec<Param>,
    body: String,
}

fn joint_in(name: &'static str) -> Param {
    Param {
        c_type: "const double *".into(),
        name,
        rust_type: "*const f64".into(),
    }
}

fn out(name: &'static str) -> Param {
    Param {
        c_type: "double *".into(),
        name,
        rust_type: "*mut f64".into(),
    }
}

/// `c_type` as written before the name (`size_t`, `void *`).
fn scalar(c_type: &str, name: &'static str, rust_type: &str) -> Param {
    Param {
        c_type: if c_type.ends_with('*') {
            c_type.into()
        } else {
            format!("{c_type} ")
        },
        name,
        rust_type: rust_type.into(),
    }
}

fn layout_words(k: QuantityKind, n: usize) -> String {
    match k.layout() {
        Layout::Scalar => "1 number".into(),
        Layout::Vector => format!("{n} numbers, one per joint"),
        Layout::Matrix => format!("{} numbers, {n} × {n} row-major", n * n),
        Layout::Tensor3 => format!("{} numbers, [i][j][k] row-major", n * n * n),
    }
}

/// Every C function of the robot's crate, in header order.
fn functions(model: &RobotModel, provided: &[&str], prefix: &str) -> Vec<Function> {
    let n = model.dof();
    let mut fs = Vec::new();
    for k in QuantityKind::ALL.iter().filter(|k| provided.contains(&k.name())) {
        let args = k.arg_names();
        let mut params: Vec<Param> = args.iter().map(|a| joint_in(a)).collect();
        params.push(out("out"));
        let names: Vec<&str> = args.to_vec();
        fs.push(Function {
            name: format!("{prefix}_{}", k.name()),
            doc: vec![
                one_line(k.doc()),
                format!(
                    "{}: {n} numbers{}; out: {}.",
                    names.join(", "),
                    if names.len() > 1 { " each" } else { "" },
                    layout_words(*k, n)
                ),
            ],
            params,
            // rustfmt lays out a call whose arguments pass 60 columns vertically.
            body: if format!("QuantityKind::{k:?}, [{}], out", names.join(", ")).len() <= 60 {
                format!(
                    "unsafe {{ quantity(QuantityKind::{k:?}, [{}], out) }}",
                    names.join(", ")
                )
            } else {
                format!(
                    "let args = [{}];\nunsafe {{ quantity(QuantityKind::{k:?}, args, out) }}",
                    names.join(", ")
                )
            },
        });
    }
    fs.push(Function {
        name: format!("{prefix}_solve_mass_matrix"),
        doc: vec![
            format!("Solves M x = b by the unrolled LDLᵀ (m: {} numbers, row-major).", n * n),
            "Returns FLEXJOINT_NOT_POSITIVE_DEFINITE when M is not positive definite.".into(),
        ],
        params: vec![joint_in("m"), joint_in("b"), out("x")],
        body: "unsafe { solve(m, b, x) }".into(),
    });
    if model.transmissions.is_none() {
        return fs;
    }
    let laws = [
        ("elastic", "(3.8), elastic joints (2.36): q⁽⁴⁾ = v", 4),
        (
            "direct_damped",
            "(3.24, corrected), direct elastic-damped joints (2.50): q⁽⁴⁾ = v",
            4,
        ),
        (
            "relative_damped",
            "(3.30, corrected), relative elastic-damped joints (2.44): q⁽³⁾ = v",
            3,
        ),
        ("ejm", "of the industrial model (5.1), smooth part: q⁽³⁾ = v", 3),
    ];
    for (law, what, degree) in laws {
        let mut params = vec![joint_in("q"), joint_in("qd"), joint_in("theta"), joint_in("thetad")];
        params.push(Param {
            c_type: format!("{prefix}_outer_loop "),
            name: "outer",
            rust_type: "OuterLoop".into(),
        });
        params.push(scalar("void *", "context", "*mut c_void"));
        let ejm = law == "ejm";
        if ejm {
            params.push(scalar("int", "friction_feedforward", "c_int"));
        }
        params.extend([out("tau"), out("qdd"), out("q3")]);
        let (ff, ff_arg) = if ejm {
            ("let ff = friction_feedforward != 0;\n", ", ff")
        } else {
            ("", "")
        };
        fs.push(Function {
            name: format!("{prefix}_{law}_law_state"),
            doc: vec![
                format!("The law {what}, from the measured state (q, q̇, θ, θ̇), link side."),
                "outer(context, qdd, q3, v) receives q̈ and q⁽³⁾ of the state and writes v.".into(),
                format!(
                    "tau: the link-side motor torques; qdd, q3 (may be NULL): q̈ and {} as the law used them.",
                    if degree == 4 { "q⁽³⁾" } else { "the commanded v" }
                ),
            ],
            params,
            body: format!(
                "let Some(s) = (unsafe {{ state(q, qd, theta, thetad) }}) else {{\n    return FLEXJOINT_NULL_ARGUMENT;\n}};\nlet (Some(outer), false) = (outer, tau.is_null()) else {{\n    return FLEXJOINT_NULL_ARGUMENT;\n}};\nlet outer = outer_loop(outer, context);\n{ff}let law = Robot.{law}_law_state(s.q, s.qd, s.theta, s.thetad, outer{ff_arg});\nunsafe {{ write_law(law, tau, qdd, q3) }}"
            ),
        });
    }
    // The laws in the linearizing coordinates, v given.
    for (law, fourth, fallible) in [
        ("elastic", "q3", false),
        ("direct_damped", "q3", false),
        ("relative_damped", "theta", true),
        ("ejm", "theta", true),
    ] {
        let params = vec![
            joint_in("q"),
            joint_in("qd"),
            joint_in("qdd"),
            joint_in(fourth),
            joint_in("v"),
            out("tau"),
        ];
        let call = format!("Robot.{law}_law(q, qd, qdd, {fourth}, v)");
        let result = if fallible {
            format!(
                "match {call} {{\n    Ok(t) => {{\n        *tau = t;\n        FLEXJOINT_OK\n    }}\n    Err(e) => status(e),\n}}"
            )
        } else {
            format!("*tau = {call};\nFLEXJOINT_OK")
        };
        fs.push(Function {
            name: format!("{prefix}_{law}_law"),
            doc: vec![format!(
                "The same law from the linearizing coordinates (q, q̇, q̈, {}) and v; tau: link-side torques.",
                if fourth == "q3" { "q⁽³⁾" } else { "θ" }
            )],
            params,
            body: format!(
                "let args = unsafe {{ (vector(q), vector(qd), vector(qdd), vector({fourth}), vector(v)) }};\nlet (Some(q), Some(qd), Some(qdd), Some({fourth}), Some(v)) = args else {{\n    return FLEXJOINT_NULL_ARGUMENT;\n}};\nlet Some(tau) = (unsafe {{ vector_mut(tau) }}) else {{\n    return FLEXJOINT_NULL_ARGUMENT;\n}};\n{result}"
            ),
        });
    }
    fs.push(Function {
        name: format!("{prefix}_transfer_pair"),
        doc: vec![
            "The closed-form 2×2 transfer matrix of joints i < j (0-based) at q, the others locked:".into(),
            "from the motor torques to q, or to θ when theta != 0 (docs/model.md §4 of flexjoint).".into(),
            "den: FLEXJOINT_TRANSFER_CAPACITY numbers, descending powers of s, monic, *den_len used;".into(),
            "num: 4 × FLEXJOINT_TRANSFER_CAPACITY numbers, [i][j][k], *num_len used per entry.".into(),
            "Returns FLEXJOINT_NO_SUCH_PAIR for a pair without closed forms.".into(),
        ],
        params: vec![
            joint_in("q"),
            scalar("size_t", "i", "usize"),
            scalar("size_t", "j", "usize"),
            scalar("int", "theta", "c_int"),
            out("den"),
            scalar("size_t *", "den_len", "*mut usize"),
            out("num"),
            scalar("size_t *", "num_len", "*mut usize"),
        ],
        body: "unsafe { transfer(q, i, j, theta, den, den_len, num, num_len) }".into(),
    });
    fs.push(Function {
        name: format!("{prefix}_decoupler_pair"),
        doc: vec![
            "The closed-form coefficients of the dynamic decoupler `structure` (FLEXJOINT_DECOUPLER_*)".into(),
            "designed on G_q of joints i < j (0-based) at q, the others locked (docs/decouplers.md of".into(),
            "flexjoint): entry k = 2 r + c of D is D_k + c_k(s)/a_k(s), a_k(s) = s^n + a_1 s^(n-1) + … + a_n.".into(),
            "order: 4 sizes n; den: 4 × FLEXJOINT_TRANSFER_CAPACITY numbers, a_1…a_n of entry k from".into(),
            "k × FLEXJOINT_TRANSFER_CAPACITY; num: the same for c_1…c_n; feedthrough: 4 numbers D_k.".into(),
            "Inverted: entries 1 and 2 hold the loop's d12 = G12/G11 and d21 = G21/G22, the diagonal 1.".into(),
            "Returns FLEXJOINT_NO_SUCH_PAIR for a pair or structure without closed forms (the robot".into(),
            format!(
                "has more than {} joints, or the structure is improper there), FLEXJOINT_INVALID_ARGUMENT",
                crate::decoupler::LPV_CLOSED_FORM_MAX_JOINTS
            ),
            "for an unknown structure.".into(),
        ],
        params: vec![
            joint_in("q"),
            scalar("size_t", "i", "usize"),
            scalar("size_t", "j", "usize"),
            scalar("int", "structure", "c_int"),
            scalar("size_t *", "order", "*mut usize"),
            out("den"),
            out("num"),
            out("feedthrough"),
        ],
        body: "unsafe { decoupler(q, i, j, structure, order, den, num, feedthrough) }".into(),
    });
    fs
}

/// What every entry point shares (status codes, null checks, the quantity call).
const HELPERS: &str = r#"/// Success.
pub const FLEXJOINT_OK: c_int = 0;
/// A pointer argument was NULL.
pub const FLEXJOINT_NULL_ARGUMENT: c_int = 1;
/// M(q) is not positive definite (or not finite) at q.
pub const FLEXJOINT_NOT_POSITIVE_DEFINITE: c_int = 2;
/// A damping the law divides by is zero.
pub const FLEXJOINT_ZERO_DAMPING: c_int = 3;
/// The quantity could not be evaluated (the arguments do not fit it).
pub const FLEXJOINT_EVALUATION_FAILED: c_int = 4;
/// No closed-form transfer matrix (or decoupler) for the joint pair.
pub const FLEXJOINT_NO_SUCH_PAIR: c_int = 5;
/// An argument outside its range (an unknown decoupler structure).
pub const FLEXJOINT_INVALID_ARGUMENT: c_int = 6;

static ZERO: [f64; N] = [0.0; N];

/// The joint vector at `p`, `None` for NULL.
unsafe fn vector<'a>(p: *const f64) -> Option<&'a [f64; N]> {
    // SAFETY: a non-null pointer holds N doubles (the header's contract).
    unsafe { p.cast::<[f64; N]>().as_ref() }
}

/// The writable joint vector at `p`, `None` for NULL.
unsafe fn vector_mut<'a>(p: *mut f64) -> Option<&'a mut [f64; N]> {
    // SAFETY: as in `vector`, writable.
    unsafe { p.cast::<[f64; N]>().as_mut() }
}

/// `kind` at the joint vectors `args` into `out` (its number of outputs).
unsafe fn quantity<const K: usize>(
    kind: QuantityKind,
    args: [*const f64; K],
    out: *mut f64,
) -> c_int {
    let mut arrays: [&[f64; N]; K] = [&ZERO; K];
    for (a, p) in arrays.iter_mut().zip(args) {
        match unsafe { vector(p) } {
            Some(v) => *a = v,
            None => return FLEXJOINT_NULL_ARGUMENT,
        }
    }
    if out.is_null() {
        return FLEXJOINT_NULL_ARGUMENT;
    }
    // SAFETY: `out` holds the quantity's outputs (the header says how many).
    let out = unsafe { core::slice::from_raw_parts_mut(out, kind.outputs(N)) };
    match Robot.evaluate(kind, &arrays, out) {
        Ok(()) => FLEXJOINT_OK,
        Err(_) => FLEXJOINT_EVALUATION_FAILED,
    }
}

/// M x = b.
unsafe fn solve(m: *const f64, b: *const f64, x: *mut f64) -> c_int {
    // SAFETY: m holds N × N doubles, b and x N each (the header's contract).
    let (Some(m), Some(b), Some(x)) = (
        unsafe { m.cast::<[[f64; N]; N]>().as_ref() },
        unsafe { vector(b) },
        unsafe { vector_mut(x) },
    ) else {
        return FLEXJOINT_NULL_ARGUMENT;
    };
    match Robot.solve_mass_matrix(m, b) {
        Some(v) => {
            *x = v;
            FLEXJOINT_OK
        }
        None => FLEXJOINT_NOT_POSITIVE_DEFINITE,
    }
}
"#;

/// What the laws and the transfer coefficients share (elastic robots only).
const ELASTIC_HELPERS: &str = r#"
/// The outer loop of a law: `outer(context, qdd, q3, v)` writes v from q̈ and q⁽³⁾.
pub type OuterLoop = Option<unsafe extern "C" fn(*mut c_void, *const f64, *const f64, *mut f64)>;

/// A measured state (q, q̇, θ, θ̇).
struct State<'a> {
    q: &'a [f64; N],
    qd: &'a [f64; N],
    theta: &'a [f64; N],
    thetad: &'a [f64; N],
}

/// The state at four pointers, `None` when one is NULL.
unsafe fn state<'a>(
    q: *const f64,
    qd: *const f64,
    theta: *const f64,
    thetad: *const f64,
) -> Option<State<'a>> {
    unsafe {
        Some(State {
            q: vector(q)?,
            qd: vector(qd)?,
            theta: vector(theta)?,
            thetad: vector(thetad)?,
        })
    }
}

/// The C outer loop as the law's closure.
fn outer_loop(
    outer: unsafe extern "C" fn(*mut c_void, *const f64, *const f64, *mut f64),
    context: *mut c_void,
) -> impl FnOnce(&[f64; N], &[f64; N]) -> [f64; N] {
    move |qdd, q3| {
        let mut v = [0.0; N];
        // SAFETY: the caller's callback, given three arrays of N doubles.
        unsafe { outer(context, qdd.as_ptr(), q3.as_ptr(), v.as_mut_ptr()) };
        v
    }
}

fn status(e: LawError) -> c_int {
    match e {
        LawError::MassMatrixNotPositiveDefinite => FLEXJOINT_NOT_POSITIVE_DEFINITE,
        LawError::ZeroDamping(_) => FLEXJOINT_ZERO_DAMPING,
    }
}

/// A law's output into `tau` and, where not NULL, `qdd` and `q3`.
unsafe fn write_law(
    r: Result<LawOutput<N>, LawError>,
    tau: *mut f64,
    qdd: *mut f64,
    q3: *mut f64,
) -> c_int {
    match r {
        Ok(o) => {
            for (p, v) in [(tau, o.tau), (qdd, o.qdd), (q3, o.q3)] {
                if let Some(out) = unsafe { vector_mut(p) } {
                    *out = v;
                }
            }
            FLEXJOINT_OK
        }
        Err(e) => status(e),
    }
}

/// The pair's transfer coefficients into capacity-sized arrays.
unsafe fn transfer(
    q: *const f64,
    i: usize,
    j: usize,
    theta: c_int,
    den: *mut f64,
    den_len: *mut usize,
    num: *mut f64,
    num_len: *mut usize,
) -> c_int {
    let Some(q) = (unsafe { vector(q) }) else {
        return FLEXJOINT_NULL_ARGUMENT;
    };
    if den.is_null() || den_len.is_null() || num.is_null() || num_len.is_null() {
        return FLEXJOINT_NULL_ARGUMENT;
    }
    let Some(t) = Robot.transfer_pair(q, i, j, theta != 0) else {
        return FLEXJOINT_NO_SUCH_PAIR;
    };
    // SAFETY: den holds the capacity, num four times it (the header's contract).
    let (den_out, num_out) = unsafe {
        (
            core::slice::from_raw_parts_mut(den, t.den.len()),
            core::slice::from_raw_parts_mut(num, 4 * t.den.len()),
        )
    };
    den_out.copy_from_slice(&t.den);
    for (o, v) in num_out.iter_mut().zip(t.num.iter().flatten().flatten()) {
        *o = *v;
    }
    // SAFETY: non-null, writable.
    unsafe {
        *den_len = t.den_len;
        *num_len = t.num_len;
    }
    FLEXJOINT_OK
}

/// The pair's closed-form decoupler into capacity-sized arrays.
unsafe fn decoupler(
    q: *const f64,
    i: usize,
    j: usize,
    structure: c_int,
    order: *mut usize,
    den: *mut f64,
    num: *mut f64,
    feedthrough: *mut f64,
) -> c_int {
    let Some(q) = (unsafe { vector(q) }) else {
        return FLEXJOINT_NULL_ARGUMENT;
    };
    if order.is_null() || den.is_null() || num.is_null() || feedthrough.is_null() {
        return FLEXJOINT_NULL_ARGUMENT;
    }
    let structure = usize::try_from(structure)
        .ok()
        .and_then(|k| DecouplerStructure::ALL.get(k));
    let Some(structure) = structure else {
        return FLEXJOINT_INVALID_ARGUMENT;
    };
    let Some(d) = Robot.decoupler_pair(q, i, j, *structure) else {
        return FLEXJOINT_NO_SUCH_PAIR;
    };
    const CAP: usize = TRANSFER_CAPACITY;
    // SAFETY: order and feedthrough hold 4, den and num 4 × the capacity (the header's contract).
    let (order, den, num, feedthrough) = unsafe {
        (
            core::slice::from_raw_parts_mut(order, 4),
            core::slice::from_raw_parts_mut(den, 4 * CAP),
            core::slice::from_raw_parts_mut(num, 4 * CAP),
            core::slice::from_raw_parts_mut(feedthrough, 4),
        )
    };
    let entries = d.entries.iter().flatten();
    let outs = order.iter_mut().zip(feedthrough.iter_mut());
    let arrays = den.chunks_exact_mut(CAP).zip(num.chunks_exact_mut(CAP));
    for ((e, (n, f)), (a, c)) in entries.zip(outs).zip(arrays) {
        *n = e.order;
        *f = e.feedthrough;
        a.copy_from_slice(&e.den);
        c.copy_from_slice(&e.num);
    }
    FLEXJOINT_OK
}
"#;

/// A function's Rust text as rustfmt lays it out: the signature on one line when it fits
/// in 100 columns, else one parameter a line.
fn rust_function(f: &Function) -> String {
    let mut text = String::new();
    for line in &f.doc {
        text.push_str(&format!("/// {line}\n"));
    }
    text.push_str(
        "///\n/// # Safety\n/// Each pointer is NULL (refused: FLEXJOINT_NULL_ARGUMENT) or points to as many `double`s\n/// as the header says, valid for the call.\n#[no_mangle]\n",
    );
    let params: Vec<String> = f
        .params
        .iter()
        .map(|p| format!("{}: {}", p.name, p.rust_type))
        .collect();
    let one_line = format!(
        "pub unsafe extern \"C\" fn {}({}) -> c_int {{",
        f.name,
        params.join(", ")
    );
    if one_line.len() <= 100 {
        text.push_str(&one_line);
    } else {
        text.push_str(&format!("pub unsafe extern \"C\" fn {}(\n", f.name));
        for p in &params {
            text.push_str(&format!("    {p},\n"));
        }
        text.push_str(") -> c_int {");
    }
    text.push('\n');
    for line in f.body.lines() {
        text.push_str(&format!("    {line}\n"));
    }
    text.push_str("}\n");
    text
}

/// `src/c_api.rs`, laid out as rustfmt would (its SAFETY comments kept); it parses (checked).
pub fn rust_source(model: &RobotModel, provided: &[&str]) -> Result<String, GenerateError> {
    let prefix = &model.name;
    let elastic = model.transmissions.is_some();
    let uses = if elastic {
        "use crate::support::TRANSFER_CAPACITY;\nuse crate::{\n    DecouplerStructure, ElasticDynamics, LawError, LawOutput, QuantityKind, RigidDynamics, Robot,\n};\nuse core::ffi::{c_int, c_void};\n"
    } else {
        "use crate::{QuantityKind, RigidDynamics, Robot};\nuse core::ffi::c_int;\n"
    };
    let mut text = format!(
        "//! The C interface of `{prefix}` (`include/{prefix}.h`): generated by flexjoint; do not edit.\n#![allow(clippy::too_many_arguments)]\n\n{uses}\n/// Joints.\nconst N: usize = {};\n\n{HELPERS}{}",
        model.dof(),
        if elastic { ELASTIC_HELPERS } else { "" },
    );
    for f in functions(model, provided, prefix) {
        text.push('\n');
        text.push_str(&rust_function(&f));
    }
    syn::parse_file(&text).map_err(|e| GenerateError::Internal {
        what: "the C interface does not parse",
        message: e.to_string(),
    })?;
    Ok(text)
}

/// `include/<robot>.h`.
pub fn header(model: &RobotModel, provided: &[&str], library: &str) -> String {
    let prefix = &model.name;
    let upper = prefix.to_ascii_uppercase();
    // Joint names reach a C comment: one line, and no comment end.
    let joints: Vec<String> = model
        .joint_names()
        .iter()
        .map(|j| one_line(j).replace("*/", "* /"))
        .collect();
    let mut h = format!(
        "/* The C interface of the dynamics of `{prefix}` ({} joints, in this order: {}),\n * generated by flexjoint (`flexjoint generate --c-api`); do not edit.\n * Arrays are `double`s in joint order, SI units, link side; matrices row-major.\n * Link with the crate's static library (lib{lib}.a, plus -lm -lpthread -ldl) or its shared library.\n */\n#ifndef {upper}_DYNAMICS_H\n#define {upper}_DYNAMICS_H\n\n#include <stddef.h>\n\n#ifdef __cplusplus\nextern \"C\" {{\n#endif\n\n#define {upper}_JOINTS {}\n\n#ifndef FLEXJOINT_STATUS\n#define FLEXJOINT_STATUS\n/* What every function returns. */\n#define FLEXJOINT_OK 0\n#define FLEXJOINT_NULL_ARGUMENT 1        /* a pointer argument was NULL */\n#define FLEXJOINT_NOT_POSITIVE_DEFINITE 2 /* M(q) is not positive definite (or not finite) */\n#define FLEXJOINT_ZERO_DAMPING 3         /* a damping the law divides by is zero */\n#define FLEXJOINT_EVALUATION_FAILED 4\n#define FLEXJOINT_NO_SUCH_PAIR 5         /* no closed form (transfer matrix, decoupler) for the pair */\n#define FLEXJOINT_INVALID_ARGUMENT 6     /* an argument outside its range */\n#define FLEXJOINT_TRANSFER_CAPACITY {capacity}\n#endif\n\n",
        model.dof(),
        joints.join(", "),
        model.dof(),
        lib = library,
        capacity = flexjoint_dynamics::TRANSFER_CAPACITY,
    );
    if model.transmissions.is_some() {
        h.push_str("#ifndef FLEXJOINT_DECOUPLER\n#define FLEXJOINT_DECOUPLER\n/* The structures of `decoupler_pair` (docs/decouplers.md of flexjoint). */\n");
        for (k, s) in flexjoint_dynamics::DecouplerStructure::ALL.iter().enumerate() {
            h.push_str(&format!(
                "#define FLEXJOINT_DECOUPLER_{} {k}\n",
                s.name().to_ascii_uppercase()
            ));
        }
        h.push_str("#endif\n\n");
        h.push_str(&format!(
            "/* The outer loop a law calls: given q̈ and q⁽³⁾ of the state, write v. */\ntypedef void (*{prefix}_outer_loop)(void *context, const double *qdd, const double *q3, double *v);\n\n"
        ));
    }
    for f in functions(model, provided, prefix) {
        h.push_str("/* ");
        h.push_str(&f.doc.join("\n * "));
        h.push_str(" */\n");
        let params: Vec<String> = f.params.iter().map(|p| format!("{}{}", p.c_type, p.name)).collect();
        h.push_str(&format!("int {}({});\n\n", f.name, params.join(", ")));
    }
    h.push_str("#ifdef __cplusplus\n}\n#endif\n\n#endif\n");
    h
}
