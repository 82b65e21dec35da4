"""Fig. 5 (section 3.2): FFNN training error over epochs for the ramp, CTRNN and UV references.

Model 1's set-up of section 3.1: K = 18 sigmoid hidden units, sigmoid output scaled to the joint
ranges, standard batch back-propagation (:mod:`cpgait.spatial.training` ``batch``: momentum and an
adaptive rate, MATLAB ``traingdx`` rules) on 1000 evenly spread points, 500 epochs, no early stop
so the curves are comparable; one shape, the rectangle (60 mm stroke, 30 mm height) of the
quadruped's LF leg. The CTRNN reference is the default pacemaker (Beer's 1995 oscillator).
Each reference is trained with ``seeds`` seeds (3; 1 with ``quick``, which also uses 150 epochs on
300 points) and the median curve is reported.

Figures: the LMS error in % (:func:`~cpgait.spatial.training.lms_error_pct`) at the end, and the
first epoch at which each curve gets below ``THRESHOLD_PCT``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io import write_csv
from ..robots import get_robot
from ..spatial.training import TrainConfig, default_pacemaker, ik_joint_targets, train, training_set
from ..spatial.trajectories import FootPath
from .common import claim, md_table, write_summary

NAME = "fig5"
REFERENCES = ("uv", "ctrnn", "ramp")
THRESHOLD_PCT = 5.0


def curves(quick: bool, seeds: int | None = None) -> dict:
    """``{kind: (epochs (E,), median LMS % (E,), per-seed finals)}`` for the three references."""
    robot = get_robot("quadruped")
    jt = ik_joint_targets(robot, FootPath("rectangle", 0.06, 0.03), "LF", beta=0.5)
    epochs, points = (150, 300) if quick else (500, 1000)
    n_seeds = (1 if quick else 3) if seeds is None else int(seeds)
    pacemaker = default_pacemaker()
    out = {}
    for kind in REFERENCES:
        runs = []
        for seed in range(n_seeds):
            cfg = TrainConfig(method="batch", hidden=18, iterations=epochs, n_points=points, target_lms_pct=0.0,
                              record_points=epochs, seed=seed)
            ts = training_set(jt, kind, n_points=points, pacemaker=pacemaker)
            net = train(ts, cfg, input_kind=kind, robot=robot.name, leg="LF")
            curve = net.training["loss_curve"]
            runs.append((np.asarray(curve["iteration"]), np.asarray(curve["lms_pct"])))
        x = runs[0][0]
        y = np.median(np.stack([r[1] for r in runs]), axis=0)
        out[kind] = (x, y, [float(r[1][-1]) for r in runs])
    return out


def _first_below(x, y, level):
    idx = np.flatnonzero(y < level)
    return int(x[idx[0]]) if idx.size else None


def run(out_dir: Path, quick: bool = False, *, seeds: int | None = None) -> dict:
    """Train, write ``fig5.csv`` (epoch, LMS per reference), ``fig5.png`` and the summary."""
    from .. import plots

    out_dir = Path(out_dir)
    res = curves(quick, seeds)
    x = res[REFERENCES[0]][0]
    write_csv(out_dir / "fig5.csv", {"epoch": x, **{f"lms_pct_{k}": res[k][1] for k in REFERENCES}})
    plots.plot_training_curves(out_dir / "fig5.png", {k: (res[k][0], res[k][1]) for k in REFERENCES},
                               title="Fig. 5: FFNN batch training, rectangle path, three temporal references")
    final = {k: float(res[k][1][-1]) for k in REFERENCES}
    mid = {k: float(res[k][1][len(x) // 3]) for k in REFERENCES}
    reach = {k: _first_below(res[k][0], res[k][1], THRESHOLD_PCT) for k in REFERENCES}
    ranking = sorted(REFERENCES, key=lambda k: final[k])
    expected = list(claim(NAME)["ranking"])
    if ranking == expected:
        verdict = "agrees: UV converges fastest, CTRNN next, the ramp slowest"
    elif ranking[0] == expected[0] or ranking[-1] == expected[-1]:
        verdict = f"partly: our order (lowest error first) is {', '.join(ranking)}"
    else:
        verdict = f"disagrees: our order (lowest error first) is {', '.join(ranking)}"
    ours = (f"After {int(x[-1])} epochs the median LMS error is " +
            ", ".join(f"{k} {final[k]:.2f} %" for k in REFERENCES) +
            f"; at epoch {int(x[len(x) // 3])}: " + ", ".join(f"{k} {mid[k]:.2f} %" for k in REFERENCES) + ".")
    table = md_table(["reference", "LMS % at end", f"LMS % at epoch {int(x[len(x) // 3])}",
                      f"first epoch below {THRESHOLD_PCT:g} %", "final LMS % per seed"],
                     [[k, final[k], mid[k], "never" if reach[k] is None else reach[k],
                       ", ".join(f"{v:.2f}" for v in res[k][2])] for k in REFERENCES])
    return write_summary(out_dir, NAME, ours=ours, verdict=verdict, table=table,
                         record={"final_lms_pct": final, "mid_lms_pct": mid, "first_epoch_below_threshold": reach,
                                 "threshold_pct": THRESHOLD_PCT, "ranking": ranking},
                         files=["fig5.csv", "fig5.png"], quick=quick)
