"""``cpgait sweep GRID.toml --out DIR``: run a grid of walks in parallel into a resumable results store.

    cpgait sweep examples/sweep_small.toml --out results/small            # local pool, all CPUs
    cpgait sweep grid.toml --out results/big --backend ray --address auto  # a running Ray cluster

The grid file has a ``[base]`` table of fixed walk parameters and a ``[grid]`` table of lists
(:mod:`cpgait.experiments.sweep`). Every finished trial is committed to ``DIR/results.sqlite`` at
once; running the same command again after an interruption (Ctrl-C, a kill, a reboot) runs only the
trials that are missing. A store made by a different grid is refused. ``cpgait results DIR`` prints
the table.
"""

from __future__ import annotations

import os
import sys
import time
import warnings
from pathlib import Path

from ..errors import CpgaitError, WriteError, check_int
from .common import add_executor_arguments, add_set_argument, holds_finished_trials, output_folder, parse_sets

NAME = "sweep"
HELP = "run a grid of walks in parallel (local processes or Ray) into a resumable results store"


def add_arguments(p) -> None:
    p.add_argument("grid", metavar="GRID.toml", help="sweep file: [base] fixed walk parameters, [grid] lists to combine, "
                   "optional [[case]] tables (each case x the grid)")
    p.add_argument("--out", required=True, metavar="DIR", help="results folder (re-run the same command to resume)")
    add_executor_arguments(p, "trials")
    add_set_argument(p, "sweep file")
    p.add_argument("--force", action="store_true", help="discard whatever is in --out and start over")
    p.add_argument("--dry-run", action="store_true", help="list the trials and exit without running anything")
    p.add_argument("--max-trials", type=int, default=None, metavar="N",
                   help="refuse a grid of more trials than N (default 20000); a sweep of more than 2000 "
                        "starts with a warning giving its estimated time")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no summary")


def run(args) -> int:
    from ..experiments.executors import make_executor
    from ..experiments.store import STORE_FILE, Store
    from ..experiments.sweep import MAX_TRIALS, WARN_TRIALS, estimated_seconds, expand_grid, load_sweep_file, run_sweep

    max_trials = MAX_TRIALS if args.max_trials is None else check_int("max_trials", args.max_trials, lo=1)
    base, grid, cases = load_sweep_file(args.grid)
    base = {**base, **parse_sets(args.set_values)}
    trials = expand_grid(base, grid, cases, source=args.grid, max_trials=max_trials)   # all validated first
    make_executor(args.backend, args.workers, args.address)
    if len(trials) > WARN_TRIALS and not args.dry_run:
        workers = args.workers or os.cpu_count() or 1
        hours = estimated_seconds(trials, workers) / 3600
        warnings.warn(f"{len(trials):,} trials on {workers} workers: roughly {hours:.2g} h (nominal rates); "
                      f"Ctrl-C stops it and the same command resumes", stacklevel=1)
    if args.dry_run:
        for t in trials:
            print(f"{t.id}  " + " ".join(f"{k}={v}" for k, v in t.varied.items()))
        print(f"{len(trials)} trials")
        return 0
    # --force: a fresh store in a temporary sibling that replaces the old folder once a trial has finished;
    # otherwise the store is written in place (it is the resume state)
    out = output_folder(args.out, args.force, in_place=not args.force, worth_keeping=holds_finished_trials,
                        replace_partial=True)
    done_before = 0
    if not args.force and (out.path / STORE_FILE).exists():
        with Store.read(out.path) as s:
            done_before = len(s)
    definition = {"base": base, "grid": grid, **({"case": cases} if cases is not None else {})}
    t0 = time.perf_counter()
    try:
        with out as work:
            try:
                store = run_sweep(trials, work, workers=args.workers, backend=args.backend, address=args.address,
                                  progress=not args.quiet, definition=definition)
            except CpgaitError as exc:
                if "refusing to mix" in str(exc) or "no results store" in str(exc):
                    raise CpgaitError(f"{exc} (or pass --force to discard what is there)") from None
                raise
            with store:
                counts = store.status_counts()
                errors = [r for r in store.rows() if r["status"] == "error"]
    except (KeyboardInterrupt, WriteError) as exc:
        what = f"error: {exc}" if isinstance(exc, WriteError) else "interrupted"
        print(f"cpgait sweep: {what}; {_kept(out, len(trials), args.force)}", file=sys.stderr)
        return getattr(exc, "exit_status", 130)
    out = out.path
    if not args.quiet:
        ran = len(trials) - done_before
        resumed = f" ({done_before} were already done)" if done_before else ""
        status = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
        print(f"sweep: {len(trials)} trials{resumed}, ran {ran} in {time.perf_counter() - t0:.1f} s: {status} "
              f"-> {out / STORE_FILE}; 'cpgait results {out}' prints the table")
    for r in errors[:3]:
        print(f"cpgait sweep: warning: trial {r['id']} failed: {r['error']}", file=sys.stderr)
    if len(errors) > 3:
        print(f"cpgait sweep: warning: {len(errors) - 3} more trials failed ('cpgait results {out}' lists them)",
              file=sys.stderr)
    return 0


def _kept(out, n_trials: int, force: bool) -> str:
    """Where the finished trials of a stopped sweep are, for its one-line message."""
    from ..experiments.store import STORE_FILE, Store
    if out.kept is None:
        return "no trial had finished: nothing was kept" + (f"; the old {str(out.path)!r} is untouched" if force else "")
    with Store.read(out.kept) as s:
        n = len(s)
    if out.kept != out.path:   # --force, and the new folder could not replace the old one
        return f"{n} of {n_trials} trials are safe in {out.kept / STORE_FILE}; the old {str(out.path)!r} is untouched"
    return f"{n} of {n_trials} trials are safe in {out.path / STORE_FILE}; run the same command again to resume"
