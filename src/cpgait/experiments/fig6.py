"""Fig. 6 (section 3.2): shape modulation with the ``mode`` input, and the overfitting effect.

A UV-input network with a ``mode`` input is trained on two shapes of the quadruped's LF leg
(60 mm stroke, 30 mm height): the rectangle at ``mode = 1`` and the triangle at ``mode = 3``.
Between them (``1 < mode < 3``) a *soft transition* is expected: the path at ``mode`` should
lie near the blend of the two trained paths, ``(1 - s) P_rect + s P_tri`` with
``s = (mode - 1) / 2`` (pointwise in phase).

Two networks, same data (``n_points`` evenly spread per shape, 500; 200 with ``quick``):

* ``fit``: the chapter's set-up, K = 18, batch back-propagation, 500 epochs or LMS < 2 %;
* ``low error``: K = 40, full-batch Adam for 3000 steps (1000 with ``quick``), no early stop,
  which reaches a lower training error.

**Modulation error** at a mode: RMS distance [mm] of the network's path (FK) from the blend,
divided by the RMS distance between the two trained target paths (0 = a perfect blend, 1 = as
far off as the two shapes are from each other); reported per mode and as the mean over the
intermediate modes 1.25 ... 2.75.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io import write_csv
from ..robots import get_robot
from ..spatial.neural import FFNNSpatial
from ..spatial.training import TrainConfig, ik_joint_targets, train, training_set
from ..spatial.trajectories import FootPath, foot_targets_body
from .common import md_table, write_summary

NAME = "fig6"
SHAPES = ("rectangle", "triangle")
MODE_VALUES = (1.0, 3.0)
MODES = np.round(np.arange(1.0, 3.0001, 0.25), 2)
SAMPLES = 400


def _configs(quick: bool) -> dict:
    points = 200 if quick else 500
    return {"fit": TrainConfig(method="batch", hidden=18, iterations=300 if quick else 500, n_points=points,
                               target_lms_pct=2.0, seed=0),
            "low error": TrainConfig(method="adam", hidden=40, iterations=1000 if quick else 3000, n_points=points,
                                     learning_rate=0.01, target_lms_pct=0.0, seed=0)}


def run(out_dir: Path, quick: bool = False) -> dict:
    """Train both networks, write ``fig6.csv`` (per mode), ``fig6_paths.csv``, ``fig6.png`` and the summary."""
    from .. import plots

    out_dir = Path(out_dir)
    robot = get_robot("quadruped")
    paths = [FootPath(s, 0.06, 0.03) for s in SHAPES]
    targets = [ik_joint_targets(robot, p, "LF", beta=0.5) for p in paths]
    c = np.arange(SAMPLES) / SAMPLES
    cph = np.broadcast_to(c[:, None], (SAMPLES, robot.n_legs))
    t_paths = [1e3 * foot_targets_body(p, cph, robot.neutral_feet_body(), beta=0.5)[:, 0][:, [0, 2]] for p in paths]
    scale = float(np.sqrt(((t_paths[1] - t_paths[0]) ** 2).sum(axis=1).mean()))
    per_mode = {"mode": MODES}
    panels, nets, path_cols = {}, {}, {"phase": c}
    for label, cfg in _configs(quick).items():
        ts = training_set(targets, "uv", n_points=cfg.points, mode_values=list(MODE_VALUES))
        net = train(ts, cfg, input_kind="uv", robot=robot.name, leg="LF",
                    extra_record={"shapes": list(SHAPES), "mode_values": list(MODE_VALUES), "experiment": "fig6"})
        nets[label] = net
        errs, shown = [], {}
        for m in MODES:
            stage = FFNNSpatial(robot, net, "uv", mode=float(m))
            p = 1e3 * (robot.neutral_feet_body()[0] + stage.path_offset_body(c))[:, [0, 2]]
            s = (m - MODE_VALUES[0]) / (MODE_VALUES[1] - MODE_VALUES[0])
            blend = (1 - s) * t_paths[0] + s * t_paths[1]
            errs.append(float(np.sqrt(((p - blend) ** 2).sum(axis=1).mean())) / scale)
            if m in (1.0, 1.5, 2.0, 2.5, 3.0):
                shown[float(m)] = p
                key = label.replace(" ", "_")
                path_cols[f"{key}_mode{m:g}_x_mm"] = p[:, 0]
                path_cols[f"{key}_mode{m:g}_z_mm"] = p[:, 1]
        per_mode[f"modulation_error_{label.replace(' ', '_')}"] = np.array(errs)
        panels[f"{label}: K={cfg.hidden}, {cfg.method}, training LMS {net.training['lms_pct']:.2f} %"] = shown
    write_csv(out_dir / "fig6.csv", per_mode)
    write_csv(out_dir / "fig6_paths.csv", path_cols)
    plots.plot_shape_modulation(out_dir / "fig6.png", panels, dict(zip(SHAPES, t_paths)),
                                title="Fig. 6: mode 1 (rectangle) -> 3 (triangle); dashed: the trained shapes")
    inner = (MODES > MODE_VALUES[0]) & (MODES < MODE_VALUES[1])
    summary = {}
    for label, net in nets.items():
        e = per_mode[f"modulation_error_{label.replace(' ', '_')}"]
        summary[label] = {"hidden": net.n_hidden, "method": net.training["method"],
                          "training_lms_pct": float(net.training["lms_pct"]),
                          "modulation_error_mean": float(e[inner].mean()), "modulation_error_max": float(e[inner].max())}
    fit, low = summary["fit"], summary["low error"]
    lower_train = low["training_lms_pct"] < fit["training_lms_pct"]
    worse_mod = low["modulation_error_mean"] > fit["modulation_error_mean"]
    if lower_train and worse_mod:
        verdict = (f"agrees: the lower-error network ({low['training_lms_pct']:.2f} % vs {fit['training_lms_pct']:.2f} %) "
                   f"modulates worse (mean modulation error {low['modulation_error_mean']:.2f} vs "
                   f"{fit['modulation_error_mean']:.2f})")
    elif lower_train:
        verdict = "disagrees: the lower-error network modulates as well or better"
    else:
        verdict = "inconclusive: the second network did not reach a lower training error"
    ours = ("Trained on the rectangle (mode 1) and the triangle (mode 3) only; intermediate modes are compared with "
            "the pointwise blend of the two shapes. Modulation error per mode is in fig6.csv.")
    table = md_table(["network", "K", "method", "training LMS %", "mean modulation error (1 < mode < 3)",
                      "max modulation error"],
                     [[k, v["hidden"], v["method"], v["training_lms_pct"], v["modulation_error_mean"],
                       v["modulation_error_max"]] for k, v in summary.items()])
    return write_summary(out_dir, NAME, ours=ours, verdict=verdict, table=table,
                         record={"networks": summary, "path_scale_mm": scale},
                         files=["fig6.csv", "fig6_paths.csv", "fig6.png"], quick=quick)
