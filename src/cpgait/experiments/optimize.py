"""Gait optimisation: CMA-ES over walk parameters, every evaluation a trial of the results store.

A search file (TOML)::

    [base]                        # fixed walk parameters (the names of walk configs and sweeps)
    robot = "quadruped"
    backend = "mujoco"
    duration_s = 20.0
    [space]                       # searched: [lower, upper] for numbers (an int field searches
    frequency_hz = [0.3, 1.5]     # integers), a list of values for a choice, [[xlo, ylo], [xhi, yhi]]
    stroke_mm = [20.0, 90.0]      # for a pair such as df_mm
    shape = ["bezier", "rectangle"]
    [objective]
    maximize = "speed_mps"        # or minimize = "..."; a weighted sum: maximize = {speed_mps = 1.0, ssm_mean_mm = 0.001}
                                  # lists make a Pareto search (NSGA-II, :mod:`.pareto`):
                                  # maximize = ["speed_mps"], minimize = ["cost_of_transport"]
    aggregate = "mean"            # over the [[case]] tables: "mean" (default) or "worst"
    [[constraint]]
    metric = "ssm_com_min_mm"
    op = ">="                     # >=, <= or ==
    value = 0.0
    [[case]]                      # optional: each candidate runs on every case (overrides of [base])
    seed = 0

**The search** of one objective is CMA-ES (the ``cma`` package, Hansen's reference implementation) on the searched
fields scaled to [0, 1] (bounds handled by ``cma``; an integer field rounds, a choice takes the
value whose slice of [0, 1] the coordinate falls in). It starts from the base configuration's own
values (a field missing from ``[base]`` from its default), which is also the first candidate
evaluated, with a step of :data:`SIGMA0`. A
candidate's loss is its (aggregated) objective, negated to maximise; a candidate that breaks a
constraint, whose walk failed, or that fell where ``fell`` is constrained, ranks behind every
feasible one, by how far it breaks them (:func:`evaluate`). Two or more objectives (the lists) are
searched by NSGA-II over the same coordinates, constraints and machinery (:mod:`.pareto`): the
outputs are then the Pareto front (``pareto.csv``, ``pareto.png``, ``pareto/*.toml``).

**Evaluations** are trials of the sweep machinery (:mod:`cpgait.experiments.sweep`): resolved,
keyed by the id of their resolved configuration, run on the local process pool or Ray, and written
to ``DIR/results.sqlite`` the moment each finishes. A candidate whose configuration is already in
the store is not run again. The optimiser's state (the pickled ``cma`` object and the generation's
candidates, asked before they run) is saved after every ask and tell (``DIR/optimizer.pkl``,
written whole), so an interrupted run, even a killed one, continues with the same candidates of the
same generation and evaluates none twice. The store remembers the search file: another one is
refused, naming the difference.

Outputs of one objective (:func:`optimize`): ``best.toml`` (the best feasible candidate's resolved configuration, as
``cpgait walk --config best.toml`` runs it), ``history.csv``, ``convergence.png``, ``summary.md`` and
``summary.json``.
"""

from __future__ import annotations

import hashlib
import math
import os
import pickle
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import CpgaitError, labelled
from ..pipeline.config import FIELD_BY_NAME, flatten, from_dict
from .tables import as_number

#: The first step of the search, in the scaled [0, 1] coordinates.
SIGMA0 = 0.25
#: The comparisons a constraint may use.
OPS = (">=", "<=", "==")
#: Loss of a candidate that breaks a constraint (plus its violation), and of one whose walk failed.
INFEASIBLE_LOSS, FAILED_LOSS = 1e9, 1e12
#: The tables a search file may hold.
TABLES = ("base", "space", "objective", "constraint", "case")
STATE_FILE = "optimizer.pkl"
MAX_BUDGET = 100_000


@dataclass(frozen=True)
class Dim:
    """One searched coordinate: field ``name`` (``index`` 0/1 of a pair), ``kind`` real | int | choice."""

    name: str
    kind: str
    lo: float = 0.0
    hi: float = 1.0
    choices: tuple = ()
    index: int | None = None

    @property
    def label(self) -> str:
        return self.name if self.index is None else f"{self.name}[{self.index}]"

    def value(self, u: float):
        """The field value at the scaled coordinate ``u`` in [0, 1]."""
        u = min(max(float(u), 0.0), 1.0)
        if self.kind == "choice":
            return self.choices[min(int(u * len(self.choices)), len(self.choices) - 1)]
        x = self.lo + u * (self.hi - self.lo)
        return int(round(x)) if self.kind == "int" else float(x)

    def coordinate(self, v) -> float:
        """The scaled coordinate of value ``v`` (the middle of a choice's slice)."""
        if self.kind == "choice":
            return (self.choices.index(v) + 0.5) / len(self.choices) if v in self.choices else 0.5
        u = (float(v) - self.lo) / (self.hi - self.lo)
        return min(max(u, 0.0), 1.0)


@dataclass(frozen=True)
class Space:
    """A parsed search file (module docstring)."""

    base: dict
    dims: tuple
    objective: tuple            # ((metric, weight), ...)
    sense: float                # +1 maximise, -1 minimise
    constraints: tuple          # ((metric, op, value), ...)
    cases: tuple                # (overrides, ...), at least one ({})
    aggregate: str
    source: str = ""
    definition: dict = field(default_factory=dict, compare=False)
    objectives: tuple = ()      # a Pareto search: ((metric, +1 maximise | -1 minimise), ...); else ()

    @property
    def multi(self) -> bool:
        """Two or more objectives: a Pareto search (NSGA-II)."""
        return bool(self.objectives)

    @property
    def goals(self) -> tuple:
        """The quantities scored: ((terms ((metric, weight), ...), sense), ...): the one weighted
        objective, or each metric of a Pareto search."""
        if self.multi:
            return tuple((((m, 1.0),), s) for m, s in self.objectives)
        return ((self.objective, self.sense),)

    @property
    def goal_names(self) -> list[str]:
        """The columns of the scored quantities: ``objective``, or each metric of a Pareto search."""
        return [m for m, _s in self.objectives] if self.multi else ["objective"]

    def values(self, x) -> dict:
        """The searched fields' values at the scaled point ``x`` (d,)."""
        out: dict = {}
        for d, u in zip(self.dims, x):
            v = d.value(u)
            if d.index is None:
                out[d.name] = v
            else:
                out.setdefault(d.name, [0.0, 0.0])[d.index] = v
        return out

    def start(self) -> np.ndarray:
        """The scaled point of the base configuration's own values (resolved: a field the run
        chooses, such as the gait's beta, as the run would; the middle of the range where none)."""
        from ..pipeline.config import resolve
        cfg = from_dict({**self.base, **self.cases[0]})
        try:   # the values the run chooses (the gait's beta, ...) filled in
            cfg = resolve(cfg)
        except CpgaitError:
            pass
        x = []
        for d in self.dims:
            v = getattr(cfg, d.name)
            if v is None:
                x.append(0.5)
                continue
            x.append(d.coordinate(v if d.index is None else v[d.index]))
        return np.asarray(x, dtype=float)

    def configs(self, values: dict) -> list[dict]:
        """The trial configurations (one per case) of a candidate."""
        return [{**self.base, **case, **values} for case in self.cases]


def _where(source: str, table: str, key) -> str:
    return f"{source} [{table}] {key}" if source else f"[{table}] {key}"


def load_space(spec, source: str | None = None) -> Space:
    """Parse and check a search file (a path) or its dict; one-line errors name the table and key.

    Checks: only the known tables; ``[base]`` and every case as walk parameters; every ``[space]``
    key a walk parameter, its bounds ``[lower, upper]`` numbers with lower < upper, both accepted by
    the field (its own range), or a non-empty list of accepted values; the objective one metric or a
    table of weights; each constraint's metric, op and value. Whether the metrics exist is checked
    by :func:`check_metrics` (it needs a walk).
    """
    from ..io import read_toml
    if not isinstance(spec, dict):
        source = str(spec) if source is None else source
        spec = read_toml(spec, "search file")
    source = source or ""
    unknown = [k for k in spec if k not in TABLES]
    if unknown:
        raise CpgaitError(f"{source}: unknown table [{unknown[0]}]; a search file has {', '.join(TABLES)}")
    base = flatten(dict(spec.get("base", {})), _where(source, "base", "").strip())
    cases_raw = spec.get("case", [{}]) or [{}]
    if not isinstance(cases_raw, list) or not all(isinstance(c, dict) for c in cases_raw):
        raise CpgaitError(f"{source}: [[case]] must be an array of tables")
    cases = tuple(flatten(dict(c), f"{_where(source, 'case', '').strip()} {i}") for i, c in enumerate(cases_raw))
    for i, case in enumerate(cases):
        labels = {k: _where(source, "base" if k not in case else f"case {i}", k) for k in {**base, **case}}
        from_dict({**base, **case}, labels)
    space = spec.get("space")
    if not isinstance(space, dict) or not space:
        raise CpgaitError(f"{source}: [space] is missing or empty; give at least one searched field, "
                          f"e.g. frequency_hz = [0.3, 1.5]")
    dims = []
    for key, bounds in flatten(dict(space), _where(source, "space", "").strip()).items():
        dims.extend(_dims(source, base, key, bounds))
    objective, sense, aggregate, objectives = _objective(source, spec.get("objective"))
    if len(dims) < 2 and not objectives:   # cma's CMA-ES is for 2 or more dimensions (one breaks inside its tell)
        raise CpgaitError(f"{source}: [space] searches 1 field ({dims[0].name}); CMA-ES needs at least 2: add a field, "
                          f"or sweep this one on a grid with `cpgait sweep`")
    constraints = tuple(_constraint(source, i, c) for i, c in enumerate(_as_list(source, spec.get("constraint", []))))
    definition = {t: spec[t] for t in TABLES if t in spec}
    if objectives:
        from .pareto import require_pymoo
        require_pymoo()
    return Space(base, tuple(dims), objective, sense, constraints, cases, aggregate, source, definition, objectives)


def _as_list(source, v) -> list:
    if isinstance(v, dict):
        return [v]
    if not isinstance(v, list) or not all(isinstance(c, dict) for c in v):
        raise CpgaitError(f"{source}: [[constraint]] must be an array of tables")
    return v


def _accepts(source, base, key, value) -> None:
    """Raise naming ``[space] key`` if the walk refuses ``key = value`` on the base."""
    from_dict({**base, key: value}, {key: _where(source, "space", key)})


def _dims(source, base, key, bounds) -> list[Dim]:
    where = _where(source, "space", key)
    spec = FIELD_BY_NAME[key]
    if not isinstance(bounds, list) or not bounds:
        raise CpgaitError(f"{where} = {bounds!r}: a [lower, upper] pair or a list of values is required")
    numeric = spec.kind in ("float", "int") and not spec.choices
    if spec.kind == "bool" and sorted(map(repr, bounds)) != ["False", "True"]:
        raise CpgaitError(f"{where} = {bounds!r}: a true/false field is searched as [false, true]")
    if spec.kind == "pair":
        if len(bounds) != 2 or not all(isinstance(b, list) and len(b) == 2 for b in bounds):
            raise CpgaitError(f"{where} = {bounds!r}: a pair field is searched as [[x_lo, y_lo], [x_hi, y_hi]]")
        out = []
        for i in range(2):
            lo, hi = _range(where + f"[{i}]", bounds[0][i], bounds[1][i])
            out.append(Dim(key, "real", lo, hi, index=i))
        _accepts(source, base, key, list(bounds[0]))
        _accepts(source, base, key, list(bounds[1]))
        return out
    if numeric and len(bounds) == 2 and all(_is_number(b) for b in bounds):
        lo, hi = _range(where, bounds[0], bounds[1])
        if spec.kind == "int" and not (float(lo).is_integer() and float(hi).is_integer()):
            raise CpgaitError(f"{where} = {bounds!r}: {key} is an integer field; integer bounds are required")
        _accepts(source, base, key, int(lo) if spec.kind == "int" else lo)
        _accepts(source, base, key, int(hi) if spec.kind == "int" else hi)
        return [Dim(key, "int" if spec.kind == "int" else "real", float(lo), float(hi))]
    if len(set(map(repr, bounds))) != len(bounds):
        raise CpgaitError(f"{where} = {bounds!r}: the values repeat")
    for v in bounds:
        _accepts(source, base, key, v)
    if len(bounds) < 2:
        raise CpgaitError(f"{where} = {bounds!r}: a choice needs at least two values (a fixed value goes in [base])")
    return [Dim(key, "choice", choices=tuple(bounds))]


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _range(where, lo, hi) -> tuple[float, float]:
    if not (_is_number(lo) and _is_number(hi) and math.isfinite(lo) and math.isfinite(hi)):
        raise CpgaitError(f"{where} = [{lo!r}, {hi!r}]: the bounds must be finite numbers")
    if not lo < hi:
        raise CpgaitError(f"{where} = [{lo!r}, {hi!r}]: lower must be below upper")
    return float(lo), float(hi)


def _objective(source, obj) -> tuple[tuple, float, str, tuple]:
    """(terms, sense, aggregate, Pareto objectives) of the ``[objective]`` table; lists of metric
    names in ``maximize`` / ``minimize`` (one or both) make a Pareto search of 2 or more objectives."""
    where = f"{source} [objective]".strip()
    if not isinstance(obj, dict):
        raise CpgaitError(f"{where} is missing; give maximize = \"METRIC\" or minimize = \"METRIC\"")
    unknown = [k for k in obj if k not in ("maximize", "minimize", "aggregate")]
    if unknown:
        raise CpgaitError(f"{where} {unknown[0]}: unknown key; known: maximize, minimize, aggregate")
    aggregate = obj.get("aggregate", "mean")
    if aggregate not in ("mean", "worst"):
        raise CpgaitError(f"{where} aggregate = {aggregate!r}: must be \"mean\" or \"worst\"")
    if any(isinstance(obj.get(k), list) for k in ("maximize", "minimize")):
        return (), 0.0, aggregate, _pareto_objectives(where, obj)
    if ("maximize" in obj) == ("minimize" in obj):
        raise CpgaitError(f"{where}: give exactly one of maximize and minimize (or lists of metric names in "
                          f"either or both, for a Pareto front)")
    key = "maximize" if "maximize" in obj else "minimize"
    v = obj[key]
    if isinstance(v, str):
        terms = ((v, 1.0),)
    elif isinstance(v, dict) and v and all(_is_number(w) and math.isfinite(w) for w in v.values()):
        terms = tuple((m, float(w)) for m, w in v.items())
    else:
        raise CpgaitError(f"{where} {key} = {v!r}: a metric name or a table of metric = weight is required")
    return terms, (1.0 if key == "maximize" else -1.0), aggregate, ()


def _pareto_objectives(where, obj) -> tuple:
    """((metric, sense), ...) of ``maximize = [...]`` and ``minimize = [...]``: lists of distinct
    metric names, 2 or more in all, none in both."""
    out: list = []
    seen: dict = {}   # metric -> the list it is in
    for key, sense in (("maximize", 1.0), ("minimize", -1.0)):
        if key not in obj:
            continue
        v = obj[key]
        if not isinstance(v, list):
            raise CpgaitError(f"{where} {key} = {v!r}: with a list in the other, {key} is a list of metric names "
                              f"too, e.g. {key} = [\"speed_mps\"]")
        if not v:
            raise CpgaitError(f"{where} {key} = []: an empty list; give metric names, e.g. {key} = [\"speed_mps\"], "
                              f"or leave {key} out")
        for m in v:
            if not isinstance(m, str) or not m:
                raise CpgaitError(f"{where} {key} = {v!r}: {m!r} is not a metric name; a list of names is required")
            if m in seen:
                twice = f"twice in {key}" if seen[m] == key else "in both maximize and minimize"
                raise CpgaitError(f"{where} {key}: {m!r} is {twice}; each metric is one objective in one direction")
            seen[m] = key
            out.append((m, sense))
    if len(out) < 2:
        raise CpgaitError(f"{where}: a Pareto front needs at least 2 objectives, {len(out)} given ({out[0][0]}); "
                          f"one objective is maximize = \"{out[0][0]}\" (CMA-ES), or add a metric to the lists")
    return tuple(out)


def _constraint(source, i, c) -> tuple:
    where = f"{source} [[constraint]] {i}".strip()
    unknown = [k for k in c if k not in ("metric", "op", "value")]
    if unknown or not {"metric", "op", "value"} <= set(c):
        raise CpgaitError(f"{where}: a constraint has exactly metric, op and value" +
                          (f"; unknown key {unknown[0]!r}" if unknown else ""))
    if not isinstance(c["metric"], str):
        raise CpgaitError(f"{where} metric = {c['metric']!r}: a metric name is required")
    if c["op"] not in OPS:
        raise CpgaitError(f"{where} op = {c['op']!r}: must be one of {', '.join(OPS)}")
    v = c["value"]
    if not (isinstance(v, bool) or (_is_number(v) and math.isfinite(v))):
        raise CpgaitError(f"{where} value = {v!r}: a finite number or true / false is required")
    return c["metric"], c["op"], float(v)


def check_corners(space: Space) -> None:
    """Refuse a search whose extreme candidates no walk could run: the trial configurations of every
    case at the all-lower and the all-upper corner of the space (each choice at its first and last
    value) are checked as a sweep's trials are (:func:`cpgait.experiments.sweep.trial_config`: the
    walk's ranges and the memory of its trace), before anything runs."""
    from .sweep import trial_config
    for name, u in (("lower", 0.0), ("upper", 1.0)):
        values = space.values([u] * len(space.dims))
        for i, cfg in enumerate(space.configs(values)):
            try:
                trial_config(cfg)
            except CpgaitError as exc:
                where = ", ".join(f"{k} = {v!r}" for k, v in values.items())
                case = f" (case {i})" if len(space.cases) > 1 else ""
                raise CpgaitError(f"{space.source} [space]: the {name} corner ({where}){case} cannot run: {exc}") from None


def check_metrics(space: Space) -> None:
    """Refuse an objective or constraint metric that a walk of the first case does not report: a
    short probe walk (two control steps past one cycle, written nowhere) gives the metric names."""
    import dataclasses

    from ..pipeline.config import resolve
    from ..pipeline.walk import run_walk
    try:
        cfg = resolve(from_dict({**space.base, **space.cases[0]}))
        short = max(2.0 / cfg.control_hz, min(cfg.duration_s, 1.0 / cfg.frequency_hz + 2.0 / cfg.control_hz))
        probe = resolve(dataclasses.replace(cfg, duration_s=short, video=None))
        known = set(run_walk(probe).metrics)
    except CpgaitError:   # the base itself cannot walk: the evaluations will say why; skip the names check
        return
    named = [("", m) for m, _w in space.objective] + [("maximize " if s > 0 else "minimize ", m)
                                                        for m, s in space.objectives]
    for key, m in named:
        if m not in known:
            raise CpgaitError(f"{space.source} [objective] {key}{m!r}: not a metric of this walk; known: "
                              f"{', '.join(sorted(known))}")
    for i, (m, _op, _v) in enumerate(space.constraints):
        if m not in known:
            raise CpgaitError(f"{space.source} [[constraint]] {i} metric = {m!r}: not a metric of this walk; "
                              f"known: {', '.join(sorted(known))}")


# ---- scoring ------------------------------------------------------------------------------------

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


# ---- the run ------------------------------------------------------------------------------------

def space_id(space: Space, seed: int, popsize: int) -> str:
    """The id of a search (its store's sweep id): SHA-256 of the search file, the seed and the
    population size (not the budget: a finished search continues with a larger one)."""
    from .sweep import canonical_json
    text = canonical_json({"space": space.definition, "seed": seed, "popsize": popsize})
    return "opt-" + hashlib.sha256(text.encode()).hexdigest()[:12]


def _save_state(path: Path, state: dict) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    with open(tmp, "wb") as f:
        pickle.dump(state, f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _load_state(path: Path) -> dict | None:
    if not path.exists():
        return None
    try:
        with open(path, "rb") as f:
            return pickle.load(f)
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError) as exc:
        raise CpgaitError(f"{str(path)!r}: the optimiser state cannot be read ({exc}); use a new --out") from None


class CmaSearch:
    """CMA-ES (``cma``) by ask and tell: the search of one objective, on the loss of :func:`evaluate`."""

    def __init__(self, es):
        self.es = es

    @classmethod
    def new(cls, space: Space, seed: int, popsize: int) -> "CmaSearch":
        import cma
        opts = {"bounds": [0.0, 1.0], "popsize": popsize, "seed": seed + 1, "verbose": -9}
        ints = [i for i, dm in enumerate(space.dims) if dm.kind != "real"]
        if ints:
            opts["integer_variables"] = ints
        es = cma.CMAEvolutionStrategy(space.start().tolist(), SIGMA0, opts)
        es.inject([space.start()], force=True)   # the first candidate: the starting configuration itself
        return cls(es)

    def ask(self) -> list[list[float]]:
        return [list(map(float, xi)) for xi in self.es.ask()]

    def tell(self, cands: list, rows: list[dict]) -> None:
        self.es.tell([np.asarray(c) for c in cands], [r["loss"] for r in rows])


def default_popsize(space: Space) -> int:
    """Candidates per generation: CMA-ES's 4 + 3 ln d; NSGA-II's 4 d, at least 8."""
    d = len(space.dims)
    return max(8, 4 * d) if space.multi else 4 + int(3 * math.log(max(d, 1)))


def optimize(space, out_dir, budget: int = 200, workers: int | None = None, backend: str = "local",
             address: str | None = None, seed: int = 0, popsize: int | None = None, progress: bool = True) -> dict:
    """Run (or continue) the search of ``space`` (a :class:`Space`, a search-file path or its dict)
    into ``out_dir`` for ``budget`` candidates; returns the summary record (also ``summary.json``).

    ``popsize``: candidates per generation (default :func:`default_popsize`). Re-running with the
    same search continues from the saved state: finished evaluations are read, not run again. One
    objective is searched by CMA-ES (:class:`CmaSearch`), two or more by NSGA-II
    (:class:`cpgait.experiments.pareto.Nsga2Search`), both by ask and tell in the same loop.
    """
    from ..errors import check_int
    from .executors import make_executor
    from .store import Store, creation_interrupted, store_path

    if not isinstance(space, Space):
        space = load_space(space)
    budget = check_int("budget", budget, lo=1, hi=MAX_BUDGET)
    seed = check_int("seed", seed, lo=0)
    popsize = max(2, check_int("popsize", popsize, lo=2, hi=10_000) if popsize is not None
                  else default_popsize(space))
    out = Path(out_dir)
    executor = make_executor(backend, workers, address)
    sid = space_id(space, seed, popsize)
    definition = {"optimize": space.definition, "seed": seed, "popsize": popsize}
    if store_path(out).exists() and not creation_interrupted(store_path(out)):
        with Store.read(out) as old:
            old.check_same_sweep(sid, budget * len(space.cases), definition, out)
    state_path = out / STATE_FILE
    executor.start()
    store = Store.open_for_sweep(out, sid, budget * len(space.cases), definition)
    history: list[dict] = []
    t0 = time.perf_counter()
    try:
        state = _load_state(state_path)
        if state is None:
            if space.multi:
                from .pareto import Nsga2Search
                search = Nsga2Search.new(space, seed, popsize)
            else:
                search = CmaSearch.new(space, seed, popsize)
            state = {"es": search, "generation": 0, "pending": None, "history": []}
        if type(state["es"]).__name__ == "CMAEvolutionStrategy":   # saved before the searches were wrapped
            state["es"] = CmaSearch(state["es"])
        es, history = state["es"], state["history"]
        bar = None
        if len(history) >= budget:
            print(f"optimize: {out} holds {len(history)} evaluations already, --budget {budget}: nothing to run "
                  f"(a larger --budget goes on from them)", file=sys.stderr)
        elif progress:
            from tqdm import tqdm
            bar = tqdm(total=budget, initial=len(history), unit="eval", desc="optimize", dynamic_ncols=True,
                       file=sys.stderr)
        try:
            while len(history) < budget:
                if state["pending"] is None:   # ask, and save the candidates before any of them runs
                    x = es.ask()
                    state["pending"] = x[:budget - len(history)]
                    state["asked"] = len(x)
                    _save_state(state_path, state)
                cands = state["pending"]
                gen = state["generation"]
                rows = _evaluate_generation(space, cands, store, executor, len(history), gen)
                if len(cands) == state.get("asked", popsize):   # a whole generation (a budget's last may not be)
                    es.tell(cands, rows)
                history.extend(rows)
                state.update(generation=gen + 1, pending=None, history=history)
                _save_state(state_path, state)
                if bar is not None:
                    bar.set_postfix({"gen": gen + 1, **_progress(space, history)}, refresh=False)
                    bar.update(len(rows))
        finally:
            if bar is not None:
                bar.close()
    except KeyboardInterrupt:   # keep what ran: the outputs of the finished generations, then stop
        interrupted = True
    else:
        interrupted = False
    finally:
        executor.close()
        store.release()
        store.close()
    if interrupted:
        if history:
            write_outputs(space, out, history, time.perf_counter() - t0)
        raise KeyboardInterrupt
    return write_outputs(space, out, history, time.perf_counter() - t0)


def _evaluate_generation(space, cands, store, executor, first_index, gen) -> list[dict]:
    """Run the candidates' missing trials into ``store``; their history rows, in order."""
    from .sweep import _run_missing, resolve_trials
    per_cand = [space.configs(space.values(c)) for c in cands]
    n_cases = len(space.cases)
    trials, ids = resolve_trials([cfg for cfgs in per_cand for cfg in cfgs], first_index * n_cases)
    _run_missing(store, trials, executor, False)
    done = {r["id"]: r for r in store.rows(set(ids))}
    out = []
    for k, c in enumerate(cands):
        mine = ids[k * n_cases:(k + 1) * n_cases]
        metrics = [(done[i]["metrics"] if done.get(i) and done[i]["status"] in ("ok", "fell") else None) for i in mine]
        ev = evaluate(space, metrics)
        out.append({"evaluation": first_index + k, "generation": gen, "x": c, "values": space.values(c),
                    "trial_ids": mine, "status": ",".join(sorted({done[i]["status"] if done.get(i) else "missing"
                                                                  for i in mine})), **ev})
    return out


def _progress(space: Space, history: list[dict]) -> dict:
    """The progress bar's figure: the best objective so far, or the size of the Pareto front."""
    if space.multi:
        from .pareto import front
        return {"front": len(front(space, history))}
    best = _best(history)
    return {"best": "-" if best is None else f"{best['objective']:.4g}"}


def _best(history: list[dict]) -> dict | None:
    feas = [h for h in history if h["feasible"]]
    return min(feas, key=lambda h: h["loss"]) if feas else None


def history_columns(space: Space, history: list[dict]) -> dict:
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


def write_config(path: Path, space: Space, values: dict, header: str) -> None:
    """A candidate's resolved configuration (its first case) as a ``cpgait walk --config`` TOML."""
    from ..io import sections_to_toml
    from ..pipeline.config import resolve
    cfg = resolve(from_dict(space.configs(values)[0]))
    path.write_text(sections_to_toml(cfg.to_dict(), header))


def start_row(space: Space, history: list[dict]) -> dict | None:
    """The evaluation of the starting configuration (the first candidate), or the first."""
    start = space.start()
    return next((h for h in history if np.allclose(h["x"], start)), history[0] if history else None)


def write_outputs(space: Space, out: Path, history: list[dict], wall_s: float) -> dict:
    """``history.csv``, ``summary.md``, ``summary.json``; for one objective ``best.toml`` and
    ``convergence.png``, for a Pareto search the front's (:func:`cpgait.experiments.pareto.write_front`)."""
    from ..io import write_csv, write_json
    from ..plots import plot_convergence

    write_csv(out / "history.csv", history_columns(space, history))
    if space.multi:
        from .pareto import write_front
        return write_front(space, out, history, wall_s)
    best = _best(history)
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
