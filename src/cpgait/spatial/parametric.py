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

import functools
from dataclasses import dataclass, field

import numpy as np

from .. import kinematics
from ..kinematics.limits import _branch_limits, _knee_of
from ..robots.spec import RobotSpec
from . import _parametric_kernel
from .trajectories import FootPath, foot_targets_body

TABLE_SAMPLES = 4096
#: Foot-path tables kept for reuse in a process (:func:`path_table`; each ~100-150 kB).
TABLE_CACHE = 128


def path_beta(path: FootPath, beta: float) -> float:
    """The support factor ``path``'s targets depend on: ``beta`` for the bezier (its end velocity),
    0.5 for the other shapes (the same targets at every beta)."""
    return float(beta) if path.shape == "bezier" else 0.5


@functools.lru_cache(maxsize=TABLE_CACHE)
def path_table(robot: RobotSpec, path: FootPath, turn_rate: float, beta: float) -> np.ndarray:
    """The foot targets ``(TABLE_SAMPLES, N, 3)`` [m, body frame, DF = 0] of ``robot``'s legs on
    ``path`` at companded phases ``k / TABLE_SAMPLES``, read-only; the same arguments return the
    same array (a policy that returns to a path reuses its table)."""
    c = np.arange(TABLE_SAMPLES) / TABLE_SAMPLES
    table = foot_targets_body(path, c[:, None], robot.neutral_feet_body(), None, turn_rate, beta)   # one phase, all legs
    table.flags.writeable = False
    return table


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
    """Foot path + DF + IK for one robot (section 5, Fig. 11). Tables are built lazily per beta and
    per path: :meth:`set_path` makes a new path current (its ``path_id`` one higher) while the
    tables of the earlier ones stay until :meth:`keep_tables` drops them, so a leg can finish its
    step on the path it started (the step loop moves a leg to the current path at its lift-off).

    Attributes:
        robot: the robot.
        path: the current foot path (shape, stroke, step height) every leg follows.
        turn_rate: in [-1, 1], see :func:`foot_targets_body` (part of the path).
        knee: knee branch ('up' | 'down'), default the leg's.
        path_id: the current path's number (0 for the first).
    """

    robot: RobotSpec
    path: FootPath
    turn_rate: float = 0.0
    knee: str | None = None
    path_id: int = field(default=0, init=False)
    _betas: list = field(default_factory=list, init=False, repr=False)
    _paths: list = field(default_factory=list, init=False, repr=False)
    _path_of: dict = field(default_factory=dict, init=False, repr=False)
    _table_list: list = field(default_factory=list, init=False, repr=False)
    _stacked: np.ndarray | None = field(default=None, init=False, repr=False)

    def __post_init__(self):
        self._neutral = self.robot.neutral_feet_body()
        xyz, yaw = self.robot.mounts()
        self._mount = np.ascontiguousarray(xyz)
        self._yc, self._ys = np.cos(yaw), np.sin(yaw)
        leg = self.robot.leg
        self._lengths = np.array([leg.coxa_m, leg.femur_m, leg.tibia_m])
        knee = leg.knee if self.knee is None else self.knee
        lo, hi = _branch_limits(leg, _knee_of(leg, knee))
        self._lo, self._hi = np.ascontiguousarray(lo), np.ascontiguousarray(hi)
        self._knee_up = knee == "up"

    @classmethod
    def from_config(cls, cfg, robot: RobotSpec) -> "ParametricSpatial":
        """The stage of a resolved :class:`~cpgait.pipeline.config.WalkConfig` on ``robot``: its foot
        path (shape, stroke, step height) and turn rate."""
        return cls(robot, FootPath(cfg.shape, cfg.stroke_mm * 1e-3, cfg.step_height_mm * 1e-3), cfg.turn_rate)

    def kernel_fields(self) -> dict:
        """Its fields of the step loop's ``Spatial``: the path tables, each table's path, the current path."""
        return {"tables": self._tables, "table_path": self.table_paths, "path_now": int(self.path_id)}

    @property
    def neutral_body(self) -> np.ndarray:
        """Neutral foot positions ``(N, 3)`` [m, body frame]."""
        return self._neutral

    def planned_path(self, beta: float, samples: int = TABLE_SAMPLES, path_id: int | None = None) -> np.ndarray:
        """Foot targets ``(samples, N, 3)`` [m, body frame, DF = 0] over one cycle of companded phase,
        on path ``path_id`` (default the current one)."""
        path, turn = self._path_and_turn(path_id)
        c = np.arange(samples) / samples
        return foot_targets_body(path, c[:, None], self._neutral, None, turn, beta)

    def _path_and_turn(self, path_id: int | None) -> tuple[FootPath, float]:
        """The foot path and turn rate of path ``path_id`` (None: the current one); KeyError for a
        dropped one."""
        if path_id is None or path_id == self.path_id:
            return self.path, self.turn_rate
        return self._path_of[int(path_id)]

    @property
    def table_paths(self) -> np.ndarray:
        """``(T,)`` int64: the path number of each table."""
        return np.array(self._paths, dtype=np.int64)

    def table_index(self, beta: float, path_id: int | None = None) -> int:
        """Index of the table for ``beta`` on path ``path_id`` (default the current one; built on
        first use: an earlier path only while :meth:`keep_tables` kept one of its tables)."""
        pid = self.path_id if path_id is None else int(path_id)
        for k, (b, p) in enumerate(zip(self._betas, self._paths)):
            if b == beta and p == pid:
                return k
        path, turn = self._path_and_turn(pid)
        self._table_list.append(path_table(self.robot, path, float(turn), path_beta(path, beta)))
        self._stacked = None
        self._betas.append(float(beta))
        self._paths.append(pid)
        return len(self._betas) - 1

    @property
    def _tables(self) -> np.ndarray:
        """``(T, TABLE_SAMPLES, N, 3)``: every table, in index order."""
        if self._stacked is None:
            self._stacked = np.stack(self._table_list)
        return self._stacked

    def set_path(self, path: FootPath, turn_rate: float) -> None:
        """Make ``path`` with ``turn_rate`` the current path (``path_id`` + 1); its tables are built
        on first use (:meth:`table_index`)."""
        self._path_of[self.path_id] = (self.path, self.turn_rate)
        self.path, self.turn_rate = path, float(turn_rate)
        self.path_id += 1

    def keep_tables(self, keep) -> np.ndarray:
        """Keep the tables ``keep`` (indices), drop the others. Returns
        ``(T_old,)`` int64: each old index's new one (-1: dropped)."""
        wanted = {int(k) for k in np.ravel(keep)}
        kept = sorted(k for k in wanted if 0 <= k < len(self._betas))
        remap = np.full(len(self._betas), -1, dtype=np.int64)
        remap[kept] = np.arange(len(kept))
        self._table_list = [self._table_list[k] for k in kept]
        self._stacked = None
        self._betas = [self._betas[k] for k in kept]
        self._paths = [self._paths[k] for k in kept]
        live = set(self._paths) | {self.path_id}
        self._path_of = {p: v for p, v in self._path_of.items() if p in live}
        return remap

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
