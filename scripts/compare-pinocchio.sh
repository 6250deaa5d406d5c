#!/usr/bin/env bash
# flexjoint's generated dynamics vs Pinocchio (C++, -O3) on the same URDF, in one run.
# Installs Pinocchio's C++ library and headers from PyPI (pin, cmeel-eigen,
# cmeel-urdfdom-headers) for this measurement only. Usage: scripts/compare-pinocchio.sh [robot]
set -euo pipefail
cd "$(dirname "$0")/.."
robot=${1:-ur5}
python3 -c "import pinocchio" 2>/dev/null || pip install --quiet pin cmeel-eigen cmeel-urdfdom-headers
prefix=$(python3 -c "import site; print(site.getsitepackages()[0])")/cmeel.prefix
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# No -march=native: the prebuilt library must see the same Eigen alignment.
g++ -O3 -DNDEBUG -std=c++17 -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION -DPINOCCHIO_WITH_URDFDOM scripts/pinocchio_bench.cpp -o "$work/pin_bench" \
  -I"$prefix/include" -I"$prefix/include/eigen3" -I"$prefix/include/urdfdom_headers" -I"$prefix/include/urdfdom" -L"$prefix/lib" -Wl,-rpath,"$prefix/lib" \
  -lpinocchio_default -lpinocchio_parsers -lurdfdom_model -lboost_filesystem -lboost_serialization -lconsole_bridge -w
cargo build --release -q -p flexjoint-cli
for round in 1 2; do
  pin=$("$work/pin_bench" "robot-descriptions/$robot/robot.urdf")
  fj=$(target/release/flexjoint bench --robot "$robot" --format json --seconds 6)
  python3 - "$pin" "$fj" "$round" <<'PY'
import json, sys
p, f, r = json.loads(sys.argv[1]), json.loads(sys.argv[2]), sys.argv[3]
fn = f["functions"]
rows = [("M (CRBA)", fn["M"]["ns_median"], p["crba"]), ("n (NLE)", fn["n"]["ns_median"], p["nle"]),
        ("C (Coriolis)", fn["C"]["ns_median"], p["coriolis"]), ("g (gravity)", fn["g"]["ns_median"], p["gravity"])]
print(f"round {r}, robot {f['robot']}: flexjoint ns / Pinocchio ns = ratio")
for name, a, b in rows:
    print(f"  {name:14} {a:8.1f} / {b:8.1f} = {a / b:.2f}x")
PY
done
