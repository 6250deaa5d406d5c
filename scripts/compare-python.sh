#!/usr/bin/env bash
# The Python package's batched M(q) against a Python loop calling Pinocchio's CRBA (both from
# PyPI, in a throwaway venv), side by side in one process: scripts/compare-python.sh [ROBOT].
set -euo pipefail
cd "$(dirname "$0")/.."
robot=${1:-ur5}
if [ -d "$robot" ]; then dir=$robot; else dir=robot-descriptions/$robot; fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python3 -m venv "$work/venv"
"$work/venv/bin/pip" install --quiet --disable-pip-version-check pin numpy
"$work/venv/bin/pip" install --quiet --disable-pip-version-check ./python
"$work/venv/bin/python" python/bench/compare_pinocchio.py "$robot" "$dir/robot.urdf" "${COUNT:-100000}" "${ROUNDS:-7}"
