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

from ...layout import allocate

#: Status codes of :func:`control_period` (``diag`` holds the values the message needs).
OK, DIVERGED, BELLY, LOW, TILTED = 0, 1, 2, 3, 4

#: Ground kinds of the fall check.
GROUND_FLAT, GROUND_SLOPE, GROUND_HFIELD = 0, 1, 2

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
            ``mp.joint_offset``: 1 and 0 for cpgait's own models). A PD servo (one with a
            derivative gain ``kv``: an imported robot's, :mod:`cpgait.backends.mujoco.scene`)
            follows the references as a trajectory: over the period its reference moves linearly
            from the last period's to this one, at the velocity ``v`` that takes, which enters its
            derivative term (``ctrl = q + (kv / kp) v``: torque ``kp (q - q_joint) + kv (v -
            qdot)``); a servo without ``kv`` (the built-ins', whose damping is the motor's own)
            holds each reference over its period (``mp.ref_lead`` 0).
        se: the sensing buffers (:class:`cpgait.backends.plants.Sense`), written: forces [N], q [rad],
            feet [m, world], body pose (x, y, z [m], roll, pitch, yaw [rad], z-y-x Euler), COM [m],
            shoulder world-vertical accelerations [m/s^2] (gravity removed), the servos' joint torques
            [N m] (``actuator_force``, in cpgait's joint sense), contact (forces above
            ``contact_n``, :data:`cpgait.stability.geometry.CONTACT_THRESHOLD_N`).

    **Force reading.** With ``mp.force_mean`` (the default of the backend) the sensed
    forces are the touch sensors' mean over the physics steps of the control period so far
    (``mp.force_acc`` (N + 1,): the summed forces and their count, kept across the calls of one
    period that a video frame splits, reset when the period ends, ``account`` = 1): a sampled force
    sensor behind an anti-aliasing filter. The servo references change in steps once a period and
    the contact forces ring at that rate, so the sample at the period's end alone is biased. False gives
    that sample (and so does a call that takes no physics step, the start row).

    Returns ``OK``, ``DIVERGED`` (MuJoCo's warning counters add up to more than ``mp.warn0``), ``BELLY``,
    ``LOW`` or ``TILTED`` (the fall criteria of :mod:`cpgait.backends.mujoco.backend`).
    """
    xmat, sensordata = mp.xmat, mp.sensordata
    n = mp.acc_sq.shape[0]
    sgn, off = mp.joint_sign, mp.joint_offset
    if n_substeps > 0:
        acc = mp.force_acc
        lead, last = mp.ref_lead, mp.q_last
        trajectory = False   # a PD servo among them: its reference moves at every physics step
        for i in range(n):
            for k in range(3):
                j = 3 * i + k
                mp.ctrl[mp.actuator[i, k]] = (q_ref[j] - off[j]) * sgn[j]
                trajectory = trajectory or lead[j] > 0.0
        for _ in range(n_substeps):
            if trajectory:
                w = (acc[n] + 1.0) / mp.n_substeps   # the period's share done after this physics step
                for i in range(n):
                    for k in range(3):
                        j = 3 * i + k
                        if lead[j] > 0.0:   # the reference as a trajectory over the period, with its velocity
                            dq = q_ref[j] - last[j]
                            mp.ctrl[mp.actuator[i, k]] = (last[j] + w * dq + lead[j] * dq / mp.dt - off[j]) * sgn[j]
            mp.mj_step(mp.model_ptr, mp.data_ptr)
            for i in range(n):
                acc[i] += sensordata[mp.touch_adr[i]]
            acc[n] += 1.0
    mean = mp.force_mean and mp.force_acc[n] > 0.0
    body = mp.body
    r20, r21, r22 = xmat[body, 6], xmat[body, 7], xmat[body, 8]
    g = mp.gravity
    for i in range(n):
        f = mp.force_acc[i] / mp.force_acc[n] if mean else sensordata[mp.touch_adr[i]]
        se.forces[i] = f
        se.contact[i] = f > mp.contact_n
        site = mp.foot_site[i]
        for k in range(3):
            # the angles of the state the positions below were computed from: mj_step computes
            # positions before it integrates, and implicitfast moves a hinge by dt * its new velocity
            qa = mp.qpos[mp.qpos_adr[i, k]] - mp.timestep * mp.qvel[mp.qvel_adr[i, k]]
            se.q[i, k] = qa * sgn[3 * i + k] + off[3 * i + k]
            se.effort[i, k] = mp.act_force[mp.actuator[i, k]] * sgn[3 * i + k]
            se.feet[i, k] = mp.site_xpos[site, k]
        a = mp.acc_adr[i]
        az = sensordata[a[0]] * r20 + sensordata[a[1]] * r21 + sensordata[a[2]] * r22 - g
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
        for j in range(3 * n):   # and its references start from this one's
            mp.q_last[j] = q_ref[j]
    if account == 0:
        return OK
    if account == 1:
        work = 0.0
        for i in range(n):
            for k in range(3):
                pw = mp.act_force[mp.actuator[i, k]] * mp.qvel[mp.qvel_adr[i, k]]
                if pw > 0.0:
                    work += pw
        mp.energy[0] += work * mp.dt
    total = 0
    for w in range(mp.warnings.shape[0]):
        total += mp.warnings[w]
    if total != mp.warn0[0]:
        return DIVERGED
    if sensordata[mp.belly_adr] > 0.0:
        return BELLY
    kind = mp.ground
    ground = 0.0
    if kind == GROUND_SLOPE:
        ground = x * mp.tan_slope
    elif kind == GROUND_HFIELD:
        lim, x0, cell = mp.h_lim, mp.h_x0, mp.h_cell
        if abs(x) <= lim and abs(y) <= lim:   # grid point nearest to (x, y); outside the field z = 0
            ground = mp.hfield[int(round((y - x0) / cell)), int(round((x - x0) / cell))]
    mp.diag[0] = z - ground
    mp.diag[1] = roll
    mp.diag[2] = pitch
    if (z - ground) * mp.cos_slope < mp.fall_height:
        return LOW
    tilt = mp.fall_tilt
    if abs(roll) > tilt or abs(pitch - mp.pitch_ref) > tilt:
        return TILTED
    return OK


class MujocoPlant(NamedTuple):
    """One MuJoCo model and its data as the compiled control period reads them, by name.

    Each annotation is the field's type and shape (:mod:`cpgait.layout`; ``N`` the legs), from which
    :func:`placeholder` derives the plant of the other backends' runs."""

    # the engine
    mj_step: "fn"             # the ctypes mj_step (:func:`mj_step_function`)
    model_ptr: "i8"           # MjModel._address
    data_ptr: "i8"            # MjData._address
    n_substeps: "i8"          # physics steps per control period
    timestep: "f8"            # [s] physics timestep
    dt: "f8"                  # [s] control period (the servo work's sample interval)
    # the mjData views (fixed buffers for the MjData's lifetime)
    ctrl: "f8[1]"
    qpos: "f8[1]"
    qvel: "f8[1]"
    act_force: "f8[1]"
    sensordata: "f8[1]"
    site_xpos: "f8[1,1]"
    xpos: "f8[1,1]"
    xmat: "f8[1,1]"
    subtree_com: "f8[1,1]"
    warnings: "i4[2:2]"       # warning.number
    # where the signals are in the model, per leg in leg order (coxa, femur, tibia per joint)
    body: "i8"                # the base body's id
    belly_adr: "i8"           # sensordata address of the belly's touch sensor
    touch_adr: "i8[N]"        # sensordata address of each foot's touch sensor
    foot_site: "i8[N]"        # each foot site's id
    acc_adr: "i8[N,3]"        # sensordata addresses of each shoulder accelerometer's x, y, z
    qpos_adr: "i8[N,3]"       # each joint's qpos address
    qvel_adr: "i8[N,3]"       # each joint's qvel (dof) address
    actuator: "i8[N,3]"       # each joint's servo (actuator index)
    joint_sign: "f8[3N]"      # q_model = sign (q - offset), leg order
    joint_offset: "f8[3N]"    # [rad]
    ref_lead: "f8[3N]"        # [s] kv / kp of each PD servo (0: a servo without a derivative term)
    q_last: "f8[3N]"          # [rad] the references of the last control period (cpgait angles)
    # sensing
    gravity: "f8"             # [m/s^2]
    contact_n: "f8"           # [N] contact threshold (CONTACT_THRESHOLD_N)
    force_mean: "b1"          # forces: the mean over the period's physics steps (else the last sample)
    # the fall and divergence checks
    ground: "i8"              # GROUND_FLAT, GROUND_SLOPE or GROUND_HFIELD
    tan_slope: "f8"
    cos_slope: "f8"
    fall_height: "f8"         # [m] body height above the ground below which it fell
    fall_tilt: "f8"           # [rad] roll / pitch (from pitch_ref) beyond which it fell
    pitch_ref: "f8"           # [rad] the pitch of the standing robot
    hfield: "f8[1,1]"         # (n, n) [m] height-field samples (rows y, columns x)
    h_x0: "f8"                # [m] the height field's first grid coordinate
    h_cell: "f8"              # [m] its grid spacing
    h_lim: "f8"               # [m] its last grid coordinate
    warn0: "i8[1]"            # MuJoCo's warning total that is not a divergence (set at the start)
    # accumulated while it runs
    acc_sq: "f8[N]"           # summed squared shoulder accelerations
    energy: "f8[1]"           # [J] servo positive work
    diag: "f8[3]"             # height above the ground [m], roll, pitch [rad] of the last check
    force_acc: "f8[N+1]"      # touch forces summed over the period's physics steps, and their count


def placeholder(n_legs: int) -> MujocoPlant:
    """A :class:`MujocoPlant` of the right types that is never stepped (for the other plants' runs),
    every field the zero its annotation names (:func:`cpgait.layout.allocate`)."""
    return allocate(MujocoPlant, {"N": n_legs}, mj_step=_NEVER_STEP)


def _never(model, data):   # pragma: no cover - a placeholder is never stepped
    raise RuntimeError("the placeholder MuJoCo plant was stepped")


_NEVER_STEP = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)(_never)
