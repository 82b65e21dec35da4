"""The parametric spatial subsystem of Model 3 (section 5): companded phase -> foot targets -> joints.

Foot targets come from :func:`cpgait.spatial.trajectories.foot_targets_body`; to keep the control
step cheap (the whole controller step of a hexapod must cost a small part of a ~65 us physics
step) the path of every leg is tabulated once per support factor at ``TABLE_SAMPLES`` phases and
interpolated linearly in a numba kernel that also adds the displacement factor and runs the
analytic IK. The support phase is a straight line, so its interpolation is exact; over the
transfer the table error is below 1e-7 m for the shipped shapes (tested). Targets outside a leg's
workspace are clamped to the nearest reachable point by :mod:`cpgait.kinematics` and flagged.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import kinematics
from ..robots.spec import RobotSpec
from . import _parametric_kernel
from .trajectories import FootPath, foot_targets_body

TABLE_SAMPLES = 4096


@dataclass(frozen=True)
class SpatialOutput:
    """Result of the spatial stage for a batch ``B`` of robots with ``N`` legs.

    Attributes:
        feet_body: ``(B, N, 3)`` [m] foot targets in the body frame (after DF and any clamping).
        q: ``(B, N, 3)`` [rad] joint references.
        clamped: ``(B, N)`` bool, legs whose target was moved to the workspace boundary.
    """

    feet_body: np.ndarray
    q: np.ndarray
    clamped: np.ndarray


@dataclass
class ParametricSpatial:
    """Foot path + DF + IK for one robot (section 5, Fig. 11). Tables are built lazily per beta.

    Attributes:
        robot: the robot.
        path: the foot path (shape, stroke, step height) every leg follows.
        turn_rate: in [-1, 1], see :func:`foot_targets_body`.
        knee: knee branch ('up' | 'down'), default the leg's.
    """

    robot: RobotSpec
    path: FootPath
    turn_rate: float = 0.0
    knee: str | None = None
    _betas: list = field(default_factory=list, init=False, repr=False)
    _tables: np.ndarray | None = field(default=None, init=False, repr=False)

    def __post_init__(self):
        self._neutral = self.robot.neutral_feet_body()
        xyz, yaw = self.robot.mounts()
        self._mount = np.ascontiguousarray(xyz)
        self._yc, self._ys = np.cos(yaw), np.sin(yaw)
        leg = self.robot.leg
        self._lengths = np.array([leg.coxa_m, leg.femur_m, leg.tibia_m])
        knee = leg.knee if self.knee is None else self.knee
        lo, hi = kinematics._branch_limits(leg, kinematics._knee_of(leg, knee))
        self._lo, self._hi = np.ascontiguousarray(lo), np.ascontiguousarray(hi)
        self._knee_up = knee == "up"

    @property
    def neutral_body(self) -> np.ndarray:
        """Neutral foot positions ``(N, 3)`` [m, body frame]."""
        return self._neutral

    def planned_path(self, beta: float, samples: int = TABLE_SAMPLES) -> np.ndarray:
        """Foot targets ``(samples, N, 3)`` [m, body frame, DF = 0] over one cycle of companded phase."""
        c = np.arange(samples) / samples
        cph = np.broadcast_to(c[:, None], (samples, self.robot.n_legs))
        return foot_targets_body(self.path, cph, self._neutral, None, self.turn_rate, beta)

    def table_index(self, beta: float) -> int:
        """Index of the table for ``beta`` (built on first use)."""
        for k, b in enumerate(self._betas):
            if b == beta:
                return k
        table = self.planned_path(beta)[None]
        self._tables = table if self._tables is None else np.concatenate((self._tables, table))
        self._betas.append(float(beta))
        return len(self._betas) - 1

    def check_reachable(self, beta: float, df_xy=(0.0, 0.0)) -> None:
        """Raise :class:`~cpgait.kinematics.WorkspaceError` if the path with DF leaves any leg's workspace."""
        p = self.planned_path(beta, 512)
        p[..., :2] += np.asarray(df_xy, dtype=float)
        kinematics.check_reachable(self.robot, p, what="foot path (stroke / step height / DF)", knee=self.knee)

    def solve(self, cphase: np.ndarray, tab_idx: np.ndarray, df_xy: np.ndarray, signal=None) -> SpatialOutput:
        """Joint references for companded phases ``(B, N)``, table indices ``(B, N)`` and DF ``(B, 2)`` [m].

        ``signal`` (the temporal source's raw output) is part of the spatial-stage interface for
        stages that read it (the FFNN); the parametric path uses the phase only (section 5).
        """
        b, n = cphase.shape
        feet = np.empty((b, n, 3))
        q = np.empty((b, n, 3))
        bad = np.empty((b, n), dtype=np.bool_)
        _parametric_kernel.spatial_step(
            np.ascontiguousarray(cphase, dtype=np.float64), np.ascontiguousarray(tab_idx, dtype=np.int64),
            self._tables, np.ascontiguousarray(df_xy, dtype=np.float64), self._mount, self._yc, self._ys,
            kinematics.topology_code(self.robot.leg), self._lengths, self._lo, self._hi, self._knee_up, kinematics.REACH_TOL_M, kinematics.LIMIT_TOL_RAD,
            feet, q, bad)
        if bad.any():
            q_fix, moved = kinematics.q_from_foot_body(self.robot, feet, clamp=True, knee=self.knee)
            q = np.where(bad[..., None], q_fix, q)
            bad = bad & moved
            feet = np.where(bad[..., None], kinematics.foot_body_from_q(self.robot, q), feet)
        return SpatialOutput(feet, q, bad)
