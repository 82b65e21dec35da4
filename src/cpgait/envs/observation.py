"""The environment's observation (the layout of :class:`cpgait.envs.walker.CpgaitEnv`'s docstring):
the entries of each ``obs_mode`` in the full observation of ``8 N + 12`` entries, their names and
bounds, and the work arrays of the compiled observation (:func:`cpgait.envs._kernel.observe_robot`)."""

from __future__ import annotations

import math

import numpy as np

from . import _kernel
from .action import PARAMETERS

OBS_MODES = ("full", "blind", "cpg")


def obs_rows(obs_mode: str, n: int) -> np.ndarray:
    """The entries of the full observation of ``n`` legs that ``obs_mode`` observes, in order."""
    full = np.arange(8 * n + 12)
    if obs_mode == "full":
        return full
    if obs_mode == "blind":
        return np.concatenate([full[:3 * n], full[5 * n:]])
    return np.concatenate([full[:3 * n], full[8 * n + 4:]])


def obs_names(n: int) -> list[str]:
    """The name of each entry of the full observation of ``n`` legs."""
    legs = [f"leg{i}" for i in range(n)]
    return ([f"cos_phase_{l}" for l in legs] + [f"sin_phase_{l}" for l in legs] + [f"planned_{l}" for l in legs]
            + [f"contact_{l}" for l in legs] + [f"force_{l}" for l in legs]
            + ["roll", "pitch", "roll_rate", "pitch_rate"]
            + [f"q_{l}_{j}" for l in legs for j in ("coxa", "femur", "tibia")]
            + [name for name, _ in PARAMETERS] + ["command_speed"])


def obs_bounds(n: int, table: np.ndarray, cfg) -> tuple[np.ndarray, np.ndarray]:
    """Each full observation entry's bounds where the physics or the action bounds it: cos and
    sin in [-1, 1], support and contact 0/1, forces >= 0, roll in [-pi, pi], pitch in [-pi/2,
    pi/2], the CPG parameters within the action's range (``table`` (3, 7), their values at -1, 0
    and +1; the DF also within the loop's ``df_limit_mm`` of it); rates, joint angles and the
    command unbounded."""
    lo, hi = np.full(8 * n + 12, -np.inf), np.full(8 * n + 12, np.inf)
    lo[:2 * n], hi[:2 * n] = -1.0, 1.0
    lo[2 * n:4 * n], hi[2 * n:4 * n] = 0.0, 1.0
    lo[4 * n:5 * n] = 0.0
    lo[5 * n:5 * n + 2], hi[5 * n:5 * n + 2] = (-math.pi, -math.pi / 2), (math.pi, math.pi / 2)
    p_lo, p_hi = table.min(axis=0), table.max(axis=0)
    loop = cfg.df_limit_mm if cfg.pcrg != "none" else 0.0
    p_lo[4:6] -= loop
    p_hi[4:6] += loop
    moves = p_lo < p_hi   # a parameter the policy cannot move is left unbounded (not a zero-width box)
    lo[8 * n + 4:8 * n + 11] = np.where(moves, p_lo, -np.inf)
    hi[8 * n + 4:8 * n + 11] = np.where(moves, p_hi, np.inf)
    return lo, hi


def obs_work(n: int, decimation: int, rows: np.ndarray) -> _kernel.ObsWork:
    """The compiled observation's work arrays of a robot of ``n`` legs observing the entries ``rows``
    (:func:`obs_rows`) after policy steps of ``decimation`` control steps."""
    return _kernel.ObsWork(np.empty(5), np.empty(decimation + 1), np.empty(8 * n + 12), rows.astype(np.int64),
                           np.empty(len(rows), dtype=np.float32), np.zeros(2))


def set_now(work: _kernel.ObsWork, points, command_mps: float) -> None:
    """The CPG parameters in force that the observation reports, from the walk's set-points
    ``points`` (a :class:`cpgait.pipeline.setpoints.SetPoints`), and the command [m/s], into ``work.now``."""
    now = work.now
    now[0], now[1], now[2], now[3], now[4] = (points.frequency_hz, points.stroke_mm, points.step_height_mm,
                                              points.turn_rate, command_mps)
