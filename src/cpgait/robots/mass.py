"""Mass distribution of a robot: the centre of mass from the joint angles.

The compiled kernel :func:`com_body_into` ``(q (N, 3), model, out (3,))`` is the one implementation;
``model`` is the :class:`MassModel` of :func:`mass_model` (built once per robot). :func:`com_body`
and :func:`link_centres_hip` loop it over leading axes.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numba import njit

from .. import kinematics
from ..kinematics.closed_form import _closed_form
from ..kinematics.frames import _body_from_hip, _check_legs
from ..kinematics.generic import _chain
from .spec import RobotSpec

#: [m/s^2] standard gravity: the one value every weight in cpgait is made with.
GRAVITY = 9.81


class MassModel(NamedTuple):
    """The mass model of a robot for the compiled kernels (build: :func:`mass_model`).

    ``frames``: the :class:`~cpgait.kinematics.LegFrames` (link lengths, mounts); ``link_mass (3,)``
    [kg] of the coxa, femur and tibia links (uniform, each's mass at its centre); ``leg_mass`` [kg]
    their sum; ``total_mass`` [kg] body plus all legs (the body's own mass at the body-frame origin).
    """

    frames: kinematics.LegFrames
    link_mass: np.ndarray
    leg_mass: float
    total_mass: float


@lru_cache(maxsize=64)
def mass_model(robot: RobotSpec) -> MassModel:
    """The :class:`MassModel` of ``robot`` (cached: do not modify its arrays)."""
    masses = np.array([robot.coxa_mass_kg, robot.femur_mass_kg, robot.tibia_mass_kg])
    return MassModel(kinematics.leg_frames(robot), masses, float(masses.sum()), float(robot.total_mass_kg))


@njit(cache=True, inline="always")
def _link_rho_z(l1, l2, l3, q2, q3):
    """Centres of the coxa, femur and tibia links in the leg plane: ``(rho0, rho1, rho2, z0, z1, z2)``
    [m], ``rho`` horizontal from the coxa axis, for femur and tibia angles ``q2``, ``q3`` [rad]."""
    knee_rho = l1 + l2 * math.cos(q2)
    knee_z = l2 * math.sin(q2)
    return (0.5 * l1, l1 + 0.5 * l2 * math.cos(q2), knee_rho + 0.5 * l3 * math.cos(q2 + q3),
            0.0, 0.5 * knee_z, knee_z + 0.5 * l3 * math.sin(q2 + q3))


@njit(cache=True)
def link_centres_into(l1, l2, l3, q, out):
    """Centres ``out (3 links, 3)`` [m, hip frame] of the links of one leg at ``q (3,)`` [rad]."""
    r0, r1, r2, z0, z1, z2 = _link_rho_z(l1, l2, l3, q[1], q[2])
    c1, s1 = math.cos(q[0]), math.sin(q[0])
    out[0, 0], out[0, 1], out[0, 2] = r0 * c1, r0 * s1, z0
    out[1, 0], out[1, 1], out[1, 2] = r1 * c1, r1 * s1, z1
    out[2, 0], out[2, 1], out[2, 2] = r2 * c1, r2 * s1, z2


@njit(cache=True, inline="always")
def com_body_into(q, model, out):
    """Whole-robot centre of mass ``out (3,)`` [m, body frame] at joint angles ``q (N, 3)`` [rad].

    Per leg the links' mass-weighted mean centre (hip frame, then body frame); the legs' mean weighted
    by their share of the total mass (the body's own mass sits at the origin).
    """
    fr = model.frames
    l1, l2, l3 = fr.lengths[0], fr.lengths[1], fr.lengths[2]
    m0, m1, m2 = model.link_mass[0], model.link_mass[1], model.link_mass[2]
    msum = model.leg_mass
    sx = sy = sz = 0.0
    for i in range(q.shape[0]):
        if fr.topology == kinematics.GENERIC:   # each link's centre midway between its joints (foot)
            f, j2, j3, _a2, _a3 = _chain(fr.axes[i], fr.links[i], q[i, 0], q[i, 1], q[i, 2])
            hx = (0.5 * j2[0] * m0 + 0.5 * (j2[0] + j3[0]) * m1 + 0.5 * (j3[0] + f[0]) * m2) / msum
            hy = (0.5 * j2[1] * m0 + 0.5 * (j2[1] + j3[1]) * m1 + 0.5 * (j3[1] + f[1]) * m2) / msum
            hz = (0.5 * j2[2] * m0 + 0.5 * (j2[2] + j3[2]) * m1 + 0.5 * (j3[2] + f[2]) * m2) / msum
        else:
            r0, r1, r2, z0, z1, z2 = _link_rho_z(l1, l2, l3, q[i, 1], q[i, 2])
            c1, s1 = math.cos(q[i, 0]), math.sin(q[i, 0])
            hx = (r0 * c1 * m0 + r1 * c1 * m1 + r2 * c1 * m2) / msum
            hy = (r0 * s1 * m0 + r1 * s1 * m1 + r2 * s1 * m2) / msum
            hz = (z0 * m0 + z1 * m1 + z2 * m2) / msum
        bx, by, bz = _body_from_hip(fr, i, hx, hy, hz)
        if i == 0:
            sx, sy, sz = bx, by, bz
        else:
            sx, sy, sz = sx + bx, sy + by, sz + bz
    out[0] = msum * sx / model.total_mass
    out[1] = msum * sy / model.total_mass
    out[2] = msum * sz / model.total_mass


@njit(cache=True)
def _com_many(q, model, out):
    for k in range(q.shape[0]):
        com_body_into(q[k], model, out[k])


@njit(cache=True)
def _centres_many(l1, l2, l3, q, out):
    for k in range(q.shape[0]):
        link_centres_into(l1, l2, l3, q[k], out[k])


def link_centres_hip(robot: RobotSpec, q: np.ndarray) -> np.ndarray:
    """Centres of the coxa, femur and tibia links ``(..., N, 3, 3)`` [m, hip frames] (uniform links).

    ``q``: ``(..., N, 3)`` [rad]; the last-but-one axis of the result is the link, the last the coordinate.
    """
    _closed_form(robot.leg, "link_centres_hip")
    q = np.asarray(q, dtype=float)
    flat = np.ascontiguousarray(q).reshape(-1, 3)
    out = np.empty((flat.shape[0], 3, 3))
    leg = robot.leg
    _centres_many(float(leg.coxa_m), float(leg.femur_m), float(leg.tibia_m), flat, out)
    return out.reshape(q.shape + (3,))


def com_body(robot: RobotSpec, q: np.ndarray) -> np.ndarray:
    """Whole-robot centre of mass ``(..., 3)`` [m, body frame] for joint angles ``(..., N, 3)`` [rad].

    The body's own mass sits at the body-frame origin; each link's at its centre.
    """
    q = np.asarray(q, dtype=float)
    _check_legs(robot, "q", q)
    flat = np.ascontiguousarray(q).reshape(-1, robot.n_legs, 3)
    out = np.empty((flat.shape[0], 3))
    _com_many(flat, mass_model(robot), out)
    return out.reshape(q.shape[:-2] + (3,))
