"""Gait optimisation: CMA-ES over walk parameters, every evaluation a trial of the results store.

The search file (the walk fields searched, the objective, the constraints, the cases) and its
scaled coordinates are :mod:`cpgait.experiments.search_space`'s, a candidate's score
:mod:`cpgait.experiments.search_score`'s, and what a search writes
:mod:`cpgait.experiments.search_outputs`'s; this module runs the search.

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
from pathlib import Path

import numpy as np

from ..errors import CpgaitError
from .search_outputs import best_feasible, history_columns, write_summary
from .search_score import evaluate
from .search_space import Space, load_space
# the optimiser state of a Pareto search (optimizer.pkl) pickles its Space; one saved before the space had
# its module names cpgait.experiments.optimize.Dim and .Space, and resumes through these names
from .search_space import Dim  # noqa: F401

#: The first step of the search, in the scaled [0, 1] coordinates.
SIGMA0 = 0.25
STATE_FILE = "optimizer.pkl"
MAX_BUDGET = 100_000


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
    best = best_feasible(history)
    return {"best": "-" if best is None else f"{best['objective']:.4g}"}


def write_outputs(space: Space, out: Path, history: list[dict], wall_s: float) -> dict:
    """``history.csv``, ``summary.md``, ``summary.json``; for one objective ``best.toml`` and
    ``convergence.png`` (:func:`cpgait.experiments.search_outputs.write_summary`), for a Pareto search
    the front's (:func:`cpgait.experiments.pareto.write_front`)."""
    from ..io import write_csv

    write_csv(out / "history.csv", history_columns(space, history))
    if space.multi:
        from .pareto import write_front
        return write_front(space, out, history, wall_s)
    return write_summary(space, out, history, wall_s)
