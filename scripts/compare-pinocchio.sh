#!/usr/bin/env bash
# flexjoint's generated M, n, C, g (its C library) vs Pinocchio (C++, -O3) on the same URDF,
# timed in one process in paired rounds (scripts/paired_timing.h), twice. Installs
# Pinocchio's C++ library and headers from PyPI (pin, cmeel-eigen, cmeel-urdfdom-headers)
# into a throwaway virtual environment (or $FLEXJOINT_PINOCCHIO_VENV, kept).
# Usage: scripts/compare-pinocchio.sh [ROBOT] [ROUNDS] [SECONDS-PER-FUNCTION]
set -euo pipefail
cd "$(dirname "$0")/.."
robot=${1:-ur5}
rounds=${2:-21}
secs=${3:-4}
if [ -d "$robot" ]; then dir=$robot; else dir=robot-descriptions/$robot; fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
venv=${FLEXJOINT_PINOCCHIO_VENV:-$work/venv}
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -c "import pinocchio, cmeel_eigen" 2>/dev/null ||
  "$venv/bin/pip" install --quiet pin cmeel-eigen cmeel-urdfdom-headers
prefix=$(echo "$venv"/lib/python3*/site-packages/cmeel.prefix)
cargo build --release -q -p flexjoint-cli
bin=target/release/flexjoint
name=$($bin check --robot "$dir" --format json | python3 -c "import json,sys; print(json.load(sys.stdin)['inputs']['robot'])")
$bin generate --robot "$dir" --c-api --out "$work/fj" > /dev/null
cargo build --release -q --manifest-path "$work/fj/Cargo.toml"
# No -march=native: the prebuilt library must see the same Eigen alignment.
g++ -O3 -DNDEBUG -std=c++17 -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION -DPINOCCHIO_WITH_URDFDOM \
  -DROBOT_H="\"$name.h\"" -DFJ\(x\)="${name}_##x" scripts/pinocchio_bench.cpp -o "$work/pin_bench" \
  -Iscripts -I"$work/fj/include" -I"$prefix/include" -I"$prefix/include/eigen3" -I"$prefix/include/urdfdom_headers" -I"$prefix/include/urdfdom" -L"$prefix/lib" -Wl,-rpath,"$prefix/lib" \
  "$work/fj/target/release/lib${name}_dynamics.a" -lpinocchio_default -lpinocchio_parsers -lurdfdom_model -lboost_filesystem -lboost_serialization -lconsole_bridge -lpthread -ldl -w
# Two runs (two processes): their difference is the run-to-run spread.
runs=()
for run in 1 2; do
  runs+=("$("$work/pin_bench" "$dir/robot.urdf" "$((4 * secs))" "$rounds")")
done
python3 - "${runs[@]}" <<'PY'
import json, sys
runs = [json.loads(a) for a in sys.argv[1:]]
print(f"flexjoint ns / Pinocchio ns, one process, paired rounds (scripts/paired_timing.h); value check {runs[0]['value_check']}")
print("ratio median [min, max] of the rounds, per run; spread = |run 1 − run 2| / mean")
for key in ("M", "n", "C", "g"):
    r = [x["functions"][key] for x in runs]
    cells = "; ".join(f"run {k + 1}: {f['a_ns']:7.1f} / {f['b_ns']:7.1f} = {f['ratio_median']:.2f}x [{f['ratio_min']:.2f}, {f['ratio_max']:.2f}]"
                      for k, f in enumerate(r))
    m = [f["ratio_median"] for f in r]
    print(f"  {key:2} {cells}; spread {abs(m[0] - m[1]) / (sum(m) / 2):.1%}")
PY
