#!/usr/bin/env bash
# Regenerates docs/scaling.md: for the built-in robots, ns per call of the generated functions
# (same run as the numeric reference); for synthetic arms of 6–14 joints with a table
# (scripts/synthetic_arm.py), generation time and peak memory, emitted lines, release
# compile time and peak memory of the generated crate, and the operations of each function
# in each form tried. Usage: scripts/scaling.sh [seconds-per-robot] [largest-arm]
# (ROBOTS="scara2 ur5" limits the built-in robots; ARMS="6 12 24" chooses the arms' joint
# counts instead of 6, 8, … largest-arm; TRACE=1 traces the commands.)
set -euo pipefail
if [ -n "${TRACE:-}" ]; then set -x; fi
cd "$(dirname "$0")/.."
secs=${1:-8}
largest=${2:-14}
cargo build --release -q -p flexjoint-cli -p flexjoint-codegen --example sizes
bin=target/release/flexjoint
sizes=target/release/examples/sizes
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# Builds the generated crate in $1 (DOF $2) with an example calling every function; prints
# "seconds peak-KB" of the release build of the crate itself (dependencies built first).
compile() {
  local dir=$1 dof=$2 crate z
  crate=$(sed -n 's/^name = "\(.*\)"/\1/p' "$dir/Cargo.toml" | head -1 | tr '-' '_')
  z="[0.1; $dof]"
  mkdir -p "$dir/examples"
  cat > "$dir/examples/all.rs" <<RS
use std::hint::black_box as b;
fn main() {
    let q = b($z);
    let s = ${crate}::mass_matrix(&q)[0][0] + ${crate}::christoffel(&q)[0][0][0] + ${crate}::coriolis_matrix(&q, &q)[0][0]
        + ${crate}::gravity_torque(&q)[0] + ${crate}::nonlinear_effects(&q, &q)[0] + ${crate}::mass_matrix_dot(&q, &q)[0][0]
        + ${crate}::mass_matrix_ddot(&q, &q, &q)[0][0] + ${crate}::nonlinear_effects_dot(&q, &q, &q)[0]
        + ${crate}::nonlinear_effects_ddot(&q, &q, &q, &q)[0] + ${crate}::inverse_dynamics_dot(&q, &q, &q, &q)[0]
        + ${crate}::inverse_dynamics_ddot(&q, &q, &q, &q, &q)[0] + ${crate}::transfer_pair(&q, 0, 1, true).map_or(0.0, |t| t.den[1]);
    println!("{s}");
}
RS
  # The crate vendors its support; its one dependency (libm) is built first.
  (cd "$dir" && { CARGO_TARGET_DIR="$work/target" cargo build --release -q --offline -p libm 2>/dev/null \
    || CARGO_TARGET_DIR="$work/target" cargo build --release -q -p libm; })
  /usr/bin/time -f "%e %M" -o "$work/time" sh -c "cd '$dir' && CARGO_TARGET_DIR='$work/target' cargo build --release -q --offline --example all"
  cat "$work/time"
}
builtin=()
for robot in ${ROBOTS:-scara2 rr_vertical scara4 ur5 panda}; do
  dof=$($bin check --robot "$robot" --format json \
    | python3 -c 'import json, sys; d = json.load(sys.stdin); print(d["joint_count"] - d["mimic_joint_count"])')
  gen=$($bin generate --robot "$robot" --out "$work/$robot" 2>&1 | sed -n 's/.*generated in \([0-9.]*\) s, src\/lib.rs \([0-9]*\) lines.*/\1 \2/p')
  comp=$(compile "$work/$robot" "$dof")
  json=$($bin bench --robot "$robot" --format json --seconds "$secs")
  builtin+=("$robot|$dof|$gen|$comp|$json")
done
arms=()
for n in ${ARMS:-$(seq 6 2 "$largest")}; do
  # The folder names the robot (and its module): desc/armN; the crate goes to armN.
  python3 scripts/synthetic_arm.py "$n" "$work/desc/arm$n"
  /usr/bin/time -f "%e %M" -o "$work/gtime" $bin generate --robot "$work/desc/arm$n" --out "$work/arm$n" > "$work/gen.log" 2>&1
  lines=$(sed -n 's/.*src\/lib.rs \([0-9]*\) lines.*/\1/p' "$work/gen.log")
  comp=$(compile "$work/arm$n" "$n")
  ops=$($sizes "$work/desc/arm$n" | tr '\n' '@')
  arms+=("arm$n|$n|$(cat "$work/gtime")|$lines|$comp|$ops")
done
ops_builtin=$($sizes scara2 ur5 panda | tr '\n' '@')
python3 - "$ops_builtin" "${builtin[@]}" -- "${arms[@]}" > docs/scaling.md <<'PY'
import json, sys, platform, subprocess
args = sys.argv[1:]
ops_builtin = args[0]
sep = args.index("--")
builtin, arms = args[1:sep], args[sep + 1:]
cpu = subprocess.check_output(["nproc"]).decode().strip()
print("# Scaling with the number of joints\n")
print(f"Regenerate with `scripts/scaling.sh` (release builds; this machine: {platform.machine()}, {cpu} cores).")
print("Every generated function is emitted in the form with the fewest operations among three")
print("derivations of the same model (`symbolic::dynamics::Form`): *expanded* (products of small")
print("sums expanded, sums flattened: sin/cos normal forms), *factored* (nothing expanded) and")
print("*recursive* (the recursions' DAG kept: every velocity, force and composite inertia computed")
print("once, constants folded); C and C·v are also derived from the Newton–Euler recursion")
print("(C = ½ ∂n/∂q̇, C·v = ½ the derivative of n along q̇ → v) next to the Christoffel symbols,")
print("and the cheaper kept. Operations are those of the lowered program (`Program::flops`,")
print("sin/cos one each; `cargo run --release -p flexjoint-codegen --example sizes -- ROBOT`).")
print("Bodies longer than 400 statements are split into `#[inline(never)]` parts passing values")
print("through a scratch array (each part binds an earlier part's value once, under its name),")
print("so no function or expression is giant; the generated crate uses")
print("the release profile's defaults (`opt-level = 3`); sin and cos of a joint are one `sincos`.\n")
print("## Synthetic arms with a table\n")
print("`scripts/synthetic_arm.py N`: alternating axes, random small rpy offsets on every joint, full")
print("inertia tensors, a complete elasticity/friction table. Generation: `flexjoint generate`")
print("(wall time and peak memory of the process). Compile: release build of the generated crate")
print("and an example calling every function (its dependencies built before).\n")
print("| robot | joints | generate [s] | generate peak [MB] | lines | release compile [s] | compile peak [MB] | ops M | ops C | ops C·v | ops n | ops n̈ | ops d²τ/dt² |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
def parse_ops(text):
    out = {}
    for line in text.split("@"):
        parts = line.split()
        if len(parts) > 3 and parts[2] == "stmts":
            out[parts[0]] = (int(parts[3]), line.split("(", 1)[1].rstrip(")"))
    return out
for row in arms:
    name, n, gt, lines, ct, ops = row.split("|", 5)
    gs, gkb = gt.split(); cs, ckb = ct.split()
    o = parse_ops(ops)
    g = lambda k: o[k][0] if k in o else ""
    print(f"| {name} | {n} | {float(gs):.2f} | {int(gkb) / 1024:.0f} | {lines} | {float(cs):.1f} | {int(ckb) / 1024:.0f} | {g('mass_matrix')} | {g('coriolis_matrix')} | {g('coriolis_product')} | {g('nonlinear_effects')} | {g('nonlinear_effects_ddot')} | {g('inverse_dynamics_ddot')} |")
print("\nOperations per form (the emitted one first), largest arm:\n")
last = parse_ops(arms[-1].split("|", 5)[5]) if arms else {}
print("| function | ops emitted | emitted form; ops of each form |")
print("|---|---|---|")
for k, (f, forms) in last.items():
    print(f"| {k} | {f} | {forms} |")
print("\n## Built-in robots\n")
print("ns per call, median of 15 repetitions over 64 random states; the numeric reference is")
print("flexjoint's own nalgebra RNEA/CRBA measured in the same run.\n")
print("| robot | joints | generate [s] | lines | release compile [s] | M | n | C | g | n̈ | d²τ/dt² | FL elastic | FL EJM | numeric CRBA | numeric RNEA (n) | M / CRBA | n / RNEA |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for row in builtin:
    robot, dof, gen, comp, js = row.split("|", 4)
    g, lines = gen.split()
    v = json.loads(js); f = v["functions"]; nm = v["numeric"]
    ns = lambda d, k: d[k]["ns_median"]
    print(f"| {robot} | {dof} | {float(g):.3f} | {lines} | {float(comp.split()[0]):.1f} | {ns(f,'M'):.0f} | {ns(f,'n'):.0f} | {ns(f,'C'):.0f} | {ns(f,'g'):.0f} | {ns(f,'n_ddot'):.0f} | {ns(f,'id_ddot'):.0f} | {ns(f,'fl_elastic'):.0f} | {ns(f,'fl_ejm'):.0f} | {ns(nm,'crba'):.0f} | {ns(nm,'rnea_nle'):.0f} | {ns(f,'M')/ns(nm,'crba'):.2f} | {ns(f,'n')/ns(nm,'rnea_nle'):.2f} |")
print("\nOperations per function and form:\n")
print("```")
print(ops_builtin.replace("@", "\n").rstrip())
print("```")
PY
cat docs/scaling.md
