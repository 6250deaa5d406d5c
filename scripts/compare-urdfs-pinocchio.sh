#!/usr/bin/env bash
# Real URDFs: every example-robot-data URDF without mimic, floating or planar joints must
# load in flexjoint, and its numeric M(q) and g(q) must match Pinocchio's crba and
# computeGeneralizedGravity (joints matched by name) at random configurations.
# Installs pin and example-robot-data from PyPI into a throwaway virtual environment
# (or into $FLEXJOINT_VENV, kept). Usage: scripts/compare-urdfs-pinocchio.sh [samples]
set -euo pipefail
cd "$(dirname "$0")/.."
venv=${FLEXJOINT_VENV:-}
if [ -z "$venv" ]; then
  venv=$(mktemp -d)
  trap 'rm -rf "$venv"' EXIT
fi
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -c "import pinocchio, example_robot_data" 2>/dev/null ||
  "$venv/bin/pip" install --quiet pin example-robot-data
cargo build --release -q -p flexjoint-cli
"$venv/bin/python" scripts/compare_urdfs_pinocchio.py target/release/flexjoint "${1:-5}"
