"""Names resolved once: where a robot's state lives in a compiled MuJoCo model.

The backend, the scene builder and the drawing resolve the model's names (the base body, its free
joint, the servos ``<leg>_<joint>`` and their joints) here, into indices and slices of ``qpos``,
``qvel`` and ``ctrl``; everything else indexes those arrays only through them (the compiled plant's
sensor addresses: :class:`cpgait.backends.mujoco.kernel.MujocoPlant`, resolved by name in
:meth:`cpgait.backends.mujoco.backend.MujocoBackend._index`).
"""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np

from ...legs import JOINTS
from ...robots.spec import RobotSpec


class FreeJoint(NamedTuple):
    """A free joint's slices of ``qpos`` and ``qvel``: ``pos`` the position (3) [m, world], ``quat``
    the orientation (4, w x y z), ``vel`` the linear velocity (3) [m/s, world]."""

    pos: slice
    quat: slice
    vel: slice


def free_joint(model: mujoco.MjModel, body: int) -> FreeJoint:
    """The :class:`FreeJoint` slices of the free joint of body ``body`` (its id) in ``model``."""
    m = model
    j = next(j for j in range(m.njnt) if m.jnt_bodyid[j] == body and m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE)
    q, v = int(m.jnt_qposadr[j]), int(m.jnt_dofadr[j])
    return FreeJoint(slice(q, q + 3), slice(q + 3, q + 7), slice(v, v + 3))


class JointAddresses(NamedTuple):
    """Where a robot's state lives in ``qpos``: ``body`` (the base body's id), ``free`` (its free
    joint's :class:`FreeJoint` slices), ``qpos`` ``(3N,)`` the leg joints' indices and ``servo``
    ``(3N,)`` their actuators, leg order, coxa, femur, tibia."""

    body: int
    free: FreeJoint
    qpos: np.ndarray
    servo: np.ndarray


def joint_addresses(model: mujoco.MjModel, robot: RobotSpec, base: str) -> JointAddresses:
    """The :class:`JointAddresses` of ``robot`` in ``model`` (servos named ``<leg>_<joint>``)."""
    m = model
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, base)
    servo = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{k}_{j}") for k in robot.leg_names for j in JOINTS]
    qpos = [int(m.jnt_qposadr[int(m.actuator_trnid[a, 0])]) for a in servo]
    return JointAddresses(int(body), free_joint(m, body), np.array(qpos), np.array(servo))
