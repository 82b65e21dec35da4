"""The spatial stages as the compiled step loop (:mod:`cpgait.pipeline.step`) runs them: their
parameters with the legs' IK (:class:`Spatial`), the foot targets of each stage by its code
(:func:`targets`, :data:`cpgait.spatial.SPATIAL_CODES`) and the exact IK with the workspace clamp
(:func:`clamp_leg`). Numpy and numba only.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .._stage import STAGE
from ..kinematics.body import foot_body_into, ik_leg_into
from ..kinematics.constants import DLS_MAX_ITER
from ..kinematics.frames import _hip_from_body
from . import SPATIAL_FFNN, SPATIAL_PARAMETRIC
from ._neural_kernel import FFNNStageParams, ffnn_offsets_into
from ._parametric_kernel import _serial as _table_path


class Spatial(NamedTuple):
    """The spatial stage and the legs' IK. ``T`` foot-path tables (one per beta) of ``K`` samples.
    A stage's own fields come from its class (``kernel_fields``); the others are the placeholders of
    :func:`placeholders` or the legs' constants."""

    kind: int                 # SPATIAL_* code of cpgait.spatial
    tables: np.ndarray        # (T, K, N, 3) [m, body] parametric paths (FFNN: unused)
    table_beta: np.ndarray    # (T,) the beta of each table
    table_path: np.ndarray    # (T,) int64 the foot path (number) of each table
    path_now: int             # the current path's number: a leg moves to it at its lift-off
    neutral: np.ndarray       # (N, 3) [m, body] neutral feet
    mount: np.ndarray         # (N, 3) [m] coxa mounts
    yaw_c: np.ndarray         # (N,) cos of the mount yaws
    yaw_s: np.ndarray         # (N,)
    topology: int             # leg topology code (cpgait.kinematics.TOPOLOGIES)
    lengths: np.ndarray       # (3,) [m] coxa, femur, tibia
    lo: np.ndarray            # (3,) [rad] joint limits of the knee branch
    hi: np.ndarray            # (3,)
    knee_up: bool
    reach_tol: float          # [m]
    limit_tol: float          # [rad]
    frames: object            # cpgait.kinematics.LegFrames
    ik: object                # cpgait.kinematics.IKConsts: the IK with the exact workspace clamp
    ffnn: object              # cpgait.spatial._neural_kernel.FFNNStageParams (parametric: a placeholder)
    ffnn_scratch: np.ndarray  # its work array


@njit(**STAGE)
def clamp_leg(sp, i, feet, q):
    """The exact IK of leg ``i``'s target ``feet`` (3,) [m, body] into ``q`` (3,); a target outside
    the workspace moves to the nearest reachable point (``feet`` rewritten). Returns whether it moved.
    A generic leg: the damped least squares warm-started from ``q`` (its angles of the last step)."""
    hx, hy, hz = _hip_from_body(sp.frames, i, feet[0], feet[1], feet[2])
    moved, _miss = ik_leg_into(sp.frames, i, hx, hy, hz, sp.ik, q, DLS_MAX_ITER)
    if moved:
        foot_body_into(sp.frames, i, q, feet)
    return moved


@njit(**STAGE)
def targets(sp, cphase, tab, df, signal, feet, q, bad):
    """Foot targets (M, N, 3) [m, body] with DF (M, 2), their joints (M, N, 3) and clamp flags (M, N)
    for companded phases (M, N) on tables ``tab`` (M, N) (parametric) or the source's ``signal``
    (N, 2) (FFNN)."""
    m_n, n = cphase.shape
    if sp.kind == SPATIAL_PARAMETRIC:   # table look-up, DF, analytic IK; the rare misses clamped exactly
        _table_path(cphase, tab, sp.tables, df, sp.mount, sp.yaw_c, sp.yaw_s, sp.topology, sp.lengths, sp.lo, sp.hi, sp.knee_up,
                    sp.reach_tol, sp.limit_tol, feet, q, bad)
        for m in range(m_n):
            for i in range(n):
                if bad[m, i]:
                    bad[m, i] = clamp_leg(sp, i, feet[m, i], q[m, i])
    elif sp.kind == SPATIAL_FFNN:   # the network's path offsets, + neutral + DF, IK (clamped)
        for m in range(m_n):
            ffnn_offsets_into(cphase[m], signal, sp.ffnn, sp.ffnn_scratch, feet[m])
            for i in range(n):
                for j in range(3):
                    feet[m, i, j] = sp.neutral[i, j] + feet[m, i, j]
                feet[m, i, 0] += df[m, 0]
                feet[m, i, 1] += df[m, 1]
                bad[m, i] = clamp_leg(sp, i, feet[m, i], q[m, i])
    else:
        raise ValueError("unknown spatial stage code")


def _ffnn_placeholder() -> FFNNStageParams:
    """An FFNN stage of the right types for the other stages' runs (never evaluated)."""
    z = np.zeros
    return FFNNStageParams(z((1, 1)), z(1), z((3, 1)), z(3), z(1), np.ones(1), z(3), np.ones(3), False, False, False,
                           0, 0.0, z(3), z(3), np.eye(3), z((1, 2)))


def placeholders(n_tables: int, n_legs: int) -> dict:
    """The :class:`Spatial` fields a stage may leave out, for ``n_tables`` betas and ``n_legs``
    legs: the parametric path tables and the FFNN's container (never read by the other stages)."""
    return {"tables": np.zeros((n_tables, 1, n_legs, 3)), "table_path": np.zeros(n_tables, dtype=np.int64),
            "path_now": 0, "ffnn": _ffnn_placeholder()}
