"""Speed of the leg kinematics (prints numbers; no assertions).

    python benchmarks/bench_kinematics.py
"""

from __future__ import annotations

import timeit

import numpy as np

from cpgait import kinematics as K
from cpgait.robots import LegSpec, get_robot


def mammal_quadruped():
    """A roll-pitch-pitch quadruped with dog12's legs (tests/models/dog12.xml: 40/200/200 mm, knees
    back), built directly (no MuJoCo) for the roll topology's timings; None on a cpgait without it."""
    if "topology" not in LegSpec.__dataclass_fields__:
        return None
    leg = LegSpec(coxa_m=0.04, femur_m=0.2, tibia_m=0.2, lower_rad=(-0.6, -1.6, 0.3), upper_rad=(0.6, 1.6, 2.7),
                  knee="down", topology="roll-pitch-pitch")
    base = get_robot("quadruped")
    return base.replace(name="mammal", leg=leg, mount_xyz_m=((0.2, 0.1, 0), (0.2, -0.1, 0), (-0.2, 0.1, 0),
                                                             (-0.2, -0.1, 0)),
                        mount_yaw_rad=(0.0,) * 4, stance_height_m=0.3, foot_reach_m=0.0, body_thickness_m=0.1)


def per_call_us(fn, number: int) -> float:
    best = min(timeit.repeat(fn, number=number, repeat=5))
    return 1e6 * best / number


def main() -> None:
    rng = np.random.default_rng(0)
    robots = [get_robot("quadruped"), get_robot("hexapod"), mammal_quadruped()]
    for spec in [r for r in robots if r is not None]:
        name = f"{spec.name}, {getattr(spec.leg, 'topology', 'yaw-pitch-pitch')}"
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
        q = K.q_from_foot_body(spec, traj)
        err = np.abs(K.foot_body_from_q(spec, q) - traj).max()
        print(f"  round trip FK(IK(p)) - p, 10k steps {1e9 * err:8.2f} nm (max)")


if __name__ == "__main__":
    main()
