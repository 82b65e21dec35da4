"""The summary of a run (``metrics.json``, docs/output.md) from its arrays.

Definitions, in full: ``docs/output.md``. Margins and speed are taken after the first gait cycle (after the start ramp's end and one
cycle more, where a walk starts with one).
"""

from __future__ import annotations

import numpy as np

from ..robots.mjcf import foot_radius_of
from ..stability import geometry
from .metrics_contact import physics_contact_metrics
from .config import WalkConfig

#: A margin counts as negative below this [m]: a COP on the segment between two feet reads 0 up to
#: rounding (|SSM| ~ 1e-17 m), which would otherwise count as negative about half the time.
NEGATIVE_MARGIN_TOL_M = 1e-9


def add_margins(a: dict) -> None:
    """Add the derived margin arrays [m] to a run's arrays (in place): ``ssm_m`` (of the measured
    COP on physics runs, of the centre of mass otherwise), ``ssm_com_m`` (physics runs) and
    ``ssm_best_m`` (the bound: the largest margin any point could have on each step's support)."""
    feet, contact = a["feet_world"][..., :2], a["contact"]
    ssm_com = geometry.ssm_series(a["com_world"][:, :2], feet, contact)
    a["ssm_best_m"] = geometry.best_margin_series(feet, contact)[0]
    if "force" in a:   # as the chapter measured it: from the measured centre of pressure
        a["ssm_com_m"] = ssm_com
        a["ssm_m"] = geometry.ssm_series(a["cop"], feet, contact)
    else:
        a["ssm_m"] = ssm_com


def walk_metrics(a: dict, cfg: WalkConfig, robot) -> dict:
    """The summary of docs/output.md from the arrays ``a`` of a run of the resolved ``cfg`` on
    ``robot`` (its :class:`~cpgait.robots.spec.RobotSpec`). Physics runs (``force`` recorded) add
    the contact metrics of :func:`cpgait.pipeline.metrics_contact.physics_contact_metrics`: does the
    robot walk the commanded gait (docs/physics-walk.md)?"""
    t = a["t"]
    settled = t >= min((cfg.start_ramp_s or 0.0) + 1.0 / cfg.frequency_hz, t[-1] / 2)
    x = a["body_pose"][:, 0]
    xy = a["body_pose"][:, :2]
    t_s = t[settled]
    dur = float(t_s[-1] - t_s[0]) if len(t_s) > 1 else 0.0
    speed = float((x[settled][-1] - x[settled][0]) / dur) if dur > 0 else float("nan")
    ssm = a["ssm_m"][settled]
    path_len = float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1)))
    best_planned = geometry.best_margin_series(a["feet_world"][settled][..., :2], a["stance"][settled])[0]
    best = {  # the bound of any stability loop: the largest margin a point could have had on each step's support
        "ssm_best_mean_mm": float(np.mean(a["ssm_best_m"][settled]) * 1e3),
        "ssm_best_planned_mean_mm": float(np.mean(best_planned) * 1e3),
    }
    com_based = {}
    if cfg.pcrg != "none":   # how often the loop asks for more sway than its DF range allows
        excess = np.abs(a["df"][settled] - np.asarray(cfg.df_mm) * 1e-3) >= cfg.df_limit_mm * 1e-3 * (1 - 1e-6)
        com_based["df_saturated_fraction"] = float(np.mean(excess.any(axis=1)))
    if "ssm_com_m" in a:  # physics runs: the true-COM margins beside the measured-COP ones
        ssm_com = a["ssm_com_m"][settled]
        com_based.update({"ssm_com_mean_mm": float(np.mean(ssm_com) * 1e3), "ssm_com_min_mm": float(np.min(ssm_com) * 1e3),
                          "ssm_com_negative_fraction": float(np.mean(ssm_com < -NEGATIVE_MARGIN_TOL_M))})
    if "force" in a:   # physics: swing / stance contact against the plan and its statics, body height
        planned_z = robot.stance_height_m + foot_radius_of(robot)
        com_based.update(physics_contact_metrics(a, robot, settled, planned_z))
        attitude = np.degrees(np.abs(a["body_pose"][settled][:, 3:5]))   # the body's roll and pitch extremes
        com_based.update({"roll_abs_max_deg": float(attitude[:, 0].max()), "pitch_abs_max_deg": float(attitude[:, 1].max())})
    return {
        "robot": robot.name,
        "gait": cfg.gait,
        "beta": float(cfg.beta),
        "frequency_hz": cfg.frequency_hz,
        "shape": cfg.shape,
        "backend": cfg.backend,
        "duration_s": float(t[-1] - t[0]),
        "steps": int(len(t)),
        "ssm_mean_mm": float(np.mean(ssm) * 1e3),
        "ssm_min_mm": float(np.min(ssm) * 1e3),
        "ssm_negative_fraction": float(np.mean(ssm < -NEGATIVE_MARGIN_TOL_M)),
        **best,
        **com_based,
        "speed_mps": speed,
        "expected_speed_mps": cfg.planned_speed_mps,
        "distance_m": float(np.linalg.norm(xy[-1] - xy[0])),
        "path_length_m": path_len,
        "heading_drift_rad": float(a["body_pose"][-1, 5] - a["body_pose"][0, 5]),
        "ik_clamped_steps": int(np.count_nonzero(a["clamped"].any(axis=1))),
        "fell": False,
        "config": cfg.to_dict(),
    }
