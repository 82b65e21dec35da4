"""What a search of ``cpgait optimize`` writes about its evaluations, CMA-ES's and NSGA-II's
(:mod:`cpgait.experiments.pareto`) alike: the columns of ``history.csv``, a candidate's configuration
as a ``cpgait walk --config`` TOML, the starting configuration's row; and the outputs of a search of
one objective (:func:`write_summary`). ``space`` is the search's
:class:`~cpgait.experiments.search_space.Space`, not imported: search_space imports the Pareto module,
which imports this one."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..pipeline.config import from_dict


def history_columns(space, history: list[dict]) -> dict:
    """The columns of ``history.csv`` for the rows ``history``: ``evaluation``, ``generation``, each
    searched coordinate, the objective (or each objective of a Pareto search, by its metric's name),
    ``constraint:<metric>``, ``feasible``, ``status``; text columns as object arrays."""
    cols: dict = {"evaluation": [], "generation": []}
    for dm in space.dims:
        cols[dm.label] = []
    cols.update({**{g: [] for g in space.goal_names}, **{f"constraint:{m}": [] for m, _o, _v in space.constraints},
                 "feasible": [], "status": []})
    for h in history:
        cols["evaluation"].append(h["evaluation"])
        cols["generation"].append(h["generation"])
        for dm in space.dims:
            v = h["values"][dm.name]
            cols[dm.label].append(v if dm.index is None else v[dm.index])
        goals = h["objectives"] if space.multi else [h["objective"]]
        for g, v in zip(space.goal_names, goals or [None] * len(space.goal_names)):
            cols[g].append(math.nan if v is None else v)
        for m, _o, _v in space.constraints:
            v = h["constraints"].get(m)
            cols[f"constraint:{m}"].append(math.nan if v is None else v)
        cols["feasible"].append(float(h["feasible"]))
        cols["status"].append(h["status"])
    text = {dm.label for dm in space.dims if dm.kind == "choice"} | {"status"}
    return {k: np.asarray(v, dtype=object if k in text else float) for k, v in cols.items()}


def write_config(path: Path, space, values: dict, header: str) -> None:
    """A candidate's resolved configuration (its first case) as a ``cpgait walk --config`` TOML."""
    from ..io import sections_to_toml
    from ..pipeline.config import resolve
    cfg = resolve(from_dict(space.configs(values)[0]))
    path.write_text(sections_to_toml(cfg.to_dict(), header))


def start_row(space, history: list[dict]) -> dict | None:
    """The evaluation of the starting configuration (the first candidate), or the first."""
    start = space.start()
    return next((h for h in history if np.allclose(h["x"], start)), history[0] if history else None)


def best_feasible(history: list[dict]) -> dict | None:
    """The feasible row of least loss, or None."""
    feas = [h for h in history if h["feasible"]]
    return min(feas, key=lambda h: h["loss"]) if feas else None


def write_summary(space, out: Path, history: list[dict], wall_s: float) -> dict:
    """The outputs of a search of one objective: ``best.toml`` (the best feasible candidate's resolved
    configuration), ``convergence.png``, ``summary.md`` and ``summary.json``; returns the summary
    record."""
    from ..io import write_json
    from ..plots import plot_convergence

    best = best_feasible(history)
    gens = sorted({h["generation"] for h in history})
    best_so_far, pop_mean, running = [], [], None
    for g in gens:
        objs = [h["objective"] for h in history if h["generation"] == g and h["feasible"]]
        if objs:
            top = max(objs) if space.sense > 0 else min(objs)
            running = top if running is None else (max(running, top) if space.sense > 0 else min(running, top))
        best_so_far.append(math.nan if running is None else running)
        pop_mean.append(float(np.mean(objs)) if objs else math.nan)
    name = " + ".join(f"{w:g} {m}" if w != 1.0 else m for m, w in space.objective)
    plot_convergence(out / "convergence.png", gens, best_so_far, pop_mean,
                     f"{'maximize' if space.sense > 0 else 'minimize'} {name}")
    first = start_row(space, history)
    record = {"evaluations": len(history), "generations": len(gens), "wall_s": wall_s,
              "objective": name, "sense": "maximize" if space.sense > 0 else "minimize",
              "feasible": sum(h["feasible"] for h in history),
              "best": None if best is None else {k: best[k] for k in ("evaluation", "generation", "values",
                                                                      "objective", "constraints")},
              "start": None if first is None else {k: first[k] for k in ("values", "objective", "constraints",
                                                                         "feasible")}}
    lines = [f"# cpgait optimize: {space.source or 'search'}", "",
             f"{len(history)} evaluations ({len(space.cases)} case(s) each) in {len(gens)} generations, "
             f"{record['feasible']} feasible; objective: {record['sense']} {name} ({space.aggregate} over cases).", ""]
    if best is not None:
        write_config(out / "best.toml", space, best["values"],
                     f"cpgait optimize: the best of {len(history)} evaluations of {space.source or 'a search'}\n"
                     f"objective ({record['sense']} {name}) = {best['objective']:.6g}\n"
                     f"cpgait walk --config best.toml --out DIR runs it")
        lines += ["| | " + " | ".join(dm.label for dm in space.dims) + " | objective | " +
                  " | ".join(f"{m} {o} {v:g}" for m, o, v in space.constraints) + " |",
                  "|---" * (len(space.dims) + 2 + len(space.constraints)) + "|"]
        for label, h in (("start", first), ("best", best)):
            if h is None:
                continue
            vals = [h["values"][dm.name] if dm.index is None else h["values"][dm.name][dm.index] for dm in space.dims]
            lines.append(f"| {label} | " + " | ".join(f"{v:.4g}" if isinstance(v, float) else str(v) for v in vals) +
                         f" | {'-' if h['objective'] is None else format(h['objective'], '.4g')} | " +
                         " | ".join("-" if h["constraints"].get(m) is None else f"{h['constraints'][m]:.4g}"
                                    for m, _o, _v in space.constraints) + " |")
        lines += ["", "`best.toml` is the best configuration: `cpgait walk --config best.toml --out DIR` runs it."]
    else:
        lines += ["No feasible candidate was found: no best.toml."]
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    write_json(out / "summary.json", record)
    return record
