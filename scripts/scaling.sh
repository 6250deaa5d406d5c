#!/usr/bin/env bash
# Regenerates docs/scaling.md: generation time, generated lines, release compile time and
# ns per call for robots of growing size. Usage: scripts/scaling.sh [seconds-per-robot]
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-8}
cargo build --release -q -p flexjoint-cli
bin=target/release/flexjoint
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
rows=()
for robot in scara2 rr_vertical scara4 ur5 panda; do
  dof=$($bin check --robot "$robot" | sed -n 's/.*(\([0-9]*\) joints).*/\1/p' | head -1)
  gen=$($bin generate --robot "$robot" --out "$work/$robot" 2>&1 | sed -n 's/.*generated in \([0-9.]*\) s, src\/lib.rs \([0-9]*\) lines.*/\1 \2/p')
  # An example that instantiates every generated function, so that the compile time is real.
  mkdir -p "$work/$robot/examples"
  crate=$(echo "${robot}_dynamics" | tr '-' '_')
  z="[0.1; $dof]"
  cat > "$work/$robot/examples/all.rs" <<RS
use std::hint::black_box as b;
fn main() {
    let q = b($z);
    let s = ${crate}::mass_matrix(&q)[0][0] + ${crate}::christoffel(&q)[0][0][0] + ${crate}::coriolis_matrix(&q, &q)[0][0]
        + ${crate}::gravity_torque(&q)[0] + ${crate}::nonlinear_effects(&q, &q)[0] + ${crate}::mass_matrix_dot(&q, &q)[0][0]
        + ${crate}::mass_matrix_ddot(&q, &q, &q)[0][0] + ${crate}::nonlinear_effects_dot(&q, &q, &q)[0]
        + ${crate}::nonlinear_effects_ddot(&q, &q, &q, &q)[0] + ${crate}::transfer_pair(&q, 0, 1, true).map_or(0.0, |t| t.den[1]);
    println!("{s}");
}
RS
  (cd "$work/$robot" && CARGO_TARGET_DIR="$work/target" cargo build --release -q --offline --example all 2>/dev/null || CARGO_TARGET_DIR="$work/target" cargo build --release -q --example all)
  touch "$work/$robot/src/lib.rs"
  start=$(date +%s.%N)
  (cd "$work/$robot" && CARGO_TARGET_DIR="$work/target" cargo build --release -q --offline --example all)
  compile=$(python3 -c "import sys;print(float(sys.argv[1])-float(sys.argv[2]))" "$(date +%s.%N)" "$start")
  json=$($bin bench --robot "$robot" --json --seconds "$secs")
  rows+=("$robot|$dof|$gen|$compile|$json")
done
python3 - "${rows[@]}" > docs/scaling.md <<'PY'
import json, sys, platform, subprocess
print("# Scaling with the number of joints\n")
print("Regenerate with `scripts/scaling.sh` (release build; this machine: %s, %s cores)." % (platform.machine(), subprocess.check_output(["nproc"]).decode().strip()))
print("Times are ns per call, median of 15 repetitions over 64 random states; the numeric reference is")
print("flexjoint's own nalgebra RNEA/CRBA measured in the same run. Compile time: the standalone generated")
print("crate plus an example that calls every function, release profile.\n")
print("| robot | joints | generation [s] | generated lines | release compile [s] | M | n | C | g | n̈ | FL elastic | FL EJM | numeric CRBA | numeric RNEA (n) | M / CRBA | n / RNEA |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for row in sys.argv[1:]:
    robot, dof, gen, compile_s, js = row.split("|", 4)
    g, lines = gen.split()
    v = json.loads(js); f = v["functions"]; nm = v["numeric"]
    ns = lambda d, k: d[k]["ns_median"]
    print(f"| {robot} | {dof} | {float(g):.3f} | {lines} | {float(compile_s):.1f} | {ns(f,'M'):.0f} | {ns(f,'n'):.0f} | {ns(f,'C'):.0f} | {ns(f,'g'):.0f} | {ns(f,'n_ddot'):.0f} | {ns(f,'fl_elastic'):.0f} | {ns(f,'fl_ejm'):.0f} | {ns(nm,'crba'):.0f} | {ns(nm,'rnea_nle'):.0f} | {ns(f,'M')/ns(nm,'crba'):.2f} | {ns(f,'n')/ns(nm,'rnea_nle'):.2f} |")
PY
cat docs/scaling.md
