#!/usr/bin/env python3
"""CasADi C code for M(q), n(q, q̇) and g(q) of a URDF, through adam-robotics.

adam builds CasADi SX expressions of CRBA / RNEA for a floating base; the base pose is fixed
to the identity and its velocity to zero, so the base terms fold away and the joint blocks
are the fixed-base M, n and g. Writes OUT_DIR/dyn.c and OUT_DIR/dyn.h (functions fj_M, fj_n,
fj_g, one input or two of N doubles, one output) and prints, as JSON, the values at the
state given, for the value check.
Usage: casadi_codegen.py URDF OUT_DIR GRAVITY_Z JOINT,JOINT,... Q,... QD,...
"""
import json
import os
import sys

import casadi as cs
import numpy as np
from adam.casadi import KinDynComputations

urdf, out, gz, joints, q0, qd0 = sys.argv[1:7]
joints = joints.split(",")
q0 = [float(x) for x in q0.split(",")]
qd0 = [float(x) for x in qd0.split(",")]
n = len(joints)
kd = KinDynComputations(urdf, joints, gravity=np.array([0.0, 0.0, float(gz), 0.0, 0.0, 0.0]))
H = cs.SX.eye(4)
q = cs.SX.sym("q", n)
qd = cs.SX.sym("qd", n)
vb = cs.SX.zeros(6)
M = kd.mass_matrix(H, q)[6:, 6:]
h = kd.bias_force(H, q, vb, qd)[6:]
g = kd.gravity_term(H, q)[6:]
# Row-major outputs, as flexjoint lays them out (M is symmetric anyway).
fns = [
    cs.Function("fj_M", [q], [cs.reshape(M.T, n * n, 1)], {"cse": True}),
    cs.Function("fj_n", [q, qd], [h], {"cse": True}),
    cs.Function("fj_g", [q], [g], {"cse": True}),
]
gen = cs.CodeGenerator("dyn.c", {"with_header": True, "casadi_real": "double"})
for f in fns:
    gen.add(f)
cwd = os.getcwd()
os.chdir(out)
gen.generate()
os.chdir(cwd)
values = {
    "M": np.array(fns[0](q0)).reshape(-1).tolist(),
    "n": np.array(fns[1](q0, qd0)).reshape(-1).tolist(),
    "g": np.array(fns[2](q0)).reshape(-1).tolist(),
    "ops": {f.name(): f.n_instructions() for f in fns},
}
print(json.dumps(values))
