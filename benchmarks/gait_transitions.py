"""Crawl -> trot -> crawl in MuJoCo on the built-in quadruped (prints figures; issue 25).

One 30 s walk through the library: 10 s of the crawl (wave, beta 0.85, 0.5 Hz), then
``Walk.change_gait("trot", 0.5)`` with a soft transition and ``Walk.set_frequency(3)``, 10 s of
the trot, then back to the crawl at 0.5 Hz for 10 s; the load feedback ``--sigma`` [rad/s] on
throughout (0: off). Per window: the swing contact (over the foot-times whose sensor window the plan
held, as the metrics count it), the roll and pitch extremes and the speed. The windows of the
switches are the 2 s after the switch to the trot (6 trot cycles) and the 3 s after the switch
back (1.5 crawl cycles).

    python benchmarks/gait_transitions.py [--sigma 2] [--transition 0.5] [--foot-placement 0]
"""

from __future__ import annotations

import argparse

import numpy as np

from cpgait.pipeline.build import build
from cpgait.pipeline.config import WalkConfig, resolve
from cpgait.pipeline.metrics_contact import held_plan
from cpgait.pipeline.walk import Walk, make_backend
from cpgait.stability.geometry import CONTACT_THRESHOLD_N

WINDOWS = ((2.0, 10.0, "crawl"), (10.0, 12.0, "switch to the trot"), (12.0, 20.0, "trot"),
           (20.0, 23.0, "switch back"), (23.0, 30.0, "crawl again"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sigma", type=float, default=2.0, help="load feedback [rad/s], 0 = off")
    ap.add_argument("--transition", type=float, default=0.5, help="soft transition of each switch [s]")
    ap.add_argument("--foot-placement", type=float, default=0.0, metavar="S",
                    help="foot placement gain [s] throughout, 0 = off (the trot's default: the capture-point time)")
    args = ap.parse_args()
    cfg = resolve(WalkConfig(backend="mujoco", gait="wave", beta=0.85, duration_s=30.0, load_feedback=args.sigma,
                             placement_gain_s=args.foot_placement))
    b = build(cfg)
    walk = Walk(b, make_backend(cfg, b.robot))
    walk.start()

    def until(t_s: float) -> None:
        walk.run_to(min(int(round(t_s / cfg.dt)) + 1, walk.n_steps))

    until(10.0)
    walk.change_gait("trot", 0.5, transition_s=args.transition)
    walk.set_frequency(3.0)
    until(20.0)
    walk.change_gait("wave", 0.85, transition_s=args.transition)
    walk.set_frequency(0.5)
    until(30.0)
    a = walk.arrays()
    t, stance, force, pose = a["t"], a["stance"], a["force"], a["body_pose"]
    held = held_plan(stance)
    print(f"load feedback {args.sigma:g} rad/s, foot placement {args.foot_placement:g} s, transitions {args.transition:g} s: "
          f"{'fell at %.2f s' % t[-1] if walk.k < walk.n_steps else 'no fall'}")
    print(f"{'window':<20} {'swing contact %':>16} {'roll max deg':>13} {'pitch max deg':>14} {'speed mm/s':>11}")
    for lo, hi, name in WINDOWS:
        r = (t >= lo) & (t < hi)
        if r.sum() < 2:
            continue
        swing = ~stance[r] & held[r]
        share = np.count_nonzero(swing & (force[r] > CONTACT_THRESHOLD_N)) / max(np.count_nonzero(swing), 1)
        roll, pitch = np.degrees(np.abs(pose[r, 3])).max(), np.degrees(np.abs(pose[r, 4])).max()
        speed = (pose[r, 0][-1] - pose[r, 0][0]) / (t[r][-1] - t[r][0])
        print(f"{name:<20} {100 * share:16.1f} {roll:13.1f} {pitch:14.1f} {1e3 * speed:11.1f}")


if __name__ == "__main__":
    main()
