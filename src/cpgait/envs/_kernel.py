"""The environment's per-step arithmetic, compiled: the action's mapping onto the CPG's parameters,
the observation and the reward's measurements after a policy step (the layouts of
:class:`cpgait.envs.walker.CpgaitEnv`'s docstring), read from one robot
(:class:`cpgait.pipeline.robot.Robot`, the step loop's own argument) by :func:`observe_robot`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..stability._geometry_kernel import ssm_rows
from ..stability.geometry import NO_SUPPORT_SSM_M

BAD_ACTION = -1
"""What :func:`cpg_parameters` returns for an entry that is NaN, infinite or outside [-1, 1]."""


@njit(cache=True)
def cpg_parameters(action, table, steps, applied, out):
    """Map ``action`` (7,) in [-1, 1] onto the CPG's parameters ``out`` (7,): piecewise linear
    through ``table`` (3, 7) (the values at -1, 0 and +1), rounded to ``steps`` (7,) where a step is
    > 0. Returns how many entries differ from ``applied`` (7,), or :data:`BAD_ACTION`."""
    changed = 0
    for j in range(out.shape[0]):
        a = float(action[j])
        if not (abs(a) <= 1.0 + 1e-6):   # also NaN
            return BAD_ACTION
        v = table[1, j] + a * ((table[2, j] - table[1, j]) if a >= 0.0 else (table[1, j] - table[0, j]))
        if steps[j] > 0.0:
            v = np.round(v / steps[j]) * steps[j]
        out[j] = v
        if v != applied[j]:
            changed += 1
    return changed


@njit(cache=True)
def observe(k0, k1, dt, cphase, stance, contact, force, body_pose, q, beta0, df_m, now, points, feet_world,
            no_support, margin, full, rows, obs):
    """The observation and the step's speed and margin after the steps ``k0 <= k < k1`` of a trace.

    ``cphase``, ``stance``, ``contact`` (R, N), ``force`` (R, N) or (0, N) (kinematic: zeros),
    ``body_pose`` (R, 6), ``feet_world`` (R, N, 3) [m], ``points`` (R, >=2) [m] the point whose
    margin counts (the COP, or the COM); ``q`` (N, 3) [rad] the measured joints, ``beta0`` leg 0's
    duty factor, ``df_m`` (1, 2) [m] the DF now, ``now`` (5,) frequency [Hz], stroke [mm], step height
    [mm], turn rate, command [m/s]. Writes ``full`` (8 N + 12,) and ``obs[i] = full[rows[i]]``
    (float32), uses ``margin`` (>= k1 - k0 + 1,) as scratch. Returns ``(speed [m/s] along the start
    heading, mean SSM [m])``."""
    n = cphase.shape[1]
    k = max(k1 - 1, 0)
    for i in range(n):
        c = 2.0 * math.pi * cphase[k, i]
        full[i] = math.cos(c)
        full[n + i] = math.sin(c)
        full[2 * n + i] = 1.0 if stance[k, i] else 0.0
        full[3 * n + i] = 1.0 if contact[k, i] else 0.0
        full[4 * n + i] = force[k, i] if force.shape[0] > 0 else 0.0
    b = 5 * n
    full[b], full[b + 1] = body_pose[k, 3], body_pose[k, 4]
    if k > 0:
        full[b + 2] = (body_pose[k, 3] - body_pose[k - 1, 3]) / dt
        full[b + 3] = (body_pose[k, 4] - body_pose[k - 1, 4]) / dt
    else:
        full[b + 2] = full[b + 3] = 0.0
    for i in range(n):
        for j in range(3):
            full[b + 4 + 3 * i + j] = q[i, j]
    c = 8 * n + 4
    full[c], full[c + 1], full[c + 2], full[c + 3] = now[0], now[1], now[2], beta0
    full[c + 4], full[c + 5], full[c + 6], full[c + 7] = 1e3 * df_m[0, 0], 1e3 * df_m[0, 1], now[3], now[4]
    for i in range(rows.shape[0]):
        obs[i] = full[rows[i]]
    # the speed along the heading at the step's start, and the mean margin of its rows
    p0, p1 = max(k0 - 1, 0), k
    yaw = body_pose[p0, 5]
    steps = max(k1 - k0, 1)
    speed = ((body_pose[p1, 0] - body_pose[p0, 0]) * math.cos(yaw)
             + (body_pose[p1, 1] - body_pose[p0, 1]) * math.sin(yaw)) / steps / dt
    r0, r1 = (k0, k1) if k1 > k0 else (k0 - 1, k0)
    m = margin[:r1 - r0]
    ssm_rows(points[r0:r1], feet_world[r0:r1], contact[r0:r1], no_support, m)
    return speed, m.mean()


class ObsWork(NamedTuple):
    """One robot's observation arrays (:func:`observe`'s), kept for its life."""

    now: np.ndarray       # (5,) frequency [Hz], stroke [mm], step height [mm], turn rate, command [m/s]
    margin: np.ndarray    # (decimation + 1,) scratch
    full: np.ndarray      # (8 N + 12,) the full observation
    rows: np.ndarray      # (obs_dim,) int64 the entries of the observation mode
    out: np.ndarray       # (obs_dim,) float32 the observation
    result: np.ndarray    # (2,) the policy step's speed [m/s] and mean SSM [m]


@njit(cache=True, nogil=True)
def observe_robot(k0, k1, robot, work):
    """:func:`observe` of one walk after its steps ``k0 <= k < k1``: from the state, sensing and
    trace of ``robot`` (:class:`cpgait.pipeline.robot.Robot`) into ``work`` (:class:`ObsWork`: the
    observation in ``out``, the speed [m/s] and mean SSM [m] in ``result``); the margin of the
    measured COP with physics (the trace has forces), of the centre of mass without. Releases the GIL."""
    S, se, tr, dt = robot.state, robot.sense, robot.trace, robot.params.temporal.dt
    points = tr.cop if tr.force.shape[0] > 0 else tr.com_world
    work.result[0], work.result[1] = observe(
        k0, k1, dt, tr.cphase, tr.stance, tr.contact, tr.force, tr.body_pose, se.q, S.beta[0, 0], S.df, work.now,
        points, tr.feet_world, NO_SUPPORT_SSM_M, work.margin, work.full, work.rows, work.out)
