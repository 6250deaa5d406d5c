"""flexjoint's M(q), g(q), n(q, q̇) against Pinocchio on every eligible example-robot-data URDF.

Eligible: a URDF whose <joint>s include no floating or planar joint and at least one movable
joint. Each is loaded as a fixed-base tree by both; joints are matched by name. URDFs with
<mimic> joints are loaded by Pinocchio with mimic=True (the dynamics in the driven joints) and
checked a second time against the full model with the constraint applied here by hand:
M = Gᵀ M_full G, g = Gᵀ g_full, n = Gᵀ n_full(q_full, G q̇) with G the mimic Jacobian.
flexjoint's numeric backend (CRBA/RNEA) is checked on every file, its run-time backend (the
symbolic derivation) on files of at most 12 driven joints.
Usage: compare_urdfs_pinocchio.py FLEXJOINT SAMPLES [all|mimic [URDF...]]
  mimic: only the files with <mimic> joints (all: every file); URDF...: more files to check.
Exit status 1 when any eligible URDF fails to load or disagrees beyond 1e-10 (relative).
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
only_mimic = sys.argv[3:4] == ["mimic"]
root = pathlib.Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix/share/example-robot-data/robots"
urdfs = sorted(root.rglob("*.urdf")) + [pathlib.Path(p).resolve() for p in sys.argv[4:]]
if not root.is_dir():
    sys.exit(f"no example-robot-data at {root} (pip install example-robot-data)")
rng = random.Random(1)
TOL = 1e-10
RUNTIME_MAX_JOINTS = 12


def has_mimic(path):
    joints = [e for e in ET.parse(path).getroot() if e.tag == "joint"]
    return any(j.find("mimic") is not None and j.get("type") != "fixed" for j in joints)


def eligibility(path):
    joints = [e for e in ET.parse(path).getroot() if e.tag == "joint"]
    if only_mimic and not has_mimic(path):
        return "no mimic joint"
    kinds = {j.get("type") for j in joints}
    if kinds & {"floating", "planar"}:
        return "floating or planar joints"
    if not kinds & {"revolute", "continuous", "prismatic"}:
        return "no movable joint"
    return None


def mimic_relations(path):
    """{joint: (driven master, multiplier, offset)}, chains composed here (not by flexjoint)."""
    direct = {}
    for j in ET.parse(path).getroot():
        m = j.find("mimic") if j.tag == "joint" else None
        if m is not None and j.get("type") != "fixed":
            direct[j.get("name")] = (m.get("joint"), float(m.get("multiplier", 1)), float(m.get("offset", 0)))
    resolved = {}
    for name in direct:
        master, a, b = direct[name]
        while master in direct:  # q = a (a2 q_m2 + b2) + b
            m2, a2, b2 = direct[master]
            master, a, b = m2, a * a2, a * b2 + b
        resolved[name] = (master, a, b)
    return resolved


def broken_mimic(path):
    """The first <mimic joint=...> naming no joint of the file (such a file must be refused)."""
    joints = [e for e in ET.parse(path).getroot() if e.tag == "joint"]
    names = {j.get("name") for j in joints}
    for j in joints:
        m = j.find("mimic")
        if m is not None and m.get("joint") not in names:
            return m.get("joint")
    return None


def random_values(model, skip):
    """Random positions by joint name (within the limits, at most ±π) for the joints not in skip."""
    values = {}
    for jid in range(1, model.njoints):
        j, name = model.joints[jid], model.names[jid]
        if name in skip:
            continue
        lo, hi = model.lowerPositionLimit[j.idx_q], model.upperPositionLimit[j.idx_q]
        lo, hi = max(lo, -math.pi), min(hi, math.pi)
        values[name] = rng.uniform(lo, hi) if lo < hi else 0.0
    return values


def pin_vector(model, values):
    """Pinocchio's q for joint values by name (continuous joints as cos, sin; mimic joints have none)."""
    q = pin.neutral(model)
    for jid in range(1, model.njoints):
        j, name = model.joints[jid], model.names[jid]
        if name not in values or j.nq == 0:
            continue
        if j.nq == 2:
            q[j.idx_q], q[j.idx_q + 1] = math.cos(values[name]), math.sin(values[name])
        else:
            q[j.idx_q] = values[name]
    return q


def pin_rate_vector(model, rates):
    v = np.zeros(model.nv)
    for jid in range(1, model.njoints):
        j, name = model.joints[jid], model.names[jid]
        if name in rates and j.nv == 1:
            v[j.idx_v] = rates[name]
    return v


def mimic_model(path):
    """Pinocchio's mimic=True model of the file (built once), or None where it refuses it."""
    if path not in mimic_models:
        try:
            mimic_models[path] = pin.buildModelFromUrdf(str(path), mimic=True)
        except (TypeError, ValueError) as e:  # a Pinocchio without mimic support, or one that refuses the file
            refused[path] = str(e).splitlines()[0][:80]
            mimic_models[path] = None
    return mimic_models[path]


def references(path, full, mimics, names, values, rates):
    """(M, g, n, C) in flexjoint's joint order: the full model `full` projected by hand (the
    only one without mimic joints), and Pinocchio with mimic=True where it loads the file."""
    out = []
    data = full.createData()
    all_values = dict(values)
    all_rates = dict(rates)
    for j, (m, a, b) in mimics.items():
        all_values[j] = a * values[m] + b
        all_rates[j] = a * rates[m]
    q, v = pin_vector(full, all_values), pin_rate_vector(full, all_rates)
    # G: the mimic Jacobian, full velocity index by driven joint.
    G = np.zeros((full.nv, len(names)))
    col = {n: c for c, n in enumerate(names)}
    for jid in range(1, full.njoints):
        name, j = full.names[jid], full.joints[jid]
        if j.nv != 1:
            continue
        if name in mimics:
            m, a, _ = mimics[name]
            G[j.idx_v, col[m]] = a
        elif name in col:
            G[j.idx_v, col[name]] = 1.0
    M = pin.crba(full, data, q)
    M = np.triu(M) + np.triu(M, 1).T  # crba fills the upper triangle
    g = pin.computeGeneralizedGravity(full, data, q)
    n = pin.rnea(full, data, q, v, np.zeros(full.nv))
    C = pin.computeCoriolisMatrix(full, data, q, v)
    out.append(("by hand" if mimics else "pinocchio", G.T @ M @ G, G.T @ g, G.T @ n, G.T @ C @ G))
    mm = mimic_model(path) if mimics else None
    if mm is not None:
        d = mm.createData()
        idx = [mm.joints[mm.getJointId(n)].idx_v for n in names]
        q, v = pin_vector(mm, values), pin_rate_vector(mm, rates)
        sel = np.ix_(idx, idx)
        Mm = pin.crba(mm, d, q)
        Mm = np.triu(Mm) + np.triu(Mm, 1).T
        # Not its C: Pinocchio 4.1's computeCoriolisMatrix with mimic joints breaks C q̇ = n − g
        # (1e-3 on panda) and the skew symmetry of Ṁ − 2C (6e-3), which the projection keeps.
        out.append(("pinocchio mimic=True", Mm[sel], pin.computeGeneralizedGravity(mm, d, q)[idx],
                    pin.rnea(mm, d, q, v, np.zeros(mm.nv))[idx], None))
    return out


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b))))) if a.size else 0.0


rows, failures = [], 0
refused = {}  # files Pinocchio's mimic=True loader refuses: checked against the projection by hand only
mimic_models = {}
for path in urdfs:
    rel_path = path.relative_to(root) if path.is_relative_to(root) else path
    why = eligibility(path)
    if why:
        rows.append((rel_path, "-", "-", "-", "-", "-", f"skipped: {why}"))
        continue
    check = subprocess.run([flexjoint, "check", "--urdf", str(path), "--format", "json"], capture_output=True, text=True)
    warnings = check.stderr.count("warning:")
    unknown = broken_mimic(path)
    if unknown is not None:
        # The file is wrong: flexjoint must say so at the <mimic>, naming the joint.
        said = check.stderr.strip().splitlines()[-1] if check.stderr.strip() else ""
        expected = check.returncode != 0 and f'<mimic joint="{unknown}">' in said and f"{path}:" in said
        failures += 0 if expected else 1
        rows.append((rel_path, "-", "-", "-", "-", "-",
                     ("refused as it must be: " if expected else "NOT REFUSED: ") + said[len(str(path)):][:160]))
        continue
    mimics = mimic_relations(path)
    if check.returncode != 0:
        failures += 1
        rows.append((rel_path, "-", len(mimics), "-", "-", "-", "REFUSED: " + check.stderr.strip().splitlines()[-1][:200]))
        continue
    doc = json.loads(check.stdout)
    names = [j["name"] for j in doc["joints"] if j["number"] is not None]
    backends = ["numeric"] + (["runtime"] if len(names) <= RUNTIME_MAX_JOINTS else [])
    worst = {"M": 0.0, "g": 0.0, "n": 0.0, "C": 0.0}
    status = "ok"
    full = pin.buildModelFromUrdf(str(path))
    for _ in range(samples):
        values = random_values(full, mimics)
        rates = {n: rng.uniform(-1.0, 1.0) for n in names}
        refs = references(path, full, mimics, names, values, rates)
        for backend in backends:
            out = subprocess.run([flexjoint, "eval", "--urdf", str(path), "--backend", backend, "--format", "json",
                                  "--q=" + ",".join(repr(float(values[n])) for n in names),
                                  "--qd=" + ",".join(repr(float(rates[n])) for n in names)],
                                 capture_output=True, text=True)
            if out.returncode != 0:
                status = f"ERROR ({backend}): " + out.stderr.strip().splitlines()[-1][:200]
                break
            res = json.loads(out.stdout)
            assert res["joints"] == names
            for _, M, g, n, C in refs:
                worst["M"] = max(worst["M"], rel(res["M"], M))
                worst["g"] = max(worst["g"], rel(res["g"], g))
                worst["n"] = max(worst["n"], rel(res["n"], n))
                if "C" in res and C is not None:
                    worst["C"] = max(worst["C"], rel(res["C"], C))
    if status == "ok" and max(worst.values()) > TOL:
        status = "MISMATCH"
    if status != "ok":
        failures += 1
    note = f" ({warnings} warnings)" if warnings else ""
    ref_names = "pinocchio" if not mimics else (
        f"by hand; mimic=True refused: {refused[path]}" if path in refused else "by hand and mimic=True")
    rows.append((rel_path, len(names), len(mimics), f"{worst['M']:.1e}", f"{worst['g']:.1e} / {worst['n']:.1e}",
                 f"{worst['C']:.1e}", f"{status}{note} ({'+'.join(backends)}; {ref_names})"))

print("| URDF | driven joints | mimic joints | max rel. error M | g / n | C (runtime) | status |")
print("|---|---|---|---|---|---|---|")
for r in rows:
    print("| " + " | ".join(str(x) for x in r) + " |")
eligible = [r for r in rows if not str(r[6]).startswith("skipped")]
ok = [r for r in eligible if str(r[6]).startswith(("ok", "refused as it must be"))]
print(f"\n{len(ok)} of {len(eligible)} eligible URDFs load and match Pinocchio "
      f"({len(rows) - len(eligible)} skipped, {samples} random configurations each, tolerance {TOL:g})")
sys.exit(1 if failures else 0)
