"""The trace of a run: its one schema, the buffers the step loop writes, and the ``trace.csv`` columns.

:data:`TRACE_SCHEMA` is the only definition of what a run records. Each entry names an array, its
shape per step, its unit, the ``trace.csv`` columns it becomes and when a run has it. The compiled
step loop (:mod:`cpgait.pipeline.step`) writes rows into a :class:`TraceBuffers` (one preallocated
``(n_steps, ...)`` array per entry, by name); arrays a run does not have are allocated with zero
rows, so the loop's type is the same for every run. ``docs/output.md`` documents the same table.

Shapes per step: ``()`` scalar, ``(N,)`` per leg, ``(N, 3)`` per leg and coordinate or joint,
``(2,)`` / ``(3,)`` / ``(6,)`` ground point, point, pose.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass

import numpy as np

#: ``(name, shape, dtype, csv prefix, csv suffixes, unit, when, description)``; ``shape`` uses ``N`` for
#: the leg count; ``when``: always | physics (measured forces) | loop (a PCRG) | admittance |
#: load_feedback | attitude | placement (those feedback kinds on) | servos (SSC-32 pulses) | derived (computed
#: from the others after the run) | internal (not in trace.csv).
TRACE_SCHEMA = (
    ("t", (), float, "t", (), "s", "always", "time since the start"),
    ("phase", ("N",), float, "phase", (), "1", "always", "raw phase in [0, 1)"),
    ("cphase", ("N",), float, "cphase", (), "1", "always", "companded phase (Eq. 4.1)"),
    ("stance", ("N",), bool, "stance", (), "0/1", "always", "planned support (cphase < 0.5)"),
    ("contact", ("N",), bool, "contact", (), "0/1", "always", "foot on the ground (measured)"),
    ("q", ("N", 3), float, "q", ("coxa", "femur", "tibia"), "rad", "always", "joint references"),
    ("feet_world", ("N", 3), float, "foot", ("x", "y", "z"), "m", "always", "feet, world frame"),
    ("ref_force", ("N",), float, "ref_force", (), "N", "always", "reference normal forces (BFP weights)"),
    ("clamped", ("N",), bool, "clamped", (), "0/1", "always", "IK target clamped to the workspace"),
    ("force", ("N",), float, "force", (), "N", "physics", "measured foot normal force"),
    ("q_meas", ("N", 3), float, "qm", ("coxa", "femur", "tibia"), "rad", "physics", "measured joint angles"),
    ("effort", ("N", 3), float, "effort", ("coxa", "femur", "tibia"), "N m", "physics", "servo joint torques"),
    ("acc_z", ("N",), float, "acc", ("z",), "m/s^2", "physics", "shoulder vertical acceleration"),
    ("com_world", (3,), float, "cog", ("x", "y"), "m", "always", "whole-robot centre of mass"),
    ("cop", (2,), float, "cop", ("x", "y"), "m", "physics", "measured centre of pressure (Eq. 5.1)"),
    ("ssm_m", (), float, "ssm_m", (), "m", "derived", "static stability margin of the COP"),
    ("ssm_com_m", (), float, "ssm_com_m", (), "m", "derived", "margin of the true centre of mass (physics)"),
    ("pulses", ("N", 3), float, "pulse", ("coxa", "femur", "tibia"), "us", "servos", "servo pulses sent"),
    ("foot_dz", ("N",), float, "foot_dz", (), "m", "admittance", "leg admittance's foot height offsets"),
    ("load_fb", ("N",), float, "load_fb", (), "rad/s", "load_feedback", "load feedback's phase rate (Tegotae)"),
    ("att_dz", ("N",), float, "att_dz", (), "m", "attitude", "attitude reflex's foot height offsets"),
    ("place_dy", ("N",), float, "place_dy", (), "m", "placement", "foot placement's lateral offsets"),
    ("df", (2,), float, "df", ("x", "y"), "m", "always", "displacement factor, body frame"),
    ("pcrg", (2,), float, "pcrg", ("x", "y"), "m", "loop", "PCRG reference, world frame"),
    ("body_pose", (6,), float, "body", ("x", "y", "z", "roll", "pitch", "yaw"), "m, rad", "always",
     "body pose in the world"),
    ("feet_body", ("N", 3), float, "", (), "m", "internal", "foot targets, body frame"),
    ("ssm_best_m", (), float, "", (), "m", "derived", "the margin's bound on the measured support (metrics only)"),
)

#: Significant digits of the numbers in ``trace.csv``: every angle [rad] and position [m] of a walk
#: to better than 1e-9 (what a ROS 2 bag of the same walk holds, :mod:`cpgait.ros.bag`, compares to).
TRACE_DIGITS = 12

#: The arrays the step loop writes (everything but the derived ones), in schema order.
RECORDED = tuple(e[0] for e in TRACE_SCHEMA if e[6] != "derived")

#: The loop's row buffers, one ``(n_rows, ...)`` array per recorded entry, by name.
TraceBuffers = namedtuple("TraceBuffers", RECORDED)


@dataclass(frozen=True)
class TraceSpec:
    """Which optional arrays a run has (:data:`TRACE_SCHEMA`'s ``when``)."""

    physics: bool = False
    loop: bool = False
    admittance: bool = False
    load_feedback: bool = False
    attitude: bool = False
    placement: bool = False
    servos: bool = False

    def has(self, when: str) -> bool:
        return when in ("always", "internal") or getattr(self, when, False)


def allocate(n_steps: int, n_legs: int, spec: TraceSpec) -> TraceBuffers:
    """Zeroed buffers for ``n_steps`` rows of an ``n_legs`` robot; absent arrays get zero rows."""
    arrays = {}
    for name, shape, dtype, _, _, _, when, _ in TRACE_SCHEMA:
        if when == "derived":
            continue
        rows = n_steps if spec.has(when) else 0
        dims = tuple(n_legs if d == "N" else d for d in shape)
        arrays[name] = np.zeros((rows,) + dims, dtype=np.bool_ if dtype is bool else np.float64)
    return TraceBuffers(**arrays)


def grown(buffers: TraceBuffers, n_steps: int, n_rows: int) -> TraceBuffers:
    """``buffers`` with room for ``n_steps`` rows, the first ``n_rows`` copied (absent arrays stay
    absent)."""
    out = {}
    for name in TraceBuffers._fields:
        a = getattr(buffers, name)
        if a.shape[0] == 0:
            out[name] = a
            continue
        b = np.zeros((n_steps,) + a.shape[1:], dtype=a.dtype)
        b[:n_rows] = a[:n_rows]
        out[name] = b
    return TraceBuffers(**out)


def trace_bytes(n_steps: int, n_legs: int) -> int:
    """Memory [bytes] of the buffers :func:`allocate` gives ``n_steps`` rows of an ``n_legs`` robot
    when every optional array is recorded (an upper bound of any run's)."""
    per_row = 0
    for name, shape, dtype, _, _, _, when, _ in TRACE_SCHEMA:
        if when != "derived":
            per_row += int(np.prod([n_legs if d == "N" else d for d in shape])) * (1 if dtype is bool else 8)
    return per_row * (n_steps + 1)


def arrays_of(buffers: TraceBuffers, n_rows: int) -> dict[str, np.ndarray]:
    """The recorded arrays by name, cut to the ``n_rows`` rows that ran (absent ones left out)."""
    return {name: arr[:n_rows] for name, arr in zip(buffers._fields, buffers) if arr.shape[0] > 0}


def columns_per_leg(prefix: str, names, values: np.ndarray, suffixes=()) -> dict:
    """Columns ``{prefix}_{leg}`` from ``values`` ``(T, N)``, or ``{prefix}_{leg}_{suffix}`` from ``(T, N, k)``."""
    out = {}
    for i, leg in enumerate(names):
        if suffixes:
            for j, s in enumerate(suffixes):
                out[f"{prefix}_{leg}_{s}"] = values[:, i, j]
        else:
            out[f"{prefix}_{leg}"] = values[:, i]
    return out


def trace_columns(arrays: dict, leg_names) -> dict:
    """The ``trace.csv`` columns (docs/output.md) of a run's arrays, ``t`` first."""
    cols = {}
    for name, shape, _, prefix, suffixes, _, when, _ in TRACE_SCHEMA:
        if name not in arrays or not prefix:   # internal arrays have no column
            continue
        v = arrays[name]
        if shape and shape[0] == "N":
            cols.update(columns_per_leg(prefix, leg_names, v[..., None] if suffixes and v.ndim == 2 else v, suffixes))
        elif suffixes:
            for j, s in enumerate(suffixes):
                cols[f"{prefix}_{s}"] = v[:, j]
        else:
            cols[prefix] = v
    return cols


def arrays_from_columns(cols: dict, leg_names) -> dict[str, np.ndarray]:
    """The arrays by name of ``trace.csv`` columns (the inverse of :func:`trace_columns`): every
    schema entry whose columns are all present, bool entries as bool; ``(T,)``, ``(T, N)``,
    ``(T, N, k)`` or ``(T, k)`` as in the schema."""
    out = {}
    for name, shape, dtype, prefix, suffixes, _, _, _ in TRACE_SCHEMA:
        if not prefix:
            continue
        if shape and shape[0] == "N":
            keys = [[f"{prefix}_{leg}_{s}" for s in suffixes] if suffixes else [f"{prefix}_{leg}"] for leg in leg_names]
            if not all(k in cols for row in keys for k in row):
                continue
            v = np.stack([np.stack([cols[k] for k in row], axis=-1) for row in keys], axis=1)
            if not suffixes or len(shape) == 1:
                v = v[..., 0]
        elif suffixes:
            keys = [f"{prefix}_{s}" for s in suffixes]
            if not all(k in cols for k in keys):
                continue
            v = np.stack([cols[k] for k in keys], axis=-1)
        else:
            if prefix not in cols:
                continue
            v = np.asarray(cols[prefix])
        out[name] = v.astype(bool) if dtype is bool else np.asarray(v, dtype=float)
    return out
