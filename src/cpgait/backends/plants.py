"""The plants the step loop drives, one registry: what a control period does to the robot and
what is sensed after it.

=============  ====  ==========================================================================
plant          code  a control period
=============  ====  ==========================================================================
``kinematic``  0     the ideal walker (:mod:`cpgait.backends.kinematic`): joints at the references,
                     feet in contact held in place, the body moved with them
``mujoco``     1     ``n_substeps`` physics steps of the MuJoCo model with the servos at the
                     references (:mod:`cpgait.backends.mujoco.kernel`), sensing and fall checks
=============  ====  ==========================================================================

The SSC-32 servos are driven next to the kinematic plant (which supplies what they cannot
sense). A :class:`Plant` carries every plant's data; :func:`make_plant` fills the ones a run does
not use with placeholders of the same types (:data:`PLACEHOLDERS`), so the compiled step loop has
one type for every run. :data:`BACKEND_KINDS` lists the backends a walk can drive (``--backend``)
and how each is made. This module does not import ``mujoco``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from numba import njit

import numpy as np

from .kinematic import kinematic_apply, kinematic_sense, kinematic_state
from .mujoco.kernel import OK, control_period
from .mujoco.kernel import placeholder as mujoco_placeholder

PLANT_KINEMATIC, PLANT_MUJOCO = 0, 1

#: Every plant and its code.
PLANT_CODES = {"kinematic": PLANT_KINEMATIC, "mujoco": PLANT_MUJOCO}

#: Status of :func:`plant_period` when it stopped inside a period at the pause time.
PAUSED = -2


class BackendKind(NamedTuple):
    """A backend a walk can drive: ``help`` says what it is; ``make``: ``"module:callable"`` that
    makes it from the resolved configuration and the robot, ``(cfg, robot)``, imported when a walk
    needs it (None: no backend, the kinematic walker alone)."""

    help: str
    make: str | None


#: Every backend a walk can drive (``--backend``), by name.
BACKEND_KINDS = {
    "kinematic": BackendKind("the ideal walker", None),
    "mujoco": BackendKind("MuJoCo physics", "cpgait.backends.mujoco.backend:MujocoBackend.from_config"),
    "ssc32": BackendKind("SSC-32 servos", "cpgait.backends.ssc32.driver:from_config"),
}


class Plant(NamedTuple):
    """The plant of a run: its code and every plant's data (the unused ones placeholders)."""

    kind: int
    mujoco: object       # cpgait.backends.mujoco.kernel.MujocoPlant
    kin_state: object    # cpgait.backends.kinematic.KinematicState
    kin_consts: object   # cpgait.backends.kinematic.KinematicConsts


#: The :class:`Plant` fields a plant may leave out, each a function of the leg count that makes the
#: field's placeholder (the kinematic walker's state is zeroed until its start).
PLACEHOLDERS = {"mujoco": mujoco_placeholder, "kin_state": kinematic_state}


def make_plant(kind: str, n_legs: int, kin_consts, **data) -> Plant:
    """The :class:`Plant` of ``kind`` (a key of :data:`PLANT_CODES`) for ``n_legs`` legs: its own
    fields ``data`` by name, ``kin_consts`` (the robot's, which every plant carries), every other
    field a placeholder (:data:`PLACEHOLDERS`)."""
    fields = {name: make(n_legs) for name, make in PLACEHOLDERS.items()} | data
    return Plant(kind=PLANT_CODES[kind], kin_consts=kin_consts, **fields)


class Sense(NamedTuple):
    """What a plant measured after a step, by name (``N`` legs)."""

    forces: np.ndarray        # (N,) [N] foot normal forces (0 without force sensing)
    q: np.ndarray             # (N, 3) [rad] joint angles
    feet: np.ndarray          # (N, 3) [m, world] foot points
    pose: np.ndarray          # (6,) body x, y, z [m], roll, pitch, yaw [rad]
    com: np.ndarray           # (3,) [m, world] centre of mass
    acc: np.ndarray           # (N,) [m/s^2] shoulder vertical accelerations (0 without)
    contact: np.ndarray       # (N,) bool, foot on the ground
    effort: np.ndarray        # (N, 3) [N m] joint torques of the servos about cpgait's joint axes (0 without)


def empty_sense(n_legs: int) -> Sense:
    """Zeroed sensing buffers for ``n_legs`` legs."""
    n = n_legs
    return Sense(np.zeros(n), np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(6), np.zeros(3), np.zeros(n),
                 np.zeros(n, dtype=np.bool_), np.zeros((n, 3)))


@njit(cache=True)
def plant_sense(plant, q_ref, se):
    """Sense the plant's current state into ``se`` without advancing it; returns a status."""
    if plant.kind == PLANT_MUJOCO:
        zero = plant.mujoco.n_substeps * 0   # a run-time int, not a literal: one compiled control_period
        return control_period(plant.mujoco, zero, zero, q_ref, se)
    if plant.kind == PLANT_KINEMATIC:
        kinematic_sense(plant.kin_state, plant.kin_consts, se.feet, se.contact, se.pose, se.com, se.q)
        return OK
    raise ValueError("unknown plant code")


@njit(cache=True)
def plant_period(plant, q_ref, t_start, pause_t, resume, se):
    """One control period with the references ``q_ref`` (3N,) [rad], starting at ``t_start`` [s],
    then sense into ``se``; returns a status (OK, a plant stop code, or :data:`PAUSED`).

    ``pause_t`` [s]: a time inside the period at which to stop and return :data:`PAUSED` (a video
    frame); ``resume`` (1,) int counts the physics steps of the period already taken (0 at a
    period's start; the call after a pause continues from there).
    """
    if plant.kind == PLANT_MUJOCO:
        mp = plant.mujoco
        n = mp.n_substeps
        done = resume[0]
        if pause_t >= 0.0:
            j = math.ceil((pause_t - t_start) / mp.timestep - 1e-6)
            if done < j < n:
                control_period(mp, j - done, n * 0, q_ref, se)
                resume[0] = j
                return PAUSED
        resume[0] = 0
        return control_period(mp, n - done, n * 0 + 1, q_ref, se)
    if plant.kind == PLANT_KINEMATIC:
        kinematic_apply(q_ref.reshape(se.q.shape), plant.kin_state, plant.kin_consts)
        kinematic_sense(plant.kin_state, plant.kin_consts, se.feet, se.contact, se.pose, se.com, se.q)
        return OK
    raise ValueError("unknown plant code")
