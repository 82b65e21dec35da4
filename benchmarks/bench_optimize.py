"""``cpgait optimize`` throughput and overhead (prints figures, asserts nothing).

    python benchmarks/bench_optimize.py [--budget 48] [--duration 10] [--walk mujoco|kinematic]

(1) Evaluations per minute of a search (quadruped, 4 searched fields, ``--duration`` s walks on
``--walk``, MuJoCo by default as the examples) with 1 and 2 local workers, each into a fresh folder
after a warm-up, best of 2 interleaved runs, and the speedup (target >= 1.7 x on this project's
2-core machine). (2) The optimiser's own cost per generation, of CMA-ES and of NSGA-II (a Pareto
search of speed against margin, the same space): the search's ask and tell and the state file
written twice (what :func:`cpgait.experiments.optimize.optimize` does per generation besides running
the walks), against the wall time of one evaluation.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from cpgait.experiments.optimize import CmaSearch, _save_state, optimize
from cpgait.experiments.pareto import Nsga2Search
from cpgait.experiments.search_space import load_space

SPACE = {
    "base": {"robot": "quadruped", "backend": "kinematic", "duration_s": 10.0},
    "space": {"frequency_hz": [0.3, 1.5], "stroke_mm": [20.0, 90.0], "step_height_mm": [15.0, 45.0],
              "beta": [0.8, 0.95]},
    "objective": {"maximize": "speed_mps"},
    "constraint": [{"metric": "ssm_min_mm", "op": ">=", "value": 5.0}],
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=int, default=48)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--walk", default="mujoco", choices=("mujoco", "kinematic"))
    args = ap.parse_args()
    spec = {**SPACE, "base": {**SPACE["base"], "duration_s": args.duration, "backend": args.walk}}
    space = load_space(spec, "bench")
    with tempfile.TemporaryDirectory() as tmp:   # warm-up: the compiled step loop loaded, the pool's first start
        optimize(space, Path(tmp) / "warm", budget=8, workers=2, progress=False)
    rates = {1: 0.0, 2: 0.0}
    walls = {}
    for _repeat in range(2):   # interleaved, the best kept: other load on the machine only slows a run down
        for workers in (1, 2):
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                rec = optimize(space, Path(tmp) / "opt", budget=args.budget, workers=workers, progress=False)
                wall = time.perf_counter() - t0
            if rec["evaluations"] / wall * 60 > rates[workers]:
                rates[workers], walls[workers] = rec["evaluations"] / wall * 60, wall
    per_eval = walls[1] / args.budget
    for workers in (1, 2):
        print(f"{workers} worker(s): {args.budget} evaluations of {args.duration:g} s {args.walk} walks in "
              f"{walls[workers]:.1f} s: {rates[workers]:.0f} evaluations/min (best of 2)")
    print(f"speedup 2 / 1 workers: {rates[2] / rates[1]:.2f} x (target >= 1.7)")

    pareto = load_space({**spec, "objective": {"maximize": ["speed_mps", "ssm_mean_mm"]}}, "bench")
    for name, search in (("CMA-ES", CmaSearch.new(space, 0, 8)), ("NSGA-II", Nsga2Search.new(pareto, 0, 8))):
        with tempfile.TemporaryDirectory() as tmp:
            state = Path(tmp) / "state.pkl"
            times = []
            for _ in range(30):
                t0 = time.perf_counter()
                x = search.ask()
                _save_state(state, {"es": search, "pending": x})
                a, b = (np.asarray(x) - 0.3) ** 2, (np.asarray(x) - 0.7) ** 2   # two conflicting made-up objectives
                search.tell(x, [{"loss": float(np.sum(ai)), "objectives": [-float(np.sum(ai)), -float(np.sum(bi))],
                                 "violation": 0.0} for ai, bi in zip(a, b)])
                _save_state(state, {"es": search, "pending": None})
                times.append(time.perf_counter() - t0)
        gen = float(np.median(times))
        print(f"{name} overhead per generation (ask, tell, state saved twice; popsize {len(x)}): "
              f"{gen * 1e3:.1f} ms median, {gen / per_eval:.3f} of one evaluation ({per_eval:.2f} s on 1 worker)")


if __name__ == "__main__":
    main()
