"""Pareto searches of ``cpgait optimize``: NSGA-II (pymoo) over two or more objectives.

A search file whose ``[objective]`` holds lists of metric names::

    [objective]
    maximize = ["speed_mps"]
    minimize = ["cost_of_transport"]

is searched by NSGA-II (Deb et al. 2002, pymoo's implementation) on the same scaled coordinates,
``[[constraint]]`` tables, ``[[case]]`` aggregation, process pool, results store and resumable state
as a CMA-ES search (:mod:`cpgait.experiments.optimize`): :class:`Nsga2Search` is its ask and tell.
A constraint enters as the candidate's summed violation (pymoo's constraint domination: a feasible
candidate beats an infeasible one, two infeasible ones by their violation); a failed walk is
infeasible by :data:`FAILED_VIOLATION`. The first generation is the starting configuration and
``popsize - 1`` uniform points of the seeded generator; the objectives are minimised by pymoo, so a
maximised one enters negated (:func:`minimised`).

The front (:func:`front`) is the feasible candidates that no other feasible candidate dominates
(better or equal in every objective and better in one), one per distinct configuration, as
Optuna's ``study.best_trials``. Outputs (:func:`write_front`): ``pareto.csv``, ``pareto.png``,
``pareto/eval_NNNN.toml`` (each front point's resolved configuration, as ``cpgait walk --config``
runs it), ``summary.md`` and ``summary.json`` (``directions`` and ``best_trials``, Optuna's names).
pymoo is the optional extra ``pareto`` (``pip install 'cpgait[pareto]'``); only this module imports it.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import CpgaitError

#: The violation given to pymoo for a candidate whose walk failed (any constraint's is capped at 1e3).
FAILED_VIOLATION = 1e6
#: The cap of a candidate's summed constraint violation as pymoo sees it (as CMA-ES's loss caps it).
MAX_VIOLATION = 1e3
#: The folder of the front's configurations.
CONFIG_DIR = "pareto"


def require_pymoo() -> None:
    """Raise a one-line error if pymoo (the optional extra ``pareto``) is not installed."""
    try:
        import pymoo  # noqa: F401
    except ImportError:
        raise CpgaitError("[objective] with lists of metrics (a Pareto search) needs pymoo: "
                          "pip install 'cpgait[pareto]' (or pip install pymoo)") from None


def minimised(space, objectives) -> list[float]:
    """The objective values ``objectives`` (in the order of ``space.objectives``) as pymoo minimises
    them: a maximised one negated."""
    return [-sense * v for v, (_m, sense) in zip(objectives, space.objectives)]


class Nsga2Search:
    """NSGA-II (pymoo) by ask and tell over ``space``'s scaled coordinates in [0, 1]; pickled whole
    with the optimiser's state (its generator included), so a resumed search asks what it would have."""

    def __init__(self, algorithm, space):
        self.algorithm = algorithm
        self.space = space

    @classmethod
    def new(cls, space, seed: int, popsize: int) -> "Nsga2Search":
        require_pymoo()
        from pymoo.algorithms.moo.nsga2 import NSGA2
        from pymoo.core.problem import Problem

        d = len(space.dims)
        first = np.vstack([space.start(), np.random.default_rng(seed).random((popsize - 1, d))])
        algorithm = NSGA2(pop_size=popsize, sampling=first, eliminate_duplicates=True)
        problem = Problem(n_var=d, n_obj=len(space.objectives), n_ieq_constr=1, xl=0.0, xu=1.0)
        algorithm.setup(problem, seed=seed, termination=("n_gen", 2 ** 62), verbose=False)
        return cls(algorithm, space)

    def ask(self) -> list[list[float]]:
        return [list(map(float, x)) for x in self.algorithm.ask().get("X")]

    def tell(self, cands: list, rows: list[dict]) -> None:
        from pymoo.core.population import Population

        k = len(self.space.objectives)
        F = [minimised(self.space, r["objectives"]) if r["objectives"] is not None else [0.0] * k for r in rows]
        G = [[min(r["violation"], MAX_VIOLATION) if math.isfinite(r["violation"]) else FAILED_VIOLATION]
             for r in rows]
        pop = Population.new(X=np.asarray(cands, dtype=float))
        pop.set("F", np.asarray(F, dtype=float), "G", np.asarray(G, dtype=float))
        self.algorithm.tell(infills=pop)


def non_dominated(F) -> list[int]:
    """Indices (ascending) of the rows of ``F`` (n, k), minimised, that no other row dominates (pymoo's
    non-dominated sorting, its first front)."""
    F = np.asarray(F, dtype=float)
    if len(F) == 0:
        return []
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
    return sorted(int(i) for i in NonDominatedSorting().do(F, only_non_dominated_front=True))


def front(space, history: list[dict]) -> list[dict]:
    """The Pareto front of the evaluations ``history``: the feasible ones that no other feasible one
    dominates, the first evaluation of each distinct configuration (equal candidates share a trial),
    in evaluation order."""
    seen, distinct = set(), []
    for h in history:
        key = tuple(h["trial_ids"])
        if h["feasible"] and h["objectives"] is not None and key not in seen:
            seen.add(key)
            distinct.append(h)
    return [distinct[i] for i in non_dominated([minimised(space, h["objectives"]) for h in distinct])]


def config_name(h: dict) -> str:
    """The file of a front point's configuration, under ``DIR``."""
    return f"{CONFIG_DIR}/eval_{h['evaluation']:04d}.toml"


def write_front(space, out: Path, history: list[dict], wall_s: float) -> dict:
    """``pareto.csv`` (one row per front point: ``evaluation``, ``generation``, ``trial``, each searched
    coordinate, each objective, each constraint, ``config``; ordered by the first objective),
    ``pareto.png``, ``pareto/eval_NNNN.toml`` (the folder rewritten: only the current front),
    ``summary.md`` and ``summary.json``; returns the summary record."""
    from ..io import write_csv, write_json
    from ..plots import plot_pareto
    from .search_outputs import history_columns, start_row, write_config

    names = space.goal_names
    directions = ["maximize" if s > 0 else "minimize" for _m, s in space.objectives]
    points = sorted(front(space, history), key=lambda h: minimised(space, h["objectives"])[0])
    cols = history_columns(space, points)
    for k in ("feasible", "status"):
        del cols[k]
    cols = {"evaluation": cols.pop("evaluation").astype(int), "generation": cols.pop("generation").astype(int),
            "trial": np.asarray([";".join(h["trial_ids"]) for h in points], dtype=object), **cols,
            "config": np.asarray([config_name(h) for h in points], dtype=object)}
    write_csv(out / "pareto.csv", cols, precision=12)
    folder = out / CONFIG_DIR
    folder.mkdir(exist_ok=True)
    for old in folder.glob("eval_*.toml"):   # a point that left the front leaves the folder
        old.unlink()
    for h in points:
        shown = ", ".join(f"{m} = {v:.6g}" for m, v in zip(names, h["objectives"]))
        write_config(out / config_name(h), space, h["values"],
                     f"cpgait optimize: a Pareto-front point of {space.source or 'a search'} "
                     f"(evaluation {h['evaluation']}, {len(points)} on the front of {len(history)})\n{shown}\n"
                     f"cpgait walk --config {config_name(h)} --out DIR runs it")
    everything = [h for h in history if h["objectives"] is not None]
    plot_pareto(out / "pareto.png", names, directions,
                np.asarray([h["objectives"] for h in everything], dtype=float).reshape(-1, len(names)),
                np.asarray([h["feasible"] for h in everything], dtype=bool),
                np.asarray([h["objectives"] for h in points], dtype=float).reshape(-1, len(names)),
                f"Pareto front: {len(points)} of {len(history)} evaluations")
    gens = {h["generation"] for h in history}
    first = start_row(space, history)
    record = {"evaluations": len(history), "generations": len(gens), "wall_s": wall_s,
              "objectives": names, "directions": directions, "feasible": sum(h["feasible"] for h in history),
              "best_trials": [{"evaluation": h["evaluation"], "generation": h["generation"], "values": h["values"],
                               "objectives": dict(zip(names, h["objectives"])), "constraints": h["constraints"],
                               "trial_ids": h["trial_ids"], "config": config_name(h)} for h in points],
              "start": None if first is None else {"values": first["values"], "feasible": first["feasible"],
                                                   "constraints": first["constraints"],
                                                   "objectives": None if first["objectives"] is None else
                                                   dict(zip(names, first["objectives"]))}}
    write_json(out / "summary.json", record)
    goals = ", ".join(f"{d} {m}" for d, m in zip(directions, names))
    lines = [f"# cpgait optimize (Pareto front): {space.source or 'search'}", "",
             f"{len(history)} evaluations ({len(space.cases)} case(s) each) in {len(gens)} generations of NSGA-II, "
             f"{record['feasible']} feasible; objectives: {goals} ({space.aggregate} over cases); "
             f"{len(points)} on the front.", ""]
    if points:
        labels = [dm.label for dm in space.dims]
        lines += ["| evaluation | " + " | ".join(labels + names) + " | config |", "|---" * (len(labels) + len(names) + 2)
                  + "|"]
        for i, h in enumerate(points):
            vals = [cols[k][i] for k in labels] + list(h["objectives"])
            lines.append(f"| {h['evaluation']} | " + " | ".join(f"{v:.4g}" if isinstance(v, float) else str(v)
                                                                 for v in vals) + f" | `{config_name(h)}` |")
        lines += ["", "`cpgait walk --config DIR/pareto/eval_NNNN.toml --out RUN` runs a point; `pareto.png` "
                      "shows the front among all evaluations."]
    else:
        lines += ["No feasible candidate was found: the front is empty."]
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    return record
