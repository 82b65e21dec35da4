"""Sweep throughput: trials per minute with 1 and 2 local workers, and the pool's start-up cost.

    python benchmarks/bench_sweep.py [--trials 8] [--duration 60] [--ray]

Each trial is a kinematic walk of ``--duration`` seconds (long enough that the figure is about the
trials, not about starting workers). The start-up cost (the forkserver, which imports cpgait and
loads the numba kernels from the on-disk cache once per process; then forking the workers) is
measured on its own with sweeps of one 0.1 s walk per worker; the timed sweeps after it fork from
the warm forkserver, as every sweep after the first in a process does (a CLI run pays the cold
start-up once, about a second). Target: 2-worker speedup
>= 1.7x on a 2-core machine.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from cpgait.experiments.executors import run_trial
from cpgait.experiments.sweep import expand_grid, run_sweep
from cpgait.pipeline.config import WalkConfig


def timed_sweep(trials, workers: int, backend: str = "local") -> tuple[float, float, float]:
    """(elapsed [s], median per-trial wall time [s], sum of the trials' wall times [s]) of a sweep
    into a fresh store."""
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        store = run_sweep(trials, Path(d) / "s", workers=workers, backend=backend, progress=False)
        dt = time.perf_counter() - t0
        counts = store.status_counts()
        walls = [r["wall_s"] for r in store.rows()]
        store.close()
    if counts.get("ok", 0) != len(trials):
        raise SystemExit(f"not every trial ran ok: {counts}")
    return dt, statistics.median(walls), sum(walls)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=12)
    ap.add_argument("--duration", type=float, default=60.0, help="walk seconds per trial")
    ap.add_argument("--repeats", type=int, default=2, help="timings per worker count (the best is kept)")
    ap.add_argument("--ray", action="store_true", help="also time the Ray backend (2 workers)")
    args = ap.parse_args()

    load = os.getloadavg()[0]
    print(f"CPUs: {os.cpu_count()}, load average (1 min) before: {load:.2f}"
          + ("  -- the machine is busy: the speedup below is understated" if load > 0.5 else ""))
    r = run_trial(WalkConfig(duration_s=args.duration).to_dict())
    r2 = run_trial(WalkConfig(duration_s=args.duration, seed=1).to_dict())
    print(f"one {args.duration:g} s kinematic trial in this process: first {r['wall_s']:.2f} s "
          f"(imports, kernel loads), then {r2['wall_s']:.2f} s")

    for w, what in ((1, "cold: starts the forkserver, which imports cpgait and loads the kernels once per process"),
                    (2, "warm: forks 2 workers from the running forkserver")):
        start, _, _ = timed_sweep(expand_grid({"duration_s": 0.1}, {"seed": list(range(w))}), w)
        print(f"pool start-up, {w} worker(s): {start:.2f} s (one 0.1 s trial per worker; {what})")

    trials = expand_grid({"duration_s": args.duration}, {"seed": list(range(args.trials))})
    best = {1: (float("inf"), 0.0, 0.0), 2: (float("inf"), 0.0, 0.0)}
    for rep in range(args.repeats):   # interleaved, best of: other load on the machine only slows a run down
        for w in (1, 2):
            best[w] = min(best[w], timed_sweep(trials, w))
    for w in (1, 2):
        dt, per, busy = best[w]
        print(f"{w} worker(s): {args.trials} trials of {args.duration:g} s in {dt:.2f} s = "
              f"{60 * args.trials / dt:.1f} trials/min (median trial {per:.2f} s, trials in flight on "
              f"average {busy / dt:.2f}; best of {args.repeats})")
    print(f"2-worker speedup: {best[1][0] / best[2][0]:.2f}x (target >= 1.7x)")
    print(f"  median trial time with 2 workers / with 1: {best[2][1] / best[1][1]:.2f} "
          f"(1.0 on an idle machine; more means the workers competed for CPU with other processes)")
    if args.ray:
        tr, per, _ = timed_sweep(trials, 2, backend="ray")
        print(f"ray, 2 workers (incl. starting a local Ray instance): {tr:.2f} s = "
              f"{60 * args.trials / tr:.1f} trials/min (median trial {per:.2f} s)")


if __name__ == "__main__":
    main()
