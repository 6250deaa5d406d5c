"""flexjoint's numeric M(q), g(q) against Pinocchio on every eligible example-robot-data URDF.

Eligible: a URDF whose <joint>s include no mimic, floating or planar joint and at least one
movable joint. Each is loaded as a fixed-base tree by both; joints are matched by name.
Exit status 1 when any eligible URDF fails to load or disagrees beyond 1e-9 (relative).
"""

import json
import math
import pathlib
import random
import subprocess
import sys
import sysconfig
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

flexjoint, samples = sys.argv[1], int(sys.argv[2])
root = pathlib.Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix/share/example-robot-data/robots"
urdfs = sorted(root.rglob("*.urdf"))
rng = random.Random(1)
TOL = 1e-9


def eligibility(path):
    joints = [e for e in ET.parse(path).getroot() if e.tag == "joint"]
    if any(j.find("mimic") is not None for j in joints):
        return "mimic joints"
    kinds = {j.get("type") for j in joints}
    if kinds & {"floating", "planar"}:
        return "floating or planar joints"
    if not kinds & {"revolute", "continuous", "prismatic"}:
        return "no movable joint"
    return None


def configuration(model):
    """Random joint values by name, and Pinocchio's q vector (continuous joints as cos, sin)."""
    values, q = {}, pin.neutral(model)
    for jid in range(1, model.njoints):
        j, name = model.joints[jid], model.names[jid]
        lo, hi = model.lowerPositionLimit[j.idx_q], model.upperPositionLimit[j.idx_q]
        lo, hi = max(lo, -math.pi), min(hi, math.pi)
        x = rng.uniform(lo, hi) if lo < hi else 0.0
        values[name] = x
        if j.nq == 2:
            q[j.idx_q], q[j.idx_q + 1] = math.cos(x), math.sin(x)
        else:
            q[j.idx_q] = x
    return values, q


rows, failures = [], 0
for path in urdfs:
    rel = path.relative_to(root)
    why = eligibility(path)
    if why:
        rows.append((rel, "-", "-", "-", f"skipped: {why}"))
        continue
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    worst_m = worst_g = 0.0
    check = subprocess.run([flexjoint, "check", "--urdf", str(path)], capture_output=True, text=True)
    warnings = check.stderr.count("warning:")
    status = "ok" if check.returncode == 0 else "REFUSED: " + check.stderr.strip().splitlines()[-1][:200]
    for _ in range(samples if status == "ok" else 0):
        values, q = configuration(model)
        names = [line.split("|")[2].strip() for line in check.stdout.splitlines()
                 if line.startswith("| ") and line.split("|")[1].strip().isdigit()]
        qf = ",".join(repr(float(values[n])) for n in names)
        out = subprocess.run([flexjoint, "eval", "--urdf", str(path), f"--q={qf}", "--backend", "numeric"],
                             capture_output=True, text=True)
        if out.returncode != 0:
            status = "ERROR: " + out.stderr.strip().splitlines()[-1][:200]
            break
        res = json.loads(out.stdout)
        idx = [model.joints[model.getJointId(n)].idx_v for n in res["joints"]]
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T  # crba fills the upper triangle
        g = pin.computeGeneralizedGravity(model, data, q)
        scale_m = max(1.0, max(abs(M[a, b]) for a in idx for b in idx))
        scale_g = max(1.0, max(abs(g[a]) for a in idx))
        for r, a in enumerate(idx):
            worst_g = max(worst_g, abs(res["g"][r] - g[a]) / scale_g)
            for c, b in enumerate(idx):
                worst_m = max(worst_m, abs(res["M"][r][c] - M[a, b]) / scale_m)
    if status == "ok" and max(worst_m, worst_g) > TOL:
        status = "MISMATCH"
    if status != "ok":
        failures += 1
    note = f" ({warnings} warnings)" if warnings else ""
    rows.append((rel, model.nv, f"{worst_m:.1e}", f"{worst_g:.1e}", status + note))

print(f"| URDF | joints | max rel. error M | max rel. error g | status |")
print("|---|---|---|---|---|")
for r in rows:
    print("| " + " | ".join(str(x) for x in r) + " |")
eligible = [r for r in rows if not str(r[4]).startswith("skipped")]
ok = [r for r in eligible if str(r[4]).startswith("ok")]
print(f"\n{len(ok)} of {len(eligible)} eligible URDFs load and match Pinocchio "
      f"({len(rows) - len(eligible)} skipped, {samples} random configurations each, tolerance {TOL:g})")
sys.exit(1 if failures else 0)
