"""One control period of the MuJoCo backend in one compiled call.

:func:`control_period` writes the servo references into ``ctrl``, advances the physics by
``n_substeps`` calls of MuJoCo's own ``mj_step`` (the C function of the ``libmujoco`` the ``mujoco``
wheel ships, called through ctypes from numba: the same function ``mujoco.mj_step`` calls, so the
trajectory is the same bit for bit), then accumulates the servo work and the shoulder
accelerations, writes the sensing into the named buffers of a
:class:`cpgait.backends.plants.Sense` and runs the fall / divergence checks. A Python
loop around ``mujoco.mj_step`` costs as much as the physics of a control period; this call costs
a few microseconds (``benchmarks/bench_mujoco.py``).

The arrays it takes are numpy views of the model's ``mjData`` buffers (fixed for the lifetime of
the ``MjData``), so it reads and writes MuJoCo's state in place.

Where ``libmujoco`` cannot be found (an unusual build of the bindings), :func:`mj_step_function`
returns None and the backend refuses to start, saying so.
"""

from __future__ import annotations

import ctypes
import glob
import math
import os

from typing import NamedTuple

import numpy as np
from numba import njit

#: Status codes of :func:`control_period` (``diag`` holds the values the message needs).
OK, DIVERGED, BELLY, LOW, TILTED = 0, 1, 2, 3, 4

#: Ground kinds of the fall check.
GROUND_FLAT, GROUND_SLOPE, GROUND_HFIELD = 0, 1, 2

# Layout of the ``params`` float array.
(P_DT, P_GRAVITY, P_TAN_SLOPE, P_COS_SLOPE, P_FALL_HEIGHT, P_FALL_TILT, P_PITCH_REF, P_H_X0, P_H_CELL, P_H_LIM,
 P_FORCE_MEAN) = range(11)
N_PARAMS = 11
# Layout of the ``index`` int array: body id, belly touch sensor address, ground kind, (two unused
# slots), warning total at the start, then per leg (LEG_SLOTS) the touch sensor address, the foot
# site id, the 3 accelerometer addresses, and per joint (coxa, femur, tibia) its qpos address, its
# qvel address and its servo's actuator index.
I_BODY, I_BELLY, I_GROUND, _I_UNUSED1, _I_UNUSED2, I_WARN0 = range(6)
N_INDEX_HEAD = 6
LEG_SLOTS = 14
S_TOUCH, S_SITE, S_ACC, S_QPOS, S_QVEL, S_CTRL = 0, 1, 2, 5, 8, 11


def mj_step_function():
    """``mj_step(const mjModel*, mjData*)`` of the loaded ``libmujoco`` as a ctypes function, or None."""
    import mujoco

    folder = os.path.dirname(mujoco.__file__)
    for pattern in ("libmujoco.so*", "libmujoco*.dylib", "mujoco.dll"):
        for path in sorted(glob.glob(os.path.join(folder, pattern))):
            try:
                fn = ctypes.CDLL(path).mj_step
            except (OSError, AttributeError):
                continue
            fn.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
            fn.restype = None
            return fn
    return None


@njit(cache=True)
def control_period(mp, n_substeps, account, q_ref, se):
    """Advance one control period (or part of one) and sense; returns a status code.

    Args:
        mp: the :class:`MujocoPlant`.
        n_substeps: physics steps to take (0: only sense and check).
        account: 1 when this call ends a control period: add the servo work ``sum max(tau omega,
            0) * dt`` to ``energy[0]`` [J], the squared vertical shoulder accelerations to
            ``acc_sq`` ``(N,)`` and run the fall checks; 0 for a part of a period (a video frame
            inside it) or for sensing only; 2 for the settling check (divergence and fall checks only).
        q_ref: ``(3N,)`` [rad] servo references, written to ``ctrl`` when ``n_substeps > 0``. Joint
            angles map to the model's as ``q_model = sign (q - offset)`` (``mp.joint_sign``,
            ``mp.joint_offset``: 1 and 0 for cpgait's own models).
        se: the sensing buffers (:class:`cpgait.backends.plants.Sense`), written: forces [N], q [rad],
            feet [m, world], body pose (x, y, z [m], roll, pitch, yaw [rad], z-y-x Euler), COM [m],
            shoulder world-vertical accelerations [m/s^2] (gravity removed), the servos' joint torques
            [N m] (``actuator_force``, in cpgait's joint sense), contact (forces above
            ``contact_n``, :data:`cpgait.stability.geometry.CONTACT_THRESHOLD_N`).

    **Force reading.** With ``params[P_FORCE_MEAN]`` = 1 (the default of the backend) the sensed
    forces are the touch sensors' mean over the physics steps of the control period so far
    (``mp.force_acc`` (N + 1,): the summed forces and their count, kept across the calls of one
    period that a video frame splits, reset when the period ends, ``account`` = 1): a sampled force
    sensor behind an anti-aliasing filter. The servo references change in steps once a period and
    the contact forces ring at that rate, so the sample at the period's end alone is biased. 0 gives
    that sample (and so does a call that takes no physics step, the start row).

    Returns ``OK``, ``DIVERGED`` (a MuJoCo warning counter grew past ``index[I_WARN0]``), ``BELLY``,
    ``LOW`` or ``TILTED`` (the fall criteria of :mod:`cpgait.backends.mujoco.backend`).
    """
    index, params, xmat, sensordata = mp.index, mp.params, mp.xmat, mp.sensordata
    n = mp.acc_sq.shape[0]
    sgn, off = mp.joint_sign, mp.joint_offset
    if n_substeps > 0:
        for i in range(n):
            for k in range(3):
                j = 3 * i + k
                mp.ctrl[index[N_INDEX_HEAD + LEG_SLOTS * i + S_CTRL + k]] = (q_ref[j] - off[j]) * sgn[j]
        acc = mp.force_acc
        for _ in range(n_substeps):
            mp.mj_step(mp.model_ptr, mp.data_ptr)
            for i in range(n):
                acc[i] += sensordata[index[N_INDEX_HEAD + LEG_SLOTS * i + S_TOUCH]]
            acc[n] += 1.0
    mean = params[P_FORCE_MEAN] > 0.0 and mp.force_acc[n] > 0.0
    body = index[I_BODY]
    r20, r21, r22 = xmat[body, 6], xmat[body, 7], xmat[body, 8]
    g = params[P_GRAVITY]
    for i in range(n):
        base = N_INDEX_HEAD + LEG_SLOTS * i
        f = mp.force_acc[i] / mp.force_acc[n] if mean else sensordata[index[base + S_TOUCH]]
        se.forces[i] = f
        se.contact[i] = f > mp.contact_n
        site = index[base + S_SITE]
        for k in range(3):
            # the angles of the state the positions below were computed from: mj_step computes
            # positions before it integrates, and implicitfast moves a hinge by dt * its new velocity
            qa = mp.qpos[index[base + S_QPOS + k]] - mp.timestep * mp.qvel[index[base + S_QVEL + k]]
            se.q[i, k] = qa * sgn[3 * i + k] + off[3 * i + k]
            se.effort[i, k] = mp.act_force[index[base + S_CTRL + k]] * sgn[3 * i + k]
            se.feet[i, k] = mp.site_xpos[site, k]
        a = index[base + S_ACC]
        az = sensordata[a] * r20 + sensordata[a + 1] * r21 + sensordata[a + 2] * r22 - g
        se.acc[i] = az
        if account == 1:
            mp.acc_sq[i] += az * az
    x, y, z = mp.xpos[body, 0], mp.xpos[body, 1], mp.xpos[body, 2]
    roll = math.atan2(r21, r22)
    pitch = math.asin(max(-1.0, min(1.0, -r20)))
    se.pose[0] = x
    se.pose[1] = y
    se.pose[2] = z
    se.pose[3] = roll
    se.pose[4] = pitch
    se.pose[5] = math.atan2(xmat[body, 3], xmat[body, 0])
    for k in range(3):
        se.com[k] = mp.subtree_com[body, k]
    if account == 1:   # the period ended: the next one averages its own physics steps
        for i in range(n + 1):
            mp.force_acc[i] = 0.0
    if account == 0:
        return OK
    if account == 1:
        work = 0.0
        for i in range(n):
            base = N_INDEX_HEAD + LEG_SLOTS * i
            for k in range(3):
                pw = mp.act_force[index[base + S_CTRL + k]] * mp.qvel[index[base + S_QVEL + k]]
                if pw > 0.0:
                    work += pw
        mp.energy[0] += work * params[P_DT]
    total = 0
    for w in range(mp.warnings.shape[0]):
        total += mp.warnings[w]
    if total != index[I_WARN0]:
        return DIVERGED
    if sensordata[index[I_BELLY]] > 0.0:
        return BELLY
    kind = index[I_GROUND]
    ground = 0.0
    if kind == GROUND_SLOPE:
        ground = x * params[P_TAN_SLOPE]
    elif kind == GROUND_HFIELD:
        lim, x0, cell = params[P_H_LIM], params[P_H_X0], params[P_H_CELL]
        if abs(x) <= lim and abs(y) <= lim:   # grid point nearest to (x, y); outside the field z = 0
            ground = mp.hfield[int(round((y - x0) / cell)), int(round((x - x0) / cell))]
    mp.diag[0] = z - ground
    mp.diag[1] = roll
    mp.diag[2] = pitch
    if (z - ground) * params[P_COS_SLOPE] < params[P_FALL_HEIGHT]:
        return LOW
    tilt = params[P_FALL_TILT]
    if abs(roll) > tilt or abs(pitch - params[P_PITCH_REF]) > tilt:
        return TILTED
    return OK


class MujocoPlant(NamedTuple):
    """One MuJoCo model and its data as the compiled control period reads them."""

    mj_step: object          # the ctypes mj_step (:func:`mj_step_function`)
    model_ptr: int           # MjModel._address
    data_ptr: int            # MjData._address
    n_substeps: int          # physics steps per control period
    timestep: float          # [s]
    ctrl: np.ndarray         # the mjData views
    qpos: np.ndarray
    qvel: np.ndarray
    act_force: np.ndarray
    sensordata: np.ndarray
    site_xpos: np.ndarray
    xpos: np.ndarray
    xmat: np.ndarray
    subtree_com: np.ndarray
    warnings: np.ndarray     # warning.number
    index: np.ndarray        # int64 addresses (module layout I_*, then LEG_SLOTS per leg)
    params: np.ndarray       # float64 constants (module layout P_*)
    hfield: np.ndarray       # (n, n) [m] height-field samples (rows y, columns x)
    acc_sq: np.ndarray       # (N,) summed squared shoulder accelerations
    energy: np.ndarray       # (1,) [J] servo positive work
    diag: np.ndarray         # (3,) height above the ground [m], roll, pitch [rad] of the last check
    contact_n: float         # [N] contact threshold (CONTACT_THRESHOLD_N)
    force_acc: np.ndarray    # (N + 1,) touch forces summed over the period's physics steps, and their count
    joint_sign: np.ndarray   # (3N,) q_model = sign (q - offset), leg order
    joint_offset: np.ndarray  # (3N,) [rad]


def placeholder(n_legs: int) -> MujocoPlant:
    """A :class:`MujocoPlant` of the right types that is never stepped (for the other plants' runs)."""
    z1, z2 = np.zeros(1), np.zeros((1, 1))
    # mjData's warning.number is a strided view: the placeholder's is one too (one compiled type)
    warnings = np.zeros(4, dtype=np.int32)[::2]
    return MujocoPlant(_NEVER_STEP, 0, 0, 0, 0.0, z1, z1, z1, z1, z1, z2, z2, z2, z2, warnings,
                       empty_index(n_legs), np.zeros(N_PARAMS), z2, np.zeros(n_legs), z1, np.zeros(3), 0.0,
                       np.zeros(n_legs + 1), np.ones(3 * n_legs), np.zeros(3 * n_legs))


def _never(model, data):   # pragma: no cover - a placeholder is never stepped
    raise RuntimeError("the placeholder MuJoCo plant was stepped")


_NEVER_STEP = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)(_never)


def empty_index(n_legs: int) -> np.ndarray:
    """A zeroed ``index`` array for ``n_legs`` legs."""
    return np.zeros(N_INDEX_HEAD + LEG_SLOTS * n_legs, dtype=np.int64)
