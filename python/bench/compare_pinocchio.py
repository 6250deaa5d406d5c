"""Batched M(q) from flexjoint against a Python loop over pinocchio.crba, side by side in one
process, interleaved rounds; prints the per-configuration times and the ratio (median of the
rounds' ratios, with min and max). Run by scripts/compare-python.sh.

    python compare_pinocchio.py ROBOT_FOLDER_OR_NAME URDF [CONFIGURATIONS] [ROUNDS]
"""

import sys
import time

import numpy as np
import pinocchio as pin

import flexjoint


def main():
    robot, urdf = sys.argv[1], sys.argv[2]
    count = int(sys.argv[3]) if len(sys.argv) > 3 else 100_000
    rounds = int(sys.argv[4]) if len(sys.argv) > 4 else 7
    arm = flexjoint.Robot(robot)
    model = pin.buildModelFromUrdf(urdf)
    data = model.createData()
    names = list(model.names)[1:]
    assert sorted(names) == sorted(arm.joints), (names, arm.joints)
    # flexjoint's joint order → Pinocchio's (both 1 DoF per joint here).
    order = [arm.joints.index(n) for n in names]
    rng = np.random.default_rng(1)
    q = rng.uniform(-np.pi, np.pi, (count, arm.dof))
    qp = np.ascontiguousarray(q[:, order])
    # The same numbers first (Pinocchio fills the upper triangle).
    worst = 0.0
    for k in range(0, count, max(1, count // 100)):
        mp = pin.crba(model, data, qp[k]).copy()
        mp = np.triu(mp) + np.triu(mp, 1).T
        mf = arm.mass_matrix(q[k])[np.ix_(order, order)]
        worst = max(worst, np.max(np.abs(mp - mf)) / np.max(np.abs(mp)))
    assert worst < 1e-10, worst
    arm.mass_matrix(q[:1000])  # warm-up
    for k in range(1000):
        pin.crba(model, data, qp[k])
    ratios, t_fj, t_pin = [], [], []
    for _ in range(rounds):
        t0 = time.perf_counter()
        arm.mass_matrix(q)
        t1 = time.perf_counter()
        for k in range(count):
            pin.crba(model, data, qp[k])
        t2 = time.perf_counter()
        t_fj.append((t1 - t0) / count)
        t_pin.append((t2 - t1) / count)
        ratios.append(t_pin[-1] / t_fj[-1])
    print(f"{arm.name}: {count} configurations, {rounds} interleaved rounds, max relative difference of M {worst:.1e}")
    print(f"  flexjoint batched mass_matrix: {np.median(t_fj) * 1e9:.0f} ns per configuration (min {min(t_fj) * 1e9:.0f}, max {max(t_fj) * 1e9:.0f})")
    print(f"  Python loop of pinocchio.crba: {np.median(t_pin) * 1e9:.0f} ns per configuration (min {min(t_pin) * 1e9:.0f}, max {max(t_pin) * 1e9:.0f})")
    print(f"  ratio (Pinocchio loop / flexjoint batch): median {np.median(ratios):.1f}x, min {min(ratios):.1f}x, max {max(ratios):.1f}x")


if __name__ == "__main__":
    main()
