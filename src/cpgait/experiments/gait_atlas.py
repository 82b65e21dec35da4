"""``cpgait reproduce gaits``: the gait atlas, every registry gait on every robot in MuJoCo, with
the sensory feedback off, each kind on, and all on (issue 25).

Each cell is a gait (at its default beta; the frequency, stroke and step height the robot's own
defaults, :mod:`cpgait.robots.similarity`, the dynamic gaits at
:data:`cpgait.gaits.DYNAMIC_FREQUENCY_HZ` on the built-ins) x a robot (the built-in quadruped and
hexapod, and any robot files given with ``--robots``) x a feedback setting (:data:`FEEDBACK`: off,
each kind on, all on, the defaults),
walked :data:`DURATION_S` s on flat ground, :data:`REPEATS` seeded repeats (repeat ``r`` runs with
``seed = r`` and the start perturbations of Table 2, so repeats differ). Every walk is a trial of a
sweep (:func:`cpgait.experiments.sweep.run_sweep`: a process pool or Ray, resumable).

Per cell, over the repeats, after the first gait cycle: how many fell, and the means of speed over
planned, swing contact, roll and pitch extremes and cost of transport. A cell is **executed** when
no repeat fell and the means meet the trot targets of issue 25: swing contact <= 5 %, roll and pitch
within 5 deg, speed within 15 % of stroke x frequency / beta; **walked** when none fell but a
target misses; **fell** otherwise.

Writes ``atlas.csv``, ``atlas.md`` (one table per robot), ``atlas.png`` (one panel per robot: gaits
by feedback, coloured by executed / walked / fell) and ``summary.md`` / ``summary.json``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import CpgaitError, check_positive
from ..io import write_csv

NAME = "gaits"
#: A sweep of walks (``cpgait reproduce``'s sweep flags apply).
SWEEP = True
DURATION_S, QUICK_DURATION_S = 20.0, 4.0
REPEATS, QUICK_REPEATS = 3, 1
#: The feedback settings of the columns: name -> walk fields. ``PLACEMENT``: the robot's own foot
#: placement gain, its capture point's time (:func:`cpgait.temporal.feedback.capture_time_s`).
#: ``defaults``: none given, what a walk gets (for a gait with 2 feet or fewer down the load
#: feedback and the placement on at the robot's own values, else off).
PLACEMENT = "capture"
FEEDBACK = {"off": {"load_feedback": 0.0, "placement_gain_s": 0.0},
            "load": {"load_feedback": 2.0, "placement_gain_s": 0.0},
            "attitude": {"attitude_reflex": 0.5, "load_feedback": 0.0, "placement_gain_s": 0.0},
            "placement": {"load_feedback": 0.0, "placement_gain_s": PLACEMENT},
            "all": {"load_feedback": 2.0, "attitude_reflex": 0.5, "placement_gain_s": PLACEMENT},
            "defaults": {}}
#: Start perturbations of every repeat (as Table 2's: the start phases, position and heading).
PERTURBATION = {"phase_jitter": 0.02, "pose_jitter_mm": 2.0, "yaw_jitter_deg": 1.0}
#: Issue 25's trot targets, the colour of an executed cell.
TARGETS = {"swing_contact_max": 0.05, "attitude_max_deg": 5.0, "speed_error_max": 0.15}
METRICS = ("fell", "speed_mps", "expected_speed_mps", "swing_contact_fraction", "roll_abs_max_deg",
           "pitch_abs_max_deg", "cost_of_transport")


def atlas_trials(robots, repeats: int, duration_s: float) -> tuple[list[dict], list[tuple]]:
    """The trials (walk-config dicts) and their labels ``(robot, gait, feedback, repeat)``."""
    from ..gaits import gait_names, get_gait
    from ..robots import get_robot
    from ..temporal.feedback import capture_time_s
    configs, labels = [], []
    for name in robots:
        robot = get_robot(name)
        capture = round(capture_time_s(robot.stance_height_m), 4)
        for gait in gait_names():
            spec = get_gait(gait)
            if not spec.allows(robot.n_legs):
                continue
            for fb, fields in FEEDBACK.items():
                fields = {k: capture if v == PLACEMENT else v for k, v in fields.items()}
                for r in range(repeats):
                    configs.append({"robot": str(name), "gait": gait, "backend": "mujoco", "duration_s": duration_s,
                                    "seed": r, **PERTURBATION, **fields})
                    labels.append((str(name), gait, fb, r))
    return configs, labels


def trial_configs(quick: bool = False, *, repeats: int | None = None, duration: float | None = None, robots=None,
                  **_) -> list:
    """The walk configurations the run would sweep (for ``cpgait reproduce`` to check first)."""
    repeats = (QUICK_REPEATS if quick else REPEATS) if repeats is None else int(repeats)
    duration = (QUICK_DURATION_S if quick else DURATION_S) if duration is None else duration
    return atlas_trials(list(robots) if robots else ["quadruped", "hexapod"], repeats, duration)[0]


def verdict(cell: dict) -> str:
    """``executed`` | ``walked`` | ``fell`` of a cell's means (module docstring)."""
    if cell["fell"] > 0:
        return "fell"
    t = TARGETS
    ok = (cell["swing_contact_fraction"] <= t["swing_contact_max"]
          and max(cell["roll_abs_max_deg"], cell["pitch_abs_max_deg"]) <= t["attitude_max_deg"]
          and abs(cell["speed_ratio"] - 1.0) <= t["speed_error_max"])
    return "executed" if ok else "walked"


def run(out_dir: Path, quick: bool = False, *, repeats: int | None = None, duration: float | None = None,
        workers: int | None = None, backend: str = "local", address: str | None = None, progress: bool = True,
        robots=None, rosbag: bool = False) -> dict:
    """Run the atlas (module docstring); returns the summary record."""
    from ..plots import plot_gait_atlas
    from .common import md_table, write_summary
    from .sweep import labelled_rows, sweep_rows

    repeats = (QUICK_REPEATS if quick else REPEATS) if repeats is None else int(repeats)
    if repeats < 1:
        raise CpgaitError(f"--repeats {repeats}: must be >= 1")
    duration = (QUICK_DURATION_S if quick else DURATION_S) if duration is None else check_positive("--duration", duration)
    robots = list(robots) if robots else ["quadruped", "hexapod"]
    configs, labels = atlas_trials(robots, repeats, duration)
    rows = sweep_rows(NAME, configs, out_dir, workers=workers, backend=backend, address=address, progress=progress,
                      rosbag=rosbag)
    cells: dict = {}
    for (robot, gait, fb, _r), row in labelled_rows(configs, labels, rows):   # the crawl's `defaults` is its `off`
        cells.setdefault((robot, gait, fb), []).append(row["metrics"])
    table, csv_rows = {}, {k: [] for k in ("robot", "gait", "feedback", "n", "fell", "speed_ratio",
                                            "swing_contact_fraction", "roll_abs_max_deg", "pitch_abs_max_deg",
                                            "cost_of_transport", "verdict")}
    for (robot, gait, fb), ms in cells.items():
        cell = {"n": len(ms), "fell": int(sum(bool(m["fell"]) for m in ms))}
        for k in ("swing_contact_fraction", "roll_abs_max_deg", "pitch_abs_max_deg", "cost_of_transport"):
            vals = [m.get(k) for m in ms if m.get(k) is not None and np.isfinite(m.get(k))]
            cell[k] = float(np.mean(vals)) if vals else float("nan")
        ratios = [m["speed_mps"] / m["expected_speed_mps"] for m in ms if m.get("expected_speed_mps")]
        cell["speed_ratio"] = float(np.mean(ratios)) if ratios else float("nan")
        cell["verdict"] = verdict(cell)
        table[(robot, gait, fb)] = cell
        for k, v in (("robot", robot), ("gait", gait), ("feedback", fb), *cell.items()):
            csv_rows[k].append(v)
    out_dir = Path(out_dir)
    write_csv(out_dir / "atlas.csv", csv_rows)
    md = []
    for robot in robots:
        rows_md = [[g, fb, c["n"], c["fell"], f"{c['speed_ratio']:.2f}", f"{100 * c['swing_contact_fraction']:.1f}",
                    f"{c['roll_abs_max_deg']:.1f} / {c['pitch_abs_max_deg']:.1f}", f"{c['cost_of_transport']:.2f}",
                    c["verdict"]] for (r, g, fb), c in table.items() if r == str(robot)]
        md += [f"## {Path(str(robot)).stem}", "", md_table(["gait", "feedback", "repeats", "fell", "speed / planned", "swing contact %",
                                            "roll / pitch max deg", "cost of transport", "cell"], rows_md), ""]
    (out_dir / "atlas.md").write_text("\n".join(md), encoding="utf-8")
    plot_gait_atlas(out_dir / "atlas.png", table, [str(r) for r in robots], list(FEEDBACK))
    executed = sorted({(r, g) for (r, g, fb), c in table.items() if c["verdict"] == "executed"})
    ours = (f"{len(table)} cells ({len(robots)} robots, {repeats} repeats of {duration:g} s each); executed: "
            + (", ".join(f"{g} on {Path(r).stem}" for r, g in executed) if executed else "none"))
    return write_summary(out_dir, NAME, ours=ours, verdict="partly: the statically stable gaits and the fast trot "
                         "are executed; the cells that fall or miss are in atlas.md", table="\n".join(md),
                         record={"cells": len(table), "executed": [list(e) for e in executed]},
                         files=["atlas.csv", "atlas.md", "atlas.png", "results.sqlite"], quick=quick)

