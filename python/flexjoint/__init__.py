"""flexjoint from Python: elastic-joint robot dynamics, laws, transfer functions and simulation.

    >>> import numpy as np, flexjoint
    >>> arm = flexjoint.Robot("ur5")                    # a built-in name or a description folder
    >>> M = arm.mass_matrix(np.zeros(6))                # (6, 6)
    >>> Ms = arm.mass_matrix(np.random.rand(1000, 6))   # (1000, 6, 6): one call, GIL released

Every quantity takes joint vectors of shape ``(n,)`` or a batch ``(..., n)`` (all arguments the
same shape) and returns numpy arrays. The numbers are those of ``flexjoint eval`` / ``fl`` /
``tf`` / ``simulate``: the same resolution of ``robot`` (built-in name or folder, compiled code
or the run-time backend), the same code.
"""

from __future__ import annotations

import csv as _csv
import os as _os
import shutil as _shutil
import tempfile as _tempfile

import numpy as _np

from . import _flexjoint
from ._flexjoint import __version__, robustness_header, robustness_sample

__all__ = [
    "Robot",
    "Transfer",
    "ClosedFormDecoupler",
    "Simulation",
    "Study",
    "study",
    "robustness_sample",
    "robustness_header",
    "robustness_csv",
    "__version__",
]


def robustness_csv(parts):
    """``robustness.csv`` from the samples' parts, in sample order (0 … N):
    ``robustness_header()`` and then each ``robustness_sample(robot, flags, i)``."""
    return robustness_header() + "".join(parts)


def _quantity_method(name, args, doc):
    def method(self, *values):
        if len(values) != len(args):
            raise TypeError(f"{name}({', '.join(args)}): {len(values)} arguments given")
        return self.evaluate(name, *(_np.ascontiguousarray(v, dtype=float) for v in values))

    method.__name__ = name
    method.__doc__ = f"{doc}\n\nArguments {', '.join(args)}: arrays of shape (n,) or (..., n)."
    return method


class Robot(_flexjoint.Robot):
    """A robot description (``robot.urdf`` and, for the elastic quantities,
    ``transmissions.toml``): a built-in name (scara2, rr_vertical, scara4, ur5, panda) or a
    folder. ``backend`` is ``"auto"`` (compiled code for an unchanged built-in, else the
    run-time backend), ``"compiled"`` or ``"runtime"``. A description the loader refuses
    raises ``ValueError`` with its ``file:line: item: what`` message; an unknown name,
    ``FileNotFoundError``."""

    # The short names users of Pinocchio and the issue tracker know.
    def coriolis(self, q, qd):
        """C(q, q̇) (2.22); same as ``coriolis_matrix``."""
        return self.coriolis_matrix(q, qd)

    def gravity(self, q):
        """g(q) (2.23); same as ``gravity_torque``."""
        return self.gravity_torque(q)

    def bias(self, q, qd):
        """n(q, q̇) = C(q, q̇) q̇ + g(q); same as ``nonlinear_effects``."""
        return self.nonlinear_effects(q, qd)

    def _law(self, law, q, qd, theta, thetad, v, friction_feedforward=False):
        f = lambda x: _np.ascontiguousarray(x, dtype=float)  # noqa: E731
        tau, qdd, q3 = self.law(law, f(q), f(qd), f(theta), f(thetad), f(v), friction_feedforward)
        return {"tau": tau, "qdd": qdd, "q3": q3}

    def elastic_law(self, q, qd, theta, thetad, v):
        """Law (3.8) from the measured state: tau with q⁽⁴⁾ = v; returns dict tau, qdd, q3."""
        return self._law("elastic", q, qd, theta, thetad, v)

    def direct_damped_law(self, q, qd, theta, thetad, v):
        """Law (3.24, corrected): q⁽⁴⁾ = v on the direct elastic-damped model."""
        return self._law("direct-damped", q, qd, theta, thetad, v)

    def relative_damped_law(self, q, qd, theta, thetad, v):
        """Law (3.30, corrected): q⁽³⁾ = v on the relative elastic-damped model."""
        return self._law("relative-damped", q, qd, theta, thetad, v)

    def ejm_law(self, q, qd, theta, thetad, v, friction_feedforward=False):
        """The industrial model's law (5.1): q⁽³⁾ = v."""
        return self._law("ejm", q, qd, theta, thetad, v, friction_feedforward)

    def transfer(self, q0, pair=None, output="q"):
        """The closed-form 2×2 transfer matrix from the motor torques of joints ``pair``
        (1-based, as ``flexjoint tf --pair``; default (1, 2)) to q (``output="q"``) or θ, at
        q0, the other joints locked."""
        i, j = (1, 2) if pair is None else pair
        if output not in ("q", "theta"):
            raise ValueError(f"output '{output}': one of q, theta")
        q0 = [float(x) for x in _np.asarray(q0, dtype=float).ravel()]
        den, num = self.transfer_coefficients(q0, i - 1, j - 1, output == "theta")
        return Transfer(den, num, (i, j), output)

    def interaction(self, q0, pair=None, decoupler=None, output="q", omega_min=1e-2, omega_max=1e4, points=61):
        """``flexjoint analyze``: the interaction metrics of G·D over a log grid of ω, D the
        decoupler (``"static"``, ``"svd"``, ``"ideal"``, ``"simplified"``, ``"inverted"``, …)
        designed on the pair's closed forms at q0 (none by default). A dict of arrays:
        ``omega`` (k,), ``rga`` (k, 2, 2) complex, ``rga_number`` (k,),
        ``gershgorin_radius`` and ``gershgorin_ratio`` (k, 2)."""
        import json

        q0 = [float(x) for x in _np.asarray(q0, dtype=float).ravel()]
        v = json.loads(self.interaction_json(q0, pair, decoupler, output, omega_min, omega_max, points))
        pts = v["points"]
        cplx = lambda z: complex(z["re"], z["im"])  # noqa: E731
        return {
            "decoupler": v["decoupler"],
            "omega": _np.array([p["omega"] for p in pts]),
            "rga": _np.array([[[cplx(z) for z in row] for row in p["rga"]] for p in pts]),
            "rga_number": _np.array([p["rga_number"] for p in pts]),
            "gershgorin_radius": _np.array([p["gershgorin_radius"] for p in pts]),
            "gershgorin_ratio": _np.array([p["gershgorin_ratio"] for p in pts]),
        }

    def decoupler(self, q0, kind, omega, pair=None, output="q"):
        """The decoupler ``kind`` designed at q0 on the pair's closed forms: a dict with ``D``,
        D(jω), and ``GD``, the decoupled system (Uᵀ G V for SVD), each (len(omega), 2, 2)."""
        q0 = [float(x) for x in _np.asarray(q0, dtype=float).ravel()]
        omega = [float(w) for w in _np.atleast_1d(_np.asarray(omega, dtype=float))]
        d, gd = self.decoupler_response(q0, kind, omega, pair, output)
        z = lambda a: _np.asarray(a)[..., 0] + 1j * _np.asarray(a)[..., 1]  # noqa: E731
        return {"D": z(d), "GD": z(gd), "omega": _np.asarray(omega)}

    def closed_form_decoupler(self, q0, kind, pair=None):
        """The closed form of the dynamic decoupler ``kind`` (``"ideal"``, ``"simplified"``…
        ``"simplified4"``, ``"inverted"``) designed on G_q of joints ``pair`` (1-based, default
        (1, 2)) at q0, as the LPV refresh evaluates it every cycle: a
        :class:`ClosedFormDecoupler` (robots of up to 7 joints with a table). Not checked
        for realizability: :meth:`decoupler` refuses a design that would cancel a
        right-half-plane zero."""
        i, j = (1, 2) if pair is None else pair
        q0 = [float(x) for x in _np.asarray(q0, dtype=float).ravel()]
        entries = self.decoupler_coefficients(q0, kind, i - 1, j - 1)
        return ClosedFormDecoupler(kind, entries, (i, j))

    def simulate(self, plant, **options):
        """``flexjoint simulate`` (same options, same defaults; lists for per-joint values;
        ``limits=False`` for ``--no-limits``): a :class:`Simulation`, the log's columns as
        numpy arrays by their CSV names (with units: ``t_s``, ``q1_rad``, ``tau1_Nm``)."""
        header, columns = super().simulate(plant, **options)
        return Simulation({h: _np.asarray(c) for h, c in zip(header, columns)})


for _name, _args, _doc in _flexjoint.Robot.quantities():
    setattr(Robot, _name, _quantity_method(_name, _args, _doc))


class Transfer:
    """G(s) = num[i][j](s) / den(s), descending powers of s (``flexjoint tf``'s arrays)."""

    def __init__(self, den, num, pair, output):
        self.den = _np.asarray(den, dtype=float)
        self.num = [[_np.asarray(e, dtype=float) for e in row] for row in num]
        self.pair = pair
        self.output = output

    def freq(self, omega):
        """G(jω) for each ω [rad/s]: an array of shape (len(omega), 2, 2), complex."""
        s = 1j * _np.atleast_1d(_np.asarray(omega, dtype=float))
        d = _np.polyval(self.den, s)
        return _np.stack([[_np.polyval(e, s) / d for e in row] for row in self.num]).transpose(2, 0, 1)

    def to_control(self):
        """The 2×2 ``control.TransferFunction`` (python-control, MIMO)."""
        import control

        return control.TransferFunction([[list(e) for e in row] for row in self.num], [[list(self.den)] * 2] * 2)

    def __repr__(self):
        return f"Transfer(pair={self.pair}, output={self.output!r}, order={len(self.den) - 1})"


class ClosedFormDecoupler:
    """A decoupler's entries D_rc(s) = num[r][c](s) / den[r][c](s), descending powers of s
    (den monic), from its closed form D + c(s)/a(s). For ``"inverted"`` the off-diagonal
    entries are the loop's ratios d12 = G12/G11 and d21 = G21/G22 (u1 = c1 − d12 u2,
    u2 = c2 − d21 u1), not a matrix D."""

    def __init__(self, kind, entries, pair):
        self.kind = kind
        self.pair = pair
        self.num, self.den = [[None, None], [None, None]], [[None, None], [None, None]]
        for k, (a, c, d) in enumerate(entries):
            a, c = _np.asarray(a, dtype=float), _np.asarray(c, dtype=float)
            den = _np.concatenate(([1.0], a))
            # D a(s) + c(s): c has one power fewer.
            num = d * den + _np.concatenate(([0.0], c))
            self.num[k // 2][k % 2], self.den[k // 2][k % 2] = num, den

    def freq(self, omega):
        """D(jω) for each ω [rad/s]: an array of shape (len(omega), 2, 2), complex."""
        s = 1j * _np.atleast_1d(_np.asarray(omega, dtype=float))
        return _np.stack(
            [[_np.polyval(n, s) / _np.polyval(d, s) for n, d in zip(nr, dr)] for nr, dr in zip(self.num, self.den)]
        ).transpose(2, 0, 1)

    def to_control(self):
        """The 2×2 ``control.TransferFunction`` (python-control, MIMO, one denominator per entry)."""
        import control

        return control.TransferFunction(
            [[list(e) for e in row] for row in self.num], [[list(e) for e in row] for row in self.den]
        )

    def __repr__(self):
        return f"ClosedFormDecoupler({self.kind!r}, pair={self.pair})"


class Simulation(dict):
    """A simulation log: ``t_s``, ``q1_rad…``, ``qd1_rad_s…``, ``theta1_rad…``,
    ``thetad1_rad_s…``, ``tau1_Nm…`` (``m``, ``m_s``, ``N`` for a prismatic joint)."""

    def to_pandas(self):
        """The log as a ``pandas.DataFrame`` indexed by ``t``."""
        import pandas

        return pandas.DataFrame(self).set_index("t_s")


def _cell(text):
    if text == "":
        return None
    try:
        return float(text)
    except ValueError:
        return text


class Study(dict):
    """The study's tables by name (``metrics``, ``tables/tuning``, …): each a list of records
    (dicts by column, numbers as floats, empty cells as None). ``folder``: where the files are
    (None when they were written to a temporary folder, since removed)."""

    folder = None

    def to_pandas(self, name):
        """One table as a ``pandas.DataFrame``."""
        import pandas

        return pandas.DataFrame(self[name])


def study(robot="scara2", flags=(), out=None, progress=None):
    """``flexjoint study --robot ROBOT FLAGS…`` (the CLI's run, the same files), the GIL
    released: ``progress(stage)`` is called as each stage starts. Returns a :class:`Study` of
    every CSV table; with ``out`` the files (the report, the figures) stay there."""
    tmp = None
    if out is None:
        tmp = _tempfile.mkdtemp(prefix="flexjoint-study-")
        folder = _os.path.join(tmp, "study")
    else:
        folder = str(out)
    try:
        _flexjoint.study(robot, list(flags), folder, progress)
        result = Study()
        for root, _, files in _os.walk(folder):
            for name in sorted(files):
                if name.endswith(".csv"):
                    path = _os.path.join(root, name)
                    key = _os.path.relpath(path, folder)[: -len(".csv")].replace(_os.sep, "/")
                    with open(path, newline="") as f:
                        result[key] = [{k: _cell(v) for k, v in row.items()} for row in _csv.DictReader(f)]
        result.folder = None if tmp else folder
        return result
    finally:
        if tmp:
            _shutil.rmtree(tmp, ignore_errors=True)
