"""``cpgait reproduce table2``: the chapter's Table 2 (section 5.2) in MuJoCo, on the sweep machinery.

The seven conditions, the controllers, the default duration and the published values are data
(``cpgait/data/table2.toml``). Every (condition, controller, repeat) is one trial of a sweep
(:func:`cpgait.experiments.sweep.run_sweep`), so the trials run in parallel (a local process pool,
or Ray), each is stored as it finishes in ``DIR/results.sqlite`` and an interrupted run resumes
when run again on the same folder. Repeats differ by seed (the uneven terrain's height field too).

Writes ``table2.csv`` (condition, controller, ssm_mean_mm, ssm_std_mm over repeats, ssm_min_mm,
ssm_com_mean_mm, ssm_best_planned_mean_mm (the bound: the margin of the best point of each step's
planned support, :func:`cpgait.stability.geometry.best_margin`), speed_mps, fell, n), ``table2.md`` (ours
beside the chapter's, each loop's change over no control in %, and the bound's), ``table2.png``,
and ``summary.md`` / ``summary.json``.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import CpgaitError, check_positive
from ..io import write_csv
from .tables import percent_change

NAME = "table2"
DATA_FILE = "table2.toml"
QUICK_DURATION_S = 8.0


def load_spec() -> dict:
    """The Table 2 data file as a dict (``controllers``, ``defaults``, ``condition`` list)."""
    return tomllib.loads(resources.files("cpgait").joinpath("data", DATA_FILE).read_text())


def table2_trials(spec: dict, repeats: int, duration_s: float | None, conditions=None) -> tuple[list, list]:
    """Trial configs and, parallel to them, their ``(condition name, controller)`` labels."""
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
                labels.append((cond["name"], ctrl))
    return configs, labels


def check_available() -> None:
    """Table 2 runs in MuJoCo: fail before writing anything if it cannot be imported."""
    try:
        from ..backends import mujoco as _backend  # noqa: F401  (the one module that imports mujoco)
    except ImportError as exc:  # pragma: no cover - mujoco is a dependency
        raise CpgaitError(f"reproduce table2 needs the MuJoCo backend: {exc}") from None


def summarise(rows: list[dict], labels: list) -> dict:
    """Per (condition, controller): mean and std over repeats of the margins, speed, falls."""
    from .tables import group_table

    tagged = []
    for r in rows:
        cond, ctrl = labels[r["index"]]
        tagged.append({**r, "config": {**r["config"], "condition": cond, "controller": ctrl}})
    groups = group_table(tagged, ["condition", "controller"],
                         ["ssm_mean_mm", "ssm_min_mm", "ssm_com_mean_mm", "ssm_best_planned_mean_mm", "speed_mps", "fell"])
    return {(g["key"]["condition"], g["key"]["controller"]): g for g in groups}


def run(out_dir: Path, quick: bool = False, *, repeats: int | None = None, duration: float | None = None,
        workers: int | None = None, backend: str = "local", address: str | None = None,
        progress: bool = True, conditions=None) -> dict:
    """Run the table (see the module docstring); returns the summary record."""
    from ..plots import plot_table2
    from .common import md_table, write_summary
    from .sweep import run_sweep

    spec = load_spec()
    repeats = (1 if quick else 2) if repeats is None else int(repeats)
    if repeats < 1:
        raise CpgaitError(f"--repeats = {repeats} must be >= 1")
    if duration is None and quick:
        duration = QUICK_DURATION_S
    if duration is not None:
        check_positive("--duration", duration)
    configs, labels = table2_trials(spec, repeats, duration, conditions)
    store = run_sweep(configs, out_dir, workers=workers, backend=backend, address=address, progress=progress,
                      definition={"table2": configs})
    try:
        rows = store.rows()
    finally:
        store.close()
    stats = summarise(rows, labels)

    names = [c["name"] for c in spec["condition"] if conditions is None or c["name"] in conditions]
    ctrls = list(spec["controllers"])
    published = {(c["name"], k): v for c in spec["condition"] for k, v in c.get("published", {}).items()}

    def mean(key, metric):
        g = stats.get(key)
        return None if g is None else g["stats"][metric]["mean"]

    def std(key, metric):
        g = stats.get(key)
        return None if g is None else g["stats"][metric]["std"]

    csv_rows = {k: [] for k in ("condition", "controller", "ssm_mean_mm", "ssm_std_mm", "ssm_min_mm",
                                "ssm_com_mean_mm", "ssm_best_planned_mean_mm", "speed_mps", "fell", "n")}
    md_rows, ours, ours_std = [], {}, {}
    gains = []
    all_raise, any_fell = True, False
    for name in names:
        base = mean((name, "none"), "ssm_mean_mm")
        for k in ctrls:
            key = (name, k)
            m = mean(key, "ssm_mean_mm")
            if m is None:
                continue
            ours[key], ours_std[key] = m, std(key, "ssm_mean_mm")
            fell = mean(key, "fell") or 0.0
            any_fell |= fell > 0
            change = None if k == "none" else percent_change(m, base)
            if change is not None:
                gains.append(change)
                all_raise &= change > 0
            bound = mean(key, "ssm_best_planned_mean_mm")
            pub = published.get(key)
            pub_base = published.get((name, "none"))
            pub_change = None if k == "none" else percent_change(pub, pub_base)
            for col, v in (("condition", name), ("controller", k), ("ssm_mean_mm", m),
                           ("ssm_std_mm", ours_std[key] if ours_std[key] is not None else float("nan")),
                           ("ssm_min_mm", mean(key, "ssm_min_mm")), ("ssm_com_mean_mm", mean(key, "ssm_com_mean_mm")),
                           ("ssm_best_planned_mean_mm", bound),
                           ("speed_mps", mean(key, "speed_mps")), ("fell", fell), ("n", stats[key]["n"])):
                csv_rows[col].append(v)
            md_rows.append([name, k, _fmt(pub), _fmt(pub_change, "%"), _fmt(m), _fmt(ours_std[key]),
                            _fmt(change, "%"), _fmt(bound),
                            _fmt(percent_change(bound, base), "%"),
                            _fmt(mean(key, "ssm_min_mm")), _fmt(mean(key, "speed_mps"), "", 4),
                            f"{fell:.0%}"])
    write_csv(out_dir / "table2.csv", {k: np.asarray(v, dtype=object if k in ("condition", "controller") else float)
                                       for k, v in csv_rows.items()})
    header = ["condition", "PCRG", "chapter SSM [mm]", "chapter vs none", "our SSM [mm]", "std", "ours vs none",
              "bound [mm]", "bound vs none", "our min SSM [mm]", "speed [m/s]", "fell"]
    table = md_table(header, md_rows)
    (out_dir / "table2.md").write_text(
        "# Table 2: measured SSM for hexapod and quadruped\n\n"
        f"{repeats} repeat(s) per cell, {duration or spec['defaults']['duration_s']:g} s each, MuJoCo. "
        "SSM from the measured centre of pressure (as the chapter measured it), averaged after the first "
        "gait cycle. Empty chapter cells were lost in the extraction or not measured (n/a). Bound: the mean of "
        "the largest margin any point could have had on each step's planned support (its largest inscribed "
        "circle), what a loop that put the COP at the best point at every instant would read; 'bound vs none' "
        "is the most any controller could gain on that support.\n\n" + table + "\n")
    plot_table2(out_dir / "table2.png", names, ctrls, ours, ours_std, published,
                title=f"Table 2 reproduced ({repeats} repeat(s), {duration or spec['defaults']['duration_s']:g} s)")
    lo = min(gains) if gains else float("nan")
    hi = max(gains) if gains else float("nan")
    verdict = ("agrees" if all_raise and not any_fell else "partly" if not any_fell else "disagrees") + (
        f": every loop raises the mean SSM over no control ({lo:+.0f} % to {hi:+.0f} %)" if all_raise else
        f": the loops change the mean SSM by {lo:+.0f} % to {hi:+.0f} % over no control (not all raise it)")
    if any_fell:
        verdict += "; a controller made the robot fall"
    ours_text = (f"{len(rows)} MuJoCo trials ({len(names)} conditions x {len(ctrls)} controllers x {repeats} "
                 f"repeats). Change of the mean SSM over no control: {lo:+.1f} % to {hi:+.1f} %.")
    return write_summary(out_dir, NAME, ours=ours_text, verdict=verdict, table=table,
                         record={"all_loops_raise_ssm": bool(all_raise), "any_fell": bool(any_fell),
                                 "gain_pct_min": lo, "gain_pct_max": hi, "trials": len(rows)},
                         files=["table2.csv", "table2.md", "table2.png", "results.sqlite"], quick=quick)


def _fmt(v, unit: str = "", digits: int = 1) -> str:
    if v is None:
        return ""
    return f"{v:+.{digits}f}{unit}" if unit == "%" else f"{v:.{digits}f}{unit}"
