"""Per-step cost of the stability geometry and the PI step; prints microseconds, asserts nothing.

    python benchmarks/bench_stability.py [--steps 100000] [--calls 20000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from cpgait.stability import geometry as st
from cpgait.stability.pi import PIParams, pi_step


def _per_call_us(fn, n: int) -> float:
    fn()
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n * 1e6


def _per_row_us(fn, rows: int) -> float:
    t0 = time.perf_counter()
    fn()
    return (time.perf_counter() - t0) / rows * 1e6


def _walking_feet(rng, lead, n_legs):
    """Feet near a rectangular stance pattern, and random support masks (about 3/4 of legs down)."""
    rows = np.arange(n_legs // 2)
    base = np.stack([np.repeat(0.15 - 0.3 * rows / max(len(rows) - 1, 1), 2),
                     np.tile([0.12, -0.12], len(rows))], axis=-1)
    feet = base + rng.normal(scale=0.02, size=lead + (n_legs, 2))
    mask = rng.random(lead + (n_legs,)) < 0.75
    return feet, mask


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100_000, help="length of the time series")
    ap.add_argument("--calls", type=int, default=20_000, help="repetitions of each single-step call")
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    n = args.calls

    print("single step (us per call)")
    for n_legs in (4, 6):
        feet, mask = _walking_feet(rng, (), n_legs)
        mask[:3] = True
        forces = rng.uniform(1.0, 10.0, n_legs) * mask
        point = rng.normal(scale=0.02, size=2)
        poly = st.support_polygon(feet, mask)
        rows = {
            "support_polygon": lambda: st.support_polygon(feet, mask),
            "static_stability_margin": lambda: st.static_stability_margin(point, poly),
            "polygon + margin": lambda: st.static_stability_margin(
                point, st.support_polygon(feet, mask)),
            "ssm_series (one step)": lambda: st.ssm_series(point, feet, mask),
            "longitudinal_stability_margin": lambda: st.longitudinal_stability_margin(point, poly),
            "best_margin": lambda: st.best_margin(poly),
        }
        for kind in ("bfp", "ac", "cc"):
            rows[f"pcrg_reference({kind!r})"] = lambda kind=kind: st.pcrg_reference(kind, feet, forces)
        for name, fn in rows.items():
            print(f"  {n_legs} legs  {name:32s} {_per_call_us(fn, n):8.2f}")

    params = PIParams(kp=0.5, ki=2.0, out_min=-0.02, out_max=0.02, dt=0.01)
    integral, err = np.zeros(2), np.array([0.003, -0.001])
    print(f"  pi_step, shape (2,)                   {_per_call_us(lambda: pi_step(params, integral, err), n):8.2f}")

    T = args.steps
    print(f"\nvectorised over T = {T} steps, 6 legs (us per step)")
    feet, mask = _walking_feet(rng, (T,), 6)
    forces = rng.uniform(1.0, 10.0, (T, 6)) * mask
    points = rng.normal(scale=0.02, size=(T, 2))
    print(f"  ssm_series                            {_per_row_us(lambda: st.ssm_series(points, feet, mask), T):8.3f}")
    print(f"  best_margin_series                    {_per_row_us(lambda: st.best_margin_series(feet, mask), T):8.3f}")
    for kind in ("bfp", "ac", "cc"):
        us = _per_row_us(lambda: st.pcrg_reference_batch(kind, feet, forces), T)
        print(f"  pcrg_reference_batch({kind!r:5})           {us:8.3f}")
    ints, errs = np.zeros((T, 2)), rng.normal(scale=0.01, size=(T, 2))
    print(f"  pi_step, shape ({T}, 2)            {_per_row_us(lambda: pi_step(params, ints, errs), T):8.3f}")


if __name__ == "__main__":
    main()
