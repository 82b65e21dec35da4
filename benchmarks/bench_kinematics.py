"""Speed of the leg kinematics (prints numbers; no assertions).

    python benchmarks/bench_kinematics.py
"""

from __future__ import annotations

import timeit

import numpy as np

from cpgait import kinematics as K
from cpgait.robots import get_robot


def per_call_us(fn, number: int) -> float:
    best = min(timeit.repeat(fn, number=number, repeat=5))
    return 1e6 * best / number


def main() -> None:
    rng = np.random.default_rng(0)
    for name in ("quadruped", "hexapod"):
        spec = get_robot(name)
        feet = spec.neutral_feet_body()
        q0 = spec.neutral_q()
        far = feet.copy()
        far[0, 0] += 0.2                                   # one leg out of reach
        traj = feet + rng.uniform(-0.03, 0.03, size=(10_000, spec.n_legs, 3))
        print(f"{name} ({spec.n_legs} legs)")
        print(f"  q_from_foot_body, one step          {per_call_us(lambda: K.q_from_foot_body(spec, feet), 2000):8.1f} us")
        print(f"  q_from_foot_body clamp, 1 leg out   {per_call_us(lambda: K.q_from_foot_body(spec, far, clamp=True), 500):8.1f} us")
        print(f"  foot_body_from_q, one step          {per_call_us(lambda: K.foot_body_from_q(spec, q0), 2000):8.1f} us")
        t = per_call_us(lambda: K.q_from_foot_body(spec, traj), 5)
        print(f"  q_from_foot_body, 10k steps         {t / 1e3:8.2f} ms  ({1e3 * t / 1e4:.0f} ns/step)")
        t = per_call_us(lambda: K.check_reachable(spec, traj), 5)
        print(f"  check_reachable, 10k steps          {t / 1e3:8.2f} ms")


if __name__ == "__main__":
    main()
