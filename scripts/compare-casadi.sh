#!/usr/bin/env bash
# flexjoint's generated M, n, g vs CasADi-generated C (adam-robotics, gcc -O3 -march=native)
# from the same URDF, rounds interleaved in one run; checks the values match first.
# Installs adam-robotics[casadi] into a throwaway virtual environment.
# Usage: scripts/compare-casadi.sh [ROBOT] [ROUNDS] [SECONDS-PER-ROUND]
set -euo pipefail
cd "$(dirname "$0")/.."
robot=${1:-ur5}
rounds=${2:-5}
secs=${3:-3}
if [ -d "$robot" ]; then dir=$robot; else dir=robot-descriptions/$robot; fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python3 -m venv "$work/venv"
"$work/venv/bin/pip" install --quiet 'adam-robotics[casadi]'
cargo build --release -q -p flexjoint-cli
bin=target/release/flexjoint
gz=$($bin check --robot "$dir" | sed -n 's/^gravity: \[\(.*\)\].*/\1/p')
case "$gz" in "0, 0, "*) gz=${gz#0, 0, } ;; *) echo "compare-casadi: only gravity along z is passed to adam (got [$gz])" >&2; exit 1 ;; esac
# A test state for the value check, in flexjoint's joint order (which adam is given too).
dof=$($bin check --robot "$dir" | sed -n 's/.*(\([0-9]*\) joints).*/\1/p' | head -1)
q=$(python3 -c "print(','.join(str(round(0.3 + 0.17 * k, 3)) for k in range($dof)))")
qd=$(python3 -c "print(','.join(str(round((-1) ** k * (0.4 + 0.11 * k), 3)) for k in range($dof)))")
fj_values=$($bin eval --robot "$dir" --q "$q" --qd "$qd" 2>/dev/null)
joints=$(python3 -c "import json,sys; print(','.join(json.loads(sys.argv[1])['joints']))" "$fj_values")
casadi_values=$(cd "$work" && "$work/venv/bin/python" "$OLDPWD/scripts/casadi_codegen.py" "$OLDPWD/$dir/robot.urdf" "$work" "$gz" "$joints" "$q" "$qd")
python3 - "$fj_values" "$casadi_values" <<'PY'
import json, sys
f, c = json.loads(sys.argv[1]), json.loads(sys.argv[2])
worst = 0.0
for key, flat in (("M", [x for row in f["M"] for x in row]), ("n", f["n"]), ("g", f["g"])):
    scale = max(1.0, max(abs(x) for x in flat))
    err = max(abs(a - b) for a, b in zip(flat, c[key])) / scale
    assert len(flat) == len(c[key]), key
    print(f"value check {key}: largest difference {err:.2e} (relative to max(1, |{key}|))")
    worst = max(worst, err)
if worst > 1e-9:
    sys.exit(f"compare-casadi: the values differ ({worst:.2e}); not timing different functions")
print("CasADi instructions per call:", ", ".join(f"{k[3:]} {v}" for k, v in c["ops"].items()))
PY
gcc -O3 -march=native -o "$work/casadi_bench" scripts/casadi_bench.c "$work/dyn.c" -I"$work" -lm
results=()
for round in $(seq "$rounds"); do
  c=$("$work/casadi_bench" "$dof" "$secs")
  f=$($bin bench --robot "$dir" --format json --seconds "$secs")
  results+=("$c" "$f")
done
python3 - "${results[@]}" <<'PY'
import json, sys, statistics
pairs = [(json.loads(sys.argv[1 + 2 * k]), json.loads(sys.argv[2 + 2 * k])) for k in range((len(sys.argv) - 1) // 2)]
robot = pairs[0][1]["robot"]
print(f"robot {robot}: flexjoint ns / CasADi C ns, {len(pairs)} interleaved rounds (median of the rounds' figures; ratio median [min, max])")
for key in ("M", "n", "g"):
    fj = [f["functions"][key]["ns_median"] for _, f in pairs]
    ca = [c["functions"][key]["ns_median"] for c, _ in pairs]
    r = sorted(a / b for a, b in zip(fj, ca))
    print(f"  {key:3} {statistics.median(fj):8.1f} / {statistics.median(ca):8.1f} = {statistics.median(r):.2f}x [{r[0]:.2f}, {r[-1]:.2f}]")
PY
