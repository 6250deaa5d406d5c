#!/usr/bin/env bash
# Real URDFs: every example-robot-data URDF without floating or planar joints must load in
# flexjoint, and its M(q), g(q), n(q, q̇) (and C for the run-time backend) must match
# Pinocchio's (joints matched by name; mimic joints: see the .py) at random configurations.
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
"$venv/bin/python" -c "import pinocchio" 2>/dev/null && compgen -G "$venv/lib/python3*/site-packages/cmeel.prefix/share/example-robot-data" > /dev/null ||
  "$venv/bin/pip" install --quiet pin example-robot-data
cargo build --release -q -p flexjoint-cli
"$venv/bin/python" scripts/compare_urdfs_pinocchio.py target/release/flexjoint "${1:-5}" all tests/robots/mimic_gripper/robot.urdf
