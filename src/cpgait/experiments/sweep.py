"""Parameter sweeps: a grid of walk configurations, run in parallel into a resumable results store.

A sweep file is TOML with two tables and, optionally, a list of cases::

    [base]                 # fixed WalkConfig fields, shared by every trial
    duration_s = 20
    backend = "kinematic"

    [grid]                 # one list per varied WalkConfig field: the trials are the cartesian product
    robot = ["quadruped", "hexapod"]
    beta = [0.75, 0.85]
    seed = [0, 1, 2]

    [[case]]               # optional: conditions that are not a product (each overrides [base]);
    robot = "hexapod"      # the trials are then every case x the grid
    terrain = "uneven"
    [[case]]
    robot = "quadruped"
    terrain = "slope"
    slope_rad = 0.02

Any :class:`~cpgait.pipeline.config.WalkConfig` field may appear in any table, by its flat name (the
grid keys are :func:`~cpgait.pipeline.config.parameter_names`, the names of ``cpgait walk --config``
files), so fields added to WalkConfig later are sweepable without a change here. A table may also
group them by the config's sections, as a ``cpgait walk --config`` TOML file does
(``[grid.gait]`` / ``beta = [0.75, 0.85]``, ``[base.run]`` / ``duration_s = 20``). A pair-valued
field lists pairs: ``df_mm = [[0, 0], [10, 0]]``.

Every trial is resolved up front (:func:`~cpgait.pipeline.config.resolve`: the full configuration
with every value the run chooses filled in, as ``metrics.json`` records it, in the flat form) and
gets a **stable id**, the first 16 hex digits of the SHA-256 of that resolved dict as canonical
JSON. The same physical trial therefore has the same id whatever grid it
came from, and the *sweep id* (the hash of the sorted trial ids) identifies the set of trials a
results store belongs to (:mod:`cpgait.experiments.store`).

:func:`run_sweep` is the library entry point (``cpgait sweep`` and ``cpgait reproduce table2`` use it).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

from ..errors import CpgaitError, label, labelled
from ..pipeline.config import SECTIONS, check_trace_size, flatten, from_dict, parameter_names, resolve

#: Tables a sweep file may hold (``case`` as an array of tables, ``[[case]]``).
SWEEP_TABLES = ("base", "grid", "case")
#: Most trials one sweep may have unless its caller raises the limit (``cpgait sweep --max-trials``).
MAX_TRIALS = 20_000
#: A sweep of more trials than this starts with a warning giving its trial count and estimated time.
WARN_TRIALS = 2_000
#: Nominal control steps per second of one worker, by backend, and the start-up of one trial [s]:
#: the basis of :func:`estimated_seconds` (a rough figure for the warning, not a measurement).
NOMINAL_STEPS_PER_S = {"kinematic": 5_000.0, "mujoco": 500.0}
NOMINAL_TRIAL_START_S = 0.5


def canonical_json(obj) -> str:
    """Sorted-key, compact JSON: the form that is hashed."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True, default=_plain)


def _plain(obj):
    """JSON fallback for numpy scalars and tuples (everything else is a bug)."""
    if hasattr(obj, "item"):
        return obj.item()
    if isinstance(obj, (tuple, set)):
        return list(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON data")


def _numbers_as_floats(obj):
    """Ints as floats, recursively (``duration_s = 20`` and ``= 20.0`` are the same trial)."""
    if isinstance(obj, bool) or obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, int):
        return float(obj)
    if isinstance(obj, dict):
        return {k: _numbers_as_floats(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_numbers_as_floats(v) for v in obj]
    return obj


def trial_id(config: dict) -> str:
    """The stable id of a resolved trial configuration: 16 hex digits of SHA-256 of its canonical JSON
    (numbers compared as floats, so ``20`` and ``20.0`` give the same id)."""
    return hashlib.sha256(canonical_json(_numbers_as_floats(config)).encode()).hexdigest()[:16]


def sweep_id(trial_ids) -> str:
    """The id of a set of trials (order-free): 16 hex digits of SHA-256 of the sorted ids."""
    return hashlib.sha256(",".join(sorted(trial_ids)).encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Trial:
    """One resolved trial: ``id``, ``index`` (position in the grid), ``config`` (the full resolved
    config, flat: ``resolve(cfg).to_flat_dict()``) and ``varied`` (the grid values that made it, for
    messages)."""

    id: str
    index: int
    config: dict
    varied: dict


def _flat(where: str, table: dict) -> dict:
    """A sweep table with flat keys (section tables flattened), every key a walk parameter."""
    return flatten(table, where)


def trial_config(d: dict, labels: dict[str, str] | None = None) -> dict:
    """The resolved flat configuration of one trial's (partial) config ``d``.

    A value that no walk accepts, or a run too large for memory on its robot, raises (the sweep
    fails before anything runs). Another problem that needs the robot (a beta outside the gait's
    range) is the trial's own: its config stays as given (validated, not resolved) and the trial
    records the error when it runs. ``labels``: how messages name each key (its file and table).
    """
    from ..robots import get_robot

    cfg = from_dict(d, labels)
    with labelled(labels):
        check_trace_size(cfg, get_robot(cfg.robot))
    try:
        return resolve(cfg).to_flat_dict()
    except CpgaitError:
        return cfg.to_flat_dict()


def estimated_seconds(trials, workers: int) -> float:
    """A rough wall time of ``trials`` on ``workers`` parallel workers [s], from
    :data:`NOMINAL_STEPS_PER_S` (a real robot runs in real time)."""
    total = 0.0
    for t in trials:
        c = t.config
        steps = c["duration_s"] * c["control_hz"]
        rate = NOMINAL_STEPS_PER_S.get(c["backend"], c["control_hz"])
        total += NOMINAL_TRIAL_START_S + steps / rate
    return total / max(1, workers)


def load_sweep_file(path: str | Path) -> tuple[dict, dict, list[dict] | None]:
    """Read a sweep TOML file; return ``(base, grid, cases)`` (plain dicts and a list of them, keys
    checked by :func:`expand_grid`, values unchecked); ``cases`` is ``None`` without ``[[case]]``."""
    from ..io import read_toml

    p = Path(path)
    data = read_toml(p, "sweep file")
    for k in data:
        if k not in SWEEP_TABLES:
            hint = " (put fixed fields under [base])" if k in parameter_names() or k in SECTIONS else ""
            raise CpgaitError(f"sweep file {str(p)!r}: unknown table or key {k!r}{hint}; "
                              f"allowed: [base], [grid], [[case]]")
    base, grid, cases = data.get("base", {}), data.get("grid", {}), data.get("case")
    for name, table in (("base", base), ("grid", grid)):
        if not isinstance(table, dict):
            raise CpgaitError(f"sweep file {str(p)!r}: {name} must be a table ([{name}])")
    if cases is not None and (not isinstance(cases, list) or not all(isinstance(c, dict) for c in cases)):
        raise CpgaitError(f"sweep file {str(p)!r}: case must be an array of tables ([[case]] headers)")
    return base, grid, cases


def expand_grid(base: dict, grid: dict, cases: list[dict] | None = None, source: str = "",
                max_trials: int = MAX_TRIALS, limit_name: str = "max_trials") -> list[Trial]:
    """Every case x the cartesian product of ``grid``, over ``base``, resolved and validated,
    duplicates dropped (no ``cases``: the grid alone).

    Every trial's configuration goes through :func:`~cpgait.pipeline.config.from_dict` here, so a bad key
    or value fails (naming the trial) before anything runs. Raises for a grid with zero trials (an
    empty list), a key that is not a walk parameter, or a key both in ``base`` and ``grid`` or both
    in a case and ``grid`` (a case may override ``base``), a sweep with nothing to vary (no grid and
    no cases), and more than ``max_trials`` trials (counted before any is built; ``limit_name``: the
    input that sets the limit, for the message). ``source``: the sweep file, for the messages.
    """
    where = f"sweep file {source!r}: " if source else ""
    if not grid and cases is None:
        raise CpgaitError(f"{where}[grid] is missing or empty and there is no [[case]]: nothing to sweep; "
                          f"list the values to combine, e.g. [grid] beta = [0.75, 0.85]")
    base = _flat("[base]", base)
    grid = _flat("[grid]", grid)
    cases = None if cases is None else [_flat(f"[[case]] {i}", c) for i, c in enumerate(cases, 1)]
    both = sorted(set(base) & set(grid))
    if both:
        raise CpgaitError(f"{both[0]!r} is both in [base] and in [grid]; keep it in one of them")
    if cases is not None and not cases:
        raise CpgaitError("[[case]] lists no case: the sweep has zero trials")
    for i, case in enumerate(cases or [], 1):
        both = sorted(set(case) & set(grid))
        if both:
            raise CpgaitError(f"{both[0]!r} is both in [[case]] {i} and in [grid]; keep it in one of them")
    keys = list(grid)
    for k in keys:
        if not isinstance(grid[k], list):
            raise CpgaitError(f"[grid] {k} = {grid[k]!r} must be a list of values (write [{grid[k]!r}] for one)")
        if not grid[k]:
            raise CpgaitError(f"[grid] {k} = [] has no values: the grid has zero trials")
    cases = cases or [{}]   # no [[case]]: the grid alone
    n_total = len(cases)
    for k in keys:
        n_total *= len(grid[k])
    if n_total > max_trials:
        raise CpgaitError(f"{where}the grid has {n_total:,} trials; at most {max_trials:,} are allowed "
                          f"(raise {label(limit_name)} to run more)")
    file = f"{source} " if source else ""
    labels = {k: f"{file}[base] {k}" for k in base}
    labels.update({k: f"{file}[grid] {k}" for k in keys})
    trials: list[Trial] = []
    seen: set[str] = set()
    for i, (case, combo) in enumerate(itertools.product(cases, itertools.product(*(grid[k] for k in keys)))):
        varied = {**case, **dict(zip(keys, combo))}
        if len(cases) > 1 or case:
            labels.update({k: f"{file}[[case]] {i // (n_total // len(cases)) + 1} {k}" for k in case})
        try:
            cfg = trial_config({**base, **varied}, labels)
        except CpgaitError as exc:
            raise CpgaitError(f"trial {_describe(varied)}: {exc}") from None
        except TypeError as exc:   # a value of the wrong type (e.g. a table where a number is expected)
            raise CpgaitError(f"trial {_describe(varied)}: {exc}") from None
        tid = trial_id(cfg)
        if tid in seen:
            continue
        seen.add(tid)
        trials.append(Trial(tid, len(trials), cfg, varied))
    if len(trials) < n_total:
        warnings.warn(f"the grid lists {n_total} combinations but only {len(trials)} distinct trials; "
                      f"duplicates run once", stacklevel=2)
    check_names_exist(trials)
    return trials


def _describe(varied: dict) -> str:
    return "(" + ", ".join(f"{k}={v!r}" for k, v in varied.items()) + ")" if varied else "(base)"


def check_names_exist(trials: list[Trial]) -> None:
    """Cheap registry checks before anything runs: every robot named exists (gaits, shapes and the
    other choices are fields of the configuration, checked when each trial is built).

    Deeper problems (a beta outside a gait's range, an unreachable stroke) are per-trial errors: the
    sweep records them and goes on.
    """
    from ..robots import get_robot

    for robot in sorted({str(t.config.get("robot")) for t in trials}):
        get_robot(robot)


def trials_from_configs(configs: list[dict]) -> list[Trial]:
    """Resolve a list of (partial) walk-config dicts into trials, as :func:`expand_grid` does."""
    return resolve_trials(configs)[0]


def resolve_trials(configs: list[dict], first_index: int = 0) -> tuple[list[Trial], list[str]]:
    """The distinct trials of a list of (partial) walk-config dicts (indices from ``first_index``)
    and, parallel to ``configs``, each one's trial id (equal configurations share a trial)."""
    if not configs:
        raise CpgaitError("the sweep has zero trials")
    trials, ids, seen = [], [], set()
    for i, c in enumerate(configs):
        try:
            cfg = trial_config(dict(c))
        except (CpgaitError, TypeError) as exc:
            raise CpgaitError(f"trial {i}: {exc}") from None
        tid = trial_id(cfg)
        ids.append(tid)
        if tid not in seen:
            seen.add(tid)
            trials.append(Trial(tid, first_index + len(trials), cfg, dict(c)))
    check_names_exist(trials)
    return trials, ids


def labelled_rows(configs: list[dict], labels: list, rows: list[dict]) -> list[tuple]:
    """``(label, row)`` of each of ``configs`` (with its ``labels``, parallel) whose trial finished
    without an error, from a sweep's ``rows``: equal configurations share one trial
    (:func:`resolve_trials`), so each label reads its trial by id, not by place."""
    by_id = {row["id"]: row for row in rows}
    out = []
    for tid, label in zip(resolve_trials(configs)[1], labels):
        row = by_id.get(tid)
        if row is not None and row["status"] != "error":   # a fall is a result
            out.append((label, row))
    return out


def sweep_rows(name: str, configs: list, out_dir, rosbag: bool = False, **kw) -> list[dict]:
    """:func:`run_sweep` of a reproduction's trial ``configs`` (its definition ``{name: configs}``),
    then every finished trial's row (:meth:`~.store.Store.rows`); ``rosbag``: each trial writes its
    ROS 2 bag (``OUT/rosbags/<trial id>/rosbag``); ``kw``: run_sweep's options."""
    if rosbag:
        from ..pipeline.config import DEFAULT_ROSBAG
        configs = [{**c, "rosbag": DEFAULT_ROSBAG} for c in configs]
    store = run_sweep(configs, out_dir, definition={name: configs}, **kw)
    try:
        return store.rows()
    finally:
        store.close()


def _with_bag_folder(trial: Trial, out_dir) -> dict:
    """The configuration a trial runs with: a ``rosbag`` that is a bare name (``--rosbag`` alone in a
    base configuration) becomes ``OUT/rosbags/<trial id>/<name>``, one bag per trial; an absolute path
    is the trial's own (a second trial with it fails with "exists already")."""
    bag = trial.config.get("rosbag")
    if not bag or Path(bag).is_absolute():
        return trial.config
    folder = Path(out_dir) / "rosbags" / trial.id
    folder.mkdir(parents=True, exist_ok=True)
    target = folder / bag
    if target.exists():   # a bag of a run of this trial that was interrupted before its result was stored
        import shutil
        shutil.rmtree(target)
    return {**trial.config, "rosbag": str(target)}


def run_sweep(trials, out_dir, workers: int | None = None, backend: str = "local", address: str | None = None,
              progress: bool = True, definition: dict | None = None):
    """Run every trial not yet in the store at ``out_dir``; return the :class:`~.store.Store`.

    trials: a list of walk-config dicts (partial ones are completed with the defaults) or of
    :class:`Trial` from :func:`expand_grid`. workers: parallel processes (default ``os.cpu_count()``;
    on Ray, the number of trials in flight). backend: ``"local"`` (process pool) or ``"ray"``
    (``address`` of a running cluster, or a local instance when None). definition: what made the
    trials (for the store's meta table and for the message when a store is refused; default the
    trial list itself).

    Each trial is written to the store by this process as soon as it finishes, so an interruption at
    any moment (Ctrl-C, SIGKILL, power cut) loses at most the running trials, and a re-run with the
    same trials resumes: finished ids are skipped. A store written by a different set of trials is
    refused, and so is a store another sweep is writing at the same time (a writer lock). A Ctrl-C
    stops submitting, terminates the workers and re-raises :class:`KeyboardInterrupt`; the finished
    rows are safe. The returned store is open for reading (``store.rows()``); close it when done.
    """
    from .executors import make_executor
    from .store import Store, creation_interrupted, store_path

    if trials and not isinstance(trials[0], Trial):
        trials = trials_from_configs(list(trials))
    if not trials:
        raise CpgaitError("the sweep has zero trials")
    executor = make_executor(backend, workers, address)    # checks the backend before touching files
    ids = [t.id for t in trials]
    if definition is None:
        definition = {"trials": [t.varied for t in trials]}
    if store_path(out_dir).exists() and not creation_interrupted(store_path(out_dir)):   # refuse before starting Ray
        with Store.read(out_dir) as old:
            old.check_same_sweep(sweep_id(ids), len(ids), definition, out_dir)
    executor.start()    # e.g. connect to the Ray cluster: a bad address fails before the store exists
    try:
        store = Store.open_for_sweep(out_dir, sweep_id(ids), len(ids), definition)
        try:
            _run_missing(store, trials, executor, progress)
        except BaseException:
            store.close()
            raise
    finally:
        executor.close()
    store.release()   # done writing: another process may resume or read it now
    return store


def _run_missing(store, trials: list[Trial], executor, progress: bool) -> None:
    """Run the trials whose ids are not in ``store`` and commit each as it finishes."""
    done = store.done_ids()
    todo = [t for t in trials if t.id not in done]
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(trials), initial=len(trials) - len(todo), unit="trial", desc="sweep",
                   dynamic_ncols=True, file=sys.stderr)
    counts = store.status_counts()
    by_id = {t.id: t for t in trials}
    results = executor.run([(t.id, _with_bag_folder(t, Path(store.path).parent)) for t in todo])
    try:
        for tid, result in results:
            if result["status"] == "interrupted":   # cut short, not a result: it runs again on resume
                continue
            t = by_id[tid]
            store.write(t.id, t.index, t.config, result)
            counts[result["status"]] = counts.get(result["status"], 0) + 1
            if bar is not None:
                bar.set_postfix(dict(sorted(counts.items())), refresh=False)
                bar.update(1)
    finally:
        results.close()   # on Ctrl-C: stop submitting, terminate the workers
        if bar is not None:
            bar.close()
