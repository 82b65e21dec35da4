"""Mass distribution of a robot: the centre of mass from the joint angles (numpy only)."""

from __future__ import annotations

import numpy as np

from .. import kinematics
from .spec import RobotSpec


def link_centres_hip(robot: RobotSpec, q: np.ndarray) -> np.ndarray:
    """Centres of the coxa, femur and tibia links ``(..., N, 3, 3)`` [m, hip frames] (uniform links).

    ``q``: ``(..., N, 3)`` [rad]; the last-but-one axis of the result is the link, the last the coordinate.
    """
    leg = robot.leg
    q = np.asarray(q, dtype=float)
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    c1, s1 = np.cos(q1), np.sin(q1)
    knee_rho = leg.coxa_m + leg.femur_m * np.cos(q2)
    knee_z = leg.femur_m * np.sin(q2)
    rho = np.stack([0.5 * leg.coxa_m * np.ones_like(q1),
                    leg.coxa_m + 0.5 * leg.femur_m * np.cos(q2),
                    knee_rho + 0.5 * leg.tibia_m * np.cos(q2 + q3)], axis=-1)
    z = np.stack([np.zeros_like(q1), 0.5 * knee_z, knee_z + 0.5 * leg.tibia_m * np.sin(q2 + q3)], axis=-1)
    return np.stack([rho * c1[..., None], rho * s1[..., None], z], axis=-1)


def com_body(robot: RobotSpec, q: np.ndarray) -> np.ndarray:
    """Whole-robot centre of mass ``(..., 3)`` [m, body frame] for joint angles ``(..., N, 3)`` [rad].

    The body's own mass sits at the body-frame origin; each link's at its centre.
    """
    centres = link_centres_hip(robot, q)  # (..., N, 3 links, 3)
    masses = np.array([robot.coxa_mass_kg, robot.femur_mass_kg, robot.tibia_mass_kg])
    leg_com_hip = np.einsum("...lk,l->...k", centres, masses) / masses.sum()  # (..., N, 3)
    leg_com_body = kinematics.body_from_hip(robot, leg_com_hip)
    total = robot.total_mass_kg
    return (masses.sum() * leg_com_body.sum(axis=-2)) / total
