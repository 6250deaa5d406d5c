#!/usr/bin/env python3
"""Writes a synthetic N-joint serial arm (robot.urdf + transmissions.toml) into a folder.

Alternating pitch/yaw axes, random small rpy offsets on every joint origin (so nothing
folds away by symmetry), full positive-definite inertia tensors with off-diagonal terms,
and a complete elasticity/friction table. Deterministic for a given N and seed.
Usage: scripts/synthetic_arm.py N OUT_DIR [--seed S]
"""
import argparse
import os
import random

ap = argparse.ArgumentParser()
ap.add_argument("joints", type=int)
ap.add_argument("out")
ap.add_argument("--seed", type=int, default=1)
a = ap.parse_args()
rng = random.Random(a.seed * 1000 + a.joints)
name = f"arm{a.joints}"
os.makedirs(a.out, exist_ok=False)


def inertia(mass, size):
    # A box inertia rotated by a random small rotation: full tensor, positive definite.
    import math
    d = [mass * size * size * (0.08 + 0.04 * rng.random()) for _ in range(3)]
    x, y, z = (rng.uniform(-0.3, 0.3) for _ in range(3))
    cx, sx, cy, sy, cz, sz = math.cos(x), math.sin(x), math.cos(y), math.sin(y), math.cos(z), math.sin(z)
    r = [[cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
         [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx],
         [-sy, cy * sx, cy * cx]]
    i = [[sum(r[p][k] * d[k] * r[q][k] for k in range(3)) for q in range(3)] for p in range(3)]
    return i


lines = ['<?xml version="1.0"?>', f'<!-- Synthetic {a.joints}-joint arm from scripts/synthetic_arm.py (seed {a.seed}). -->',
         f'<robot name="{name}">', '  <link name="base"/>']
toml = [f"# Synthetic table for {name}: plausible strain-wave values, not a real robot's.", ""]
parent = "base"
for k in range(a.joints):
    length = 0.35 * (0.92 ** k)
    mass = 6.0 * (0.85 ** k)
    rpy = " ".join(f"{rng.uniform(-0.05, 0.05):.4f}" for _ in range(3))
    xyz = "0 0 0" if k == 0 else f"{rng.uniform(-0.02, 0.02):.4f} {rng.uniform(-0.02, 0.02):.4f} {length:.4f}"
    axis = "0 0 1" if k % 3 == 0 else ("0 1 0" if k % 3 == 1 else "1 0 0")
    child = f"link{k + 1}"
    i = inertia(mass, length)
    com = f"{rng.uniform(-0.02, 0.02):.4f} {rng.uniform(-0.02, 0.02):.4f} {0.5 * length:.4f}"
    lines += [
        f'  <joint name="j{k + 1}" type="revolute">',
        f'    <parent link="{parent}"/><child link="{child}"/>',
        f'    <origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>',
        f'    <limit lower="-3.1" upper="3.1" effort="{200 * 0.8 ** k:.1f}" velocity="2.5"/>',
        "  </joint>",
        f'  <link name="{child}">',
        "    <inertial>",
        f'      <origin xyz="{com}" rpy="0 0 0"/>',
        f'      <mass value="{mass:.4f}"/>',
        f'      <inertia ixx="{i[0][0]:.6g}" ixy="{i[0][1]:.6g}" ixz="{i[0][2]:.6g}" iyy="{i[1][1]:.6g}" iyz="{i[1][2]:.6g}" izz="{i[2][2]:.6g}"/>',
        "    </inertial>",
        "  </link>",
    ]
    toml += [f"[joints.j{k + 1}]", "gear_ratio = 100.0", "rotor_inertia = 1.0e-04", f"stiffness = {5e4 * 0.8 ** k:.4g}",
             "transmission_damping = 30.0", "link_damping = 1.0", "motor_damping = 1.0e-03", "torque_constant = 0.12",
             "friction_max = 0.05", "friction_speed = 20.0", ""]
    parent = child
lines.append("</robot>")
with open(os.path.join(a.out, "robot.urdf"), "x") as f:
    f.write("\n".join(lines) + "\n")
with open(os.path.join(a.out, "transmissions.toml"), "x") as f:
    f.write("\n".join(toml))
