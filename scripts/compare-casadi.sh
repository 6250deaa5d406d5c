#!/usr/bin/env bash
# flexjoint's generated M, n, g (its C library) vs CasADi-generated C (adam-robotics, gcc -O3
# -march=native) from the same URDF, timed in one process in paired rounds
# (scripts/paired_timing.h), twice; checks the values match first.
# Installs adam-robotics[casadi] into a throwaway virtual environment.
# Usage: scripts/compare-casadi.sh [ROBOT] [ROUNDS] [SECONDS-PER-FUNCTION]
set -euo pipefail
cd "$(dirname "$0")/.."
robot=${1:-ur5}
rounds=${2:-21}
secs=${3:-4}
if [ -d "$robot" ]; then dir=$robot; else dir=robot-descriptions/$robot; fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
venv=${FLEXJOINT_CASADI_VENV:-$work/venv}
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -c "import adam.casadi" 2>/dev/null || "$venv/bin/pip" install --quiet 'adam-robotics[casadi]'
cargo build --release -q -p flexjoint-cli
bin=target/release/flexjoint
info=$($bin check --robot "$dir" --format json)
gz=$(python3 -c "import json,sys; g=json.loads(sys.argv[1])['gravity']; print(', '.join(f'{x:g}' for x in g))" "$info")
case "$gz" in "0, 0, "*) gz=${gz#0, 0, } ;; *) echo "compare-casadi: only gravity along z is passed to adam (got [$gz])" >&2; exit 1 ;; esac
# A test state for the value check, in flexjoint's joint order (which adam is given too).
dof=$(python3 -c "import json,sys; print(json.loads(sys.argv[1])['joint_count'])" "$info")
q=$(python3 -c "print(','.join(str(round(0.3 + 0.17 * k, 3)) for k in range($dof)))")
qd=$(python3 -c "print(','.join(str(round((-1) ** k * (0.4 + 0.11 * k), 3)) for k in range($dof)))")
fj_values=$($bin eval --robot "$dir" --q "$q" --qd "$qd" 2>/dev/null)
joints=$(python3 -c "import json,sys; print(','.join(json.loads(sys.argv[1])['joints']))" "$fj_values")
casadi_values=$(cd "$work" && "$venv/bin/python" "$OLDPWD/scripts/casadi_codegen.py" "$OLDPWD/$dir/robot.urdf" "$work" "$gz" "$joints" "$q" "$qd")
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
# flexjoint's side: the generated crate's C library (generate --c-api), release build.
name=$(python3 -c "import json,sys; print(json.loads(sys.argv[1])['inputs']['robot'])" "$info")
$bin generate --robot "$dir" --c-api --out "$work/fj" > /dev/null
cargo build --release -q --manifest-path "$work/fj/Cargo.toml"
gcc -O3 -march=native -o "$work/casadi_bench" scripts/casadi_bench.c "$work/dyn.c" -I"$work" -Iscripts -I"$work/fj/include" \
  -DROBOT_H="\"$name.h\"" -DFJ\(x\)="${name}_##x" "$work/fj/target/release/lib${name}_dynamics.a" -lm -lpthread -ldl
# Two runs (two processes) of the paired timing: their difference is the run-to-run spread.
runs=()
for run in 1 2; do
  runs+=("$("$work/casadi_bench" "$dof" "$((3 * secs))" "$rounds")")
done
python3 - "${runs[@]}" <<'PY'
import json, sys
runs = [json.loads(a) for a in sys.argv[1:]]
print("flexjoint ns / CasADi C ns, one process, paired rounds (scripts/paired_timing.h):")
print("ratio median [min, max] of the rounds, per run; spread = |run 1 − run 2| / mean")
for key in ("M", "n", "g"):
    r = [x["functions"][key] for x in runs]
    cells = "; ".join(f"run {k + 1}: {f['a_ns']:7.1f} / {f['b_ns']:7.1f} = {f['ratio_median']:.2f}x [{f['ratio_min']:.2f}, {f['ratio_max']:.2f}]"
                      for k, f in enumerate(r))
    m = [f["ratio_median"] for f in r]
    print(f"  {key:2} {cells}; spread {abs(m[0] - m[1]) / (sum(m) / 2):.1%}")
PY
