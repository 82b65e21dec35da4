"""``cpgait reproduce table2``: the chapter's Table 2 (section 5.2) in MuJoCo, on the sweep machinery.

The seven conditions, the controllers, the default duration and the published values are data
(``cpgait/data/table2.toml``). Every (condition, controller, repeat) is one trial of a sweep
(:func:`cpgait.experiments.sweep.run_sweep`), so the trials run in parallel (a local process pool,
or Ray), each is stored as it finishes in ``DIR/results.sqlite`` and an interrupted run resumes
when run again on the same folder.

**Repeats.** Flat-ground physics is deterministic, so repeats that agree exactly would say nothing:
repeat ``r`` runs with ``seed = r``, which draws a start perturbation a real run has (each
oscillator's start phase, the body's start position and heading: the table's ``phase_jitter``,
``pose_jitter_mm``, ``yaw_jitter_deg``, :mod:`cpgait.perturb`) and the uneven terrain's
height field. Repeat ``r`` of every controller of a row shares that start, so each controller's
change against no control is paired by repeat, with a Student's t interval
(:func:`cpgait.experiments.tables.paired_change`).

**Targets.** Each controller's gain over no control is held against the chapter's gain in that row
where the chapter gives one, else :data:`DEFAULT_TARGET_PCT`; where the row's bound gain (below) is
lower than that, half the bound's gain. A cell meets its target when the mean gain reaches it and
the interval lies above zero. ``sway`` (cpgait's own reference) is held against the row's largest
target.

**Bound.** ``ssm_best_planned_mean_mm``: the mean over the walk of the largest margin any point
could have on each step's planned support (its largest inscribed circle,
:func:`cpgait.stability.geometry.best_margin`); "share of bound" = our mean SSM / the bound.

Writes ``table2.csv`` (one row per condition and controller: the means and standard deviations over
repeats, the paired gain and its interval, the target and whether it is met, the share of the
bound, speed, falls), ``table2.md`` (ours beside the chapter's), ``table2.png``, and
``summary.md`` / ``summary.json``.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import CpgaitError, check_positive
from ..io import write_csv
from .tables import as_number, paired_change, percent_change

NAME = "table2"
#: A sweep of walks (``cpgait reproduce``'s sweep flags apply).
SWEEP = True
DATA_FILE = "table2.toml"
QUICK_DURATION_S = 8.0
#: Repeats per cell: at its full size, and with ``--quick``.
REPEATS, QUICK_REPEATS = 5, 2
#: The gain over no control [%] a controller must reach in a row where the chapter gives none.
DEFAULT_TARGET_PCT = 10.0
#: The interval of the paired gains.
CI_LEVEL = 0.95
#: The trial metrics the table reads.
METRICS = ("ssm_mean_mm", "ssm_min_mm", "ssm_com_mean_mm", "ssm_com_min_mm", "ssm_best_planned_mean_mm",
           "swing_contact_fraction", "speed_mps", "fell")


def load_spec() -> dict:
    """The Table 2 data file as a dict (``controllers``, ``defaults``, ``condition`` list)."""
    return tomllib.loads(resources.files("cpgait").joinpath("data", DATA_FILE).read_text())


def table2_trials(spec: dict, repeats: int, duration_s: float | None, conditions=None) -> tuple[list, list]:
    """Trial configs and, parallel to them, their ``(condition name, controller, repeat)`` labels."""
    configs, labels = [], []
    for cond in spec["condition"]:
        if conditions is not None and cond["name"] not in conditions:
            continue
        for ctrl in spec["controllers"]:
            for rep in range(repeats):
                cfg = {**spec["defaults"], **cond["walk"], "pcrg": ctrl, "seed": rep}
                if duration_s is not None:
                    cfg["duration_s"] = duration_s
                configs.append(cfg)
                labels.append((cond["name"], ctrl, rep))
    return configs, labels


def trial_configs(quick: bool = False, *, repeats: int | None = None, duration: float | None = None, **_) -> list:
    """The walk configurations the run would sweep (for ``cpgait reproduce`` to check first)."""
    return table2_trials(load_spec(), 1 if repeats is None else repeats,
                         QUICK_DURATION_S if duration is None and quick else duration)[0]


def check_available() -> None:
    """Table 2 runs in MuJoCo: fail before writing anything if it cannot be imported."""
    try:
        from ..backends import mujoco as _backend  # noqa: F401  (the one module that imports mujoco)
    except ImportError as exc:  # pragma: no cover - mujoco is a dependency
        raise CpgaitError(f"reproduce table2 needs the MuJoCo backend: {exc}") from None


def chapter_gain(published: dict, name: str, ctrl: str) -> float | None:
    """The chapter's gain [%] of ``ctrl`` over no control in row ``name`` (None where not printed)."""
    return percent_change(published.get((name, ctrl)), published.get((name, "none")))


def gain_target(published: dict, name: str, ctrl: str, bound_gain: float | None, chapter_ctrls) -> float:
    """The gain [%] cell (``name``, ``ctrl``) must reach (module docstring: Targets)."""
    if ctrl not in chapter_ctrls:   # our own reference: the row's largest target
        return max(gain_target(published, name, k, bound_gain, chapter_ctrls) for k in chapter_ctrls)
    target = chapter_gain(published, name, ctrl)
    target = DEFAULT_TARGET_PCT if target is None else target
    if bound_gain is not None and bound_gain < target:
        target = 0.5 * bound_gain
    return target


def collect(configs: list[dict], labels: list, rows: list[dict]) -> dict:
    """Per (condition, controller): ``{metric: {repeat: value}}`` of the trials that ran."""
    from .sweep import labelled_rows
    out: dict = {}
    for (cond, ctrl, rep), r in labelled_rows(configs, labels, rows):
        cell = out.setdefault((cond, ctrl), {m: {} for m in METRICS})
        for m in METRICS:
            cell[m][rep] = as_number(r["metrics"].get(m))
    return out


def _mean_std(values) -> tuple[float | None, float | None]:
    xs = [v for v in values if v is not None]
    if not xs:
        return None, None
    return float(np.mean(xs)), (float(np.std(xs, ddof=1)) if len(xs) > 1 else None)


def run(out_dir: Path, quick: bool = False, *, repeats: int | None = None, duration: float | None = None,
        workers: int | None = None, backend: str = "local", address: str | None = None,
        progress: bool = True, conditions=None, rosbag: bool = False) -> dict:
    """Run the table (see the module docstring); returns the summary record."""
    from ..plots import plot_table2
    from .common import md_table, write_summary
    from .sweep import sweep_rows

    spec = load_spec()
    repeats = (QUICK_REPEATS if quick else REPEATS) if repeats is None else int(repeats)
    if repeats < 1:
        raise CpgaitError(f"--repeats {repeats}: must be >= 1")
    if duration is None and quick:
        duration = QUICK_DURATION_S
    if duration is not None:
        check_positive("--duration", duration)
    configs, labels = table2_trials(spec, repeats, duration, conditions)
    rows = sweep_rows("table2", configs, out_dir, workers=workers, backend=backend, address=address, progress=progress,
                      rosbag=rosbag)
    cells = collect(configs, labels, rows)

    names = [c["name"] for c in spec["condition"] if conditions is None or c["name"] in conditions]
    ctrls = list(spec["controllers"])
    chapter_ctrls = tuple(spec["chapter_controllers"])
    published = {(c["name"], k): v for c in spec["condition"] for k, v in c.get("published", {}).items()}
    reps = range(repeats)

    columns = ("condition", "controller", "n", "ssm_mean_mm", "ssm_std_mm", "gain_pct", "gain_lo_pct", "gain_hi_pct",
               "target_pct", "target_met", "chapter_ssm_mm", "chapter_gain_pct", "ssm_best_planned_mean_mm",
               "bound_gain_pct", "bound_share", "ssm_min_mm", "ssm_com_mean_mm", "ssm_com_min_mm",
               "swing_contact_fraction", "speed_mps", "fell")
    csv_rows = {k: [] for k in columns}
    md_rows, ours, ours_std, verdicts = [], {}, {}, []
    for name in names:
        base = cells.get((name, "none"))
        base_ssm = [base["ssm_mean_mm"].get(r) for r in reps] if base else []
        base_mean, _ = _mean_std(base_ssm)
        bound_mean, _ = _mean_std(base["ssm_best_planned_mean_mm"].get(r) for r in reps) if base else (None, None)
        bound_gain = percent_change(bound_mean, base_mean)
        for k in ctrls:
            cell = cells.get((name, k))
            if cell is None:
                continue
            ssm = [cell["ssm_mean_mm"].get(r) for r in reps]
            m, sd = _mean_std(ssm)
            ours[(name, k)], ours_std[(name, k)] = m, sd
            mean_of = {metric: _mean_std(cell[metric].get(r) for r in reps)[0] for metric in METRICS}
            bound = mean_of["ssm_best_planned_mean_mm"]
            share = None if m is None or not bound else m / bound
            gain = None if k == "none" or base is None else paired_change(ssm, base_ssm, CI_LEVEL)
            target = None if k == "none" else gain_target(published, name, k, bound_gain, chapter_ctrls)
            met = None if gain is None else bool(gain["mean"] >= target and gain["lo"] > 0.0)
            if met is not None:
                verdicts.append((name, k, met, gain, target))
            pub, pub_gain = published.get((name, k)), (None if k == "none" else chapter_gain(published, name, k))
            n = sum(v is not None for v in ssm)
            values = {"condition": name, "controller": k, "n": n, "ssm_mean_mm": m, "ssm_std_mm": sd,
                      "gain_pct": gain and gain["mean"], "gain_lo_pct": gain and gain["lo"],
                      "gain_hi_pct": gain and gain["hi"], "target_pct": target, "target_met": met,
                      "chapter_ssm_mm": pub, "chapter_gain_pct": pub_gain, "ssm_best_planned_mean_mm": bound,
                      "bound_gain_pct": bound_gain, "bound_share": share, "ssm_min_mm": mean_of["ssm_min_mm"],
                      "ssm_com_mean_mm": mean_of["ssm_com_mean_mm"], "ssm_com_min_mm": mean_of["ssm_com_min_mm"],
                      "swing_contact_fraction": mean_of["swing_contact_fraction"], "speed_mps": mean_of["speed_mps"],
                      "fell": mean_of["fell"] or 0.0}
            for col in columns:
                v = values[col]
                csv_rows[col].append(float("nan") if v is None else float(v) if isinstance(v, bool) else v)
            ci = "" if gain is None else (f"{gain['mean']:+.1f}% [{gain['lo']:+.1f}, {gain['hi']:+.1f}]"
                                          if gain["n"] > 1 else f"{gain['mean']:+.1f}%")
            md_rows.append([name, k, _fmt(pub), _fmt(pub_gain, "%"),
                            "" if m is None else f"{m:.1f} +- {sd:.1f}" if sd is not None else f"{m:.1f}",
                            ci, _fmt(target, "%"), "" if met is None else ("yes" if met else "**no**"),
                            _fmt(bound), "" if share is None else f"{100 * share:.0f}%",
                            _fmt(mean_of["ssm_com_mean_mm"]), _fmt(mean_of["ssm_com_min_mm"]),
                            _fmt(mean_of["speed_mps"], "", 4), f"{mean_of['fell'] or 0.0:.0%}"])
    text_cols = ("condition", "controller")
    write_csv(out_dir / "table2.csv", {k: np.asarray(v, dtype=object if k in text_cols else float)
                                       for k, v in csv_rows.items()})
    header = ["condition", "PCRG", "chapter SSM [mm]", "chapter vs none", "our SSM [mm] (mean +- std)",
              f"ours vs none [{CI_LEVEL:.0%} CI]", "target", "met", "bound [mm]", "share of bound",
              "COM SSM [mm]", "COM min SSM [mm]", "speed [m/s]", "fell"]
    table = md_table(header, md_rows)
    dur = duration or spec["defaults"]["duration_s"]
    (out_dir / "table2.md").write_text(
        "# Table 2: measured SSM for hexapod and quadruped\n\n"
        f"{repeats} repeat(s) per cell, {dur:g} s each, MuJoCo; each repeat starts from its own seeded "
        "perturbation (oscillator phases, body position and heading; the uneven terrain's height field), "
        "shared by the controllers of a row, so the gains are paired by repeat. SSM from the measured centre "
        "of pressure over the loaded feet (as the chapter measured it), averaged after the first gait cycle; "
        "COM SSM: the true centre of mass over the same feet. Empty chapter cells were lost in the extraction or "
        "not measured (n/a). Target: the chapter's gain where it gives one, else "
        f"+{DEFAULT_TARGET_PCT:g}%, or half the bound's gain where that is lower; met = mean gain at the target "
        "and the interval above 0. Bound: the mean of the largest margin any point could have had on each "
        "step's planned support (its largest inscribed circle); share of bound = our SSM / bound. "
        "sway is cpgait's own reference (the optimal planned sway), not the chapter's.\n\n" + table + "\n")
    plot_table2(out_dir / "table2.png", names, ctrls, ours, ours_std, published,
                title=f"Table 2 reproduced ({repeats} repeat(s), {dur:g} s)")
    gains = [g["mean"] for _n, k, _m, g, _t in verdicts if k in chapter_ctrls]
    missed = [(n_, k) for n_, k, met, _g, _t in verdicts if k in chapter_ctrls and not met]
    any_fell = any((cells[key]["fell"].get(r) or 0.0) > 0 for key in cells for r in reps)
    all_raise = all(g > 0 for g in gains) and bool(gains)
    lo = min(gains) if gains else float("nan")
    hi = max(gains) if gains else float("nan")
    if not missed and not any_fell:
        verdict = f"agrees: every chapter loop meets its target in every row ({lo:+.0f} % to {hi:+.0f} %)"
    elif all_raise and not any_fell:
        verdict = (f"partly: every loop raises the mean SSM over no control ({lo:+.0f} % to {hi:+.0f} %), "
                   f"{len(missed)} of {len(gains)} cells below their target")
    else:
        verdict = (f"disagrees: the loops change the mean SSM by {lo:+.0f} % to {hi:+.0f} %, "
                   f"{len(missed)} of {len(gains)} cells below their target")
    if any_fell:
        verdict += "; a run fell"
    ours_text = (f"{len(rows)} MuJoCo trials ({len(names)} conditions x {len(ctrls)} controllers x {repeats} "
                 f"repeats). Change of the mean SSM over no control (chapter loops): {lo:+.1f} % to {hi:+.1f} %; "
                 f"{len(gains) - len(missed)} of {len(gains)} cells meet their target.")
    return write_summary(out_dir, NAME, ours=ours_text, verdict=verdict, table=table,
                         record={"all_loops_raise_ssm": bool(all_raise), "any_fell": bool(any_fell),
                                 "gain_pct_min": lo, "gain_pct_max": hi, "trials": len(rows),
                                 "targets_met": len(gains) - len(missed), "targets": len(gains),
                                 "missed": [list(x) for x in missed]},
                         files=["table2.csv", "table2.md", "table2.png", "results.sqlite"], quick=quick)


def _fmt(v, unit: str = "", digits: int = 1) -> str:
    if v is None:
        return ""
    return f"{v:+.{digits}f}{unit}" if unit == "%" else f"{v:.{digits}f}{unit}"
