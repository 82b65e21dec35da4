"""The score of a candidate of ``cpgait optimize``: its objective(s), constraint values, feasibility and
loss from the metrics of its cases (:func:`evaluate`), aggregated over the cases as the search file's
``[objective]`` says (:mod:`cpgait.experiments.search_space`)."""

from __future__ import annotations

import math

import numpy as np

from .search_space import Space
from .tables import as_number


#: Loss of a candidate that breaks a constraint (plus its violation), and of one whose walk failed.
INFEASIBLE_LOSS, FAILED_LOSS = 1e9, 1e12


def _violation(value: float | None, op: str, bound: float) -> float:
    """How far ``value`` breaks ``op bound`` (0 when it holds), scaled by the bound's size."""
    if value is None:
        return math.inf
    scale = max(abs(bound), 1.0)
    if op == ">=":
        return max(0.0, bound - value) / scale
    if op == "<=":
        return max(0.0, value - bound) / scale
    return abs(value - bound) / scale


def _aggregate(values, how: str, worse) -> float | None:
    xs = [v for v in values]
    if not xs or any(v is None for v in xs):
        return None
    return float(np.mean(xs)) if how == "mean" else float(worse(xs))


def _goal(space: Space, terms, sense: float, case_metrics: list[dict]) -> float | None:
    """One scored quantity (a weighted sum of metrics) aggregated over the cases; None if not finite."""
    per_case = [sum(w * (as_number(m.get(name)) if as_number(m.get(name)) is not None else math.nan)
                    for name, w in terms) for m in case_metrics]
    per_case = [None if not math.isfinite(t) else t for t in per_case]
    return _aggregate(per_case, space.aggregate, min if sense > 0 else max)


def evaluate(space: Space, case_metrics: list[dict | None]) -> dict:
    """Objective(s), constraint values, feasibility and loss of one candidate from the metrics of its
    cases (None: the walk failed). ``worst`` aggregation takes each quantity's least favourable
    case (an objective's worst for its sense, each constraint's most violating). ``objectives``: the
    values of :attr:`Space.goals` (None if a walk failed or one is not finite); ``violation``: the
    constraints' summed violation (inf for a failed walk); ``loss``: CMA-ES's (a Pareto search
    ranks by ``objectives`` and ``violation``, :mod:`.pareto`)."""
    failed = {"objective": None, "objectives": None, "constraints": {}, "feasible": False, "violation": math.inf,
              "loss": FAILED_LOSS}
    if any(m is None for m in case_metrics):
        return failed
    goals = [_goal(space, terms, sense, case_metrics) for terms, sense in space.goals]
    cons, violation = {}, 0.0
    for metric, op, bound in space.constraints:
        vals = [as_number(m.get(metric)) for m in case_metrics]
        worst = (lambda xs: max(xs, key=lambda x: _violation(x, op, bound)))
        v = _aggregate(vals, space.aggregate, worst)
        cons[metric] = v
        violation += _violation(v, op, bound)
    if any(g is None for g in goals):
        return {**failed, "constraints": cons}
    feasible = violation == 0.0
    obj = None if space.multi else goals[0]
    loss = (0.0 if space.multi else -space.sense * obj) if feasible else INFEASIBLE_LOSS * (1.0 + min(violation, 1e3))
    return {"objective": obj, "objectives": goals, "constraints": cons, "feasible": feasible, "violation": violation,
            "loss": loss}
