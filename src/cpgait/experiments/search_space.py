"""The search space of ``cpgait optimize``: a search file (TOML)::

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

parsed and checked by :func:`load_space` into a :class:`Space`. Each searched field is one or two
coordinates (:class:`Dim`) scaled to [0, 1]: a number maps linearly onto its ``[lower, upper]``
(an int field rounds), a choice takes the value whose slice of [0, 1] the coordinate falls in, a
pair is two coordinates. :meth:`Space.values` decodes a point into the fields' values,
:meth:`Space.start` encodes the base configuration's own; :func:`check_corners` and
:func:`check_metrics` refuse a space no walk could run or whose metrics a walk does not report.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import CpgaitError
from ..pipeline.config import FIELD_BY_NAME, flatten, from_dict


#: The comparisons a constraint may use.
OPS = (">=", "<=", "==")
#: The tables a search file may hold.
TABLES = ("base", "space", "objective", "constraint", "case")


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
