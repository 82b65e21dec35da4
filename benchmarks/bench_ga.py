"""GA generations per second (population 200) and the wall time of ``cpgait reproduce table1``.

Prints figures; asserts nothing. Run:

    /tmp/venv/bin/python benchmarks/bench_ga.py            # both
    /tmp/venv/bin/python benchmarks/bench_ga.py --ga-only
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from cpgait.temporal import ga


def bench_generations(target_hz: float, generations: int = 10) -> float:
    """Seconds per generation at population 200 (tolerance 0 so no early stop)."""
    cfg = ga.GAConfig(population=200, generations=generations, tolerance=1e-9, seed=0)
    rng = np.random.default_rng(0)
    genes = ga.initial_population(rng, 200, ga.GABounds())
    ga.evaluate(genes[:4], target_hz, ga.GABounds(), cfg)  # warm-up
    t0 = time.perf_counter()
    res = ga.run_ga(target_hz, cfg)
    return (time.perf_counter() - t0) / (res.generations + 1)


def main() -> None:
    print("GA, 2-neuron CTRNN, population 200 (one batched RK4 evaluation per generation)")
    for f in (0.5, 1.0, 2.0):
        s = bench_generations(f)
        print(f"  target {f:3.1f} Hz: {1 / s:6.2f} generations/s ({1e3 * s:6.1f} ms/generation)")
    t0 = time.perf_counter()
    res = ga.run_ga(1.0, ga.GAConfig(seed=0))
    print(f"  synthesis at 1 Hz, seed 0: {res.generations} generations, {time.perf_counter() - t0:.2f} s, "
          f"measured {res.frequency_hz:.4f} Hz")
    if "--ga-only" in sys.argv:
        return
    from cpgait.experiments import table1
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        rec = table1.run(Path(d), quick=False)
        wall = time.perf_counter() - t0
    train_s = sum(r["seconds"] * r["seeds"] for r in rec["networks"])
    print(f"reproduce table1 (full size: NN1-NN5, 3 seeds each, 48M iterations): {wall:.1f} s wall "
          f"(target <= 120 s), of which ~{train_s:.1f} s training")


if __name__ == "__main__":
    main()
