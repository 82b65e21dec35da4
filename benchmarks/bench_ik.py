"""Cost and accuracy of the generic leg's damped least-squares IK against the closed forms (issue 16;
prints numbers, no assertions).

    PYTHONPATH=src python benchmarks/bench_ik.py

Robots: ``tests/models/tilt6.xml`` imported (a hexapod with coxa axes tilted 25 deg: generic legs)
and the built-in hexapod (yaw-pitch-pitch, closed form). The foot targets are a kinematic walk's
planned feet (20 s at 50 Hz, the default wave gait), solved leg by leg and step by step as the step
loop solves them: :func:`cpgait.kinematics.ik_leg_into` warm-started from the leg's angles of the
step before (generic) or in closed form, and the step loop's analytic fast path of the closed form
(``feet_ik``). Round trips: random joint angles in the joint box -> foot -> IK -> foot, warm-started
a control step's motion away (up to 0.05 rad a joint, the step loop's cap) and from the neutral
stance (the numpy API's cap).
"""

from __future__ import annotations

import sys
import tempfile
import timeit
from pathlib import Path

import numpy as np
from numba import njit

from cpgait import kinematics as K
from cpgait.cli import main as cli
from cpgait.kinematics.frames import _hip_from_body
from cpgait.kinematics.limits import _branch_limits
from cpgait.pipeline.config import WalkConfig, resolve
from cpgait.pipeline.walk import run_walk
from cpgait.robots import get_robot, load_robot_toml
from cpgait.spatial._parametric_kernel import feet_ik

MODEL = Path(__file__).resolve().parents[1] / "tests" / "models" / "tilt6.xml"


@njit(cache=True)
def _walk_ik(frames, c, feet, q, bad, max_iter):
    """Every step ``feet (T, N, 3)`` [m, body], every leg, warm from ``q (N, 3)``; ``bad (T, N)``."""
    for k in range(feet.shape[0]):
        for i in range(feet.shape[1]):
            hx, hy, hz = _hip_from_body(frames, i, feet[k, i, 0], feet[k, i, 1], feet[k, i, 2])
            b, _m = K.ik_leg_into(frames, i, hx, hy, hz, c, q[i], max_iter)
            bad[k, i] = b


@njit(cache=True)
def _walk_exact(frames, c, feet, q, bad):
    """The closed form's exact IK called directly (``ik_hip_into``, no topology dispatch)."""
    for k in range(feet.shape[0]):
        for i in range(feet.shape[1]):
            hx, hy, hz = _hip_from_body(frames, i, feet[k, i, 0], feet[k, i, 1], feet[k, i, 2])
            b, _m = K.ik_hip_into(hx, hy, hz, c, q[i])
            bad[k, i] = b


@njit(cache=True)
def _walk_fast(feet, mount, yc, ys, topology, lengths, lo, hi, knee_up, reach_tol, limit_tol, q, ok):
    for k in range(feet.shape[0]):
        feet_ik(feet[k], mount, yc, ys, topology, lengths, lo, hi, knee_up, reach_tol, limit_tol, q, ok)


def _best_ns(fn, n_solves: int) -> float:
    return 1e9 * min(timeit.repeat(fn, number=1, repeat=7)) / n_solves


def _planned_feet(robot_ref):
    a = run_walk(resolve(WalkConfig(robot=robot_ref, duration_s=20.0))).arrays
    return np.ascontiguousarray(a["feet_body"]), a["q"]


def _walk_figures(name, spec, feet, q_plan):
    frames, c = K.leg_frames(spec), K.ik_consts(spec.leg)
    steps, n = feet.shape[:2]
    q0 = spec.neutral_q()
    q = q0.copy()
    bad = np.zeros((steps, n), dtype=np.bool_)
    _walk_ik(frames, c, feet[:2], q, bad[:2], K.DLS_MAX_ITER)   # compile

    def run():
        q[:] = q0
        _walk_ik(frames, c, feet, q, bad, K.DLS_MAX_ITER)

    t = _best_ns(run, steps * n)
    q_all = np.empty(feet.shape)
    q[:] = q0
    for k in range(steps):                      # the same solve, keeping every step's angles
        _walk_ik(frames, c, feet[k:k + 1], q, bad[k:k + 1], K.DLS_MAX_ITER)
        q_all[k] = q
    err = np.linalg.norm(K.foot_body_from_q(spec, q_all) - feet, axis=-1)
    print(f"{name}: {steps} steps x {n} legs of a walk's planned feet")
    print(f"  ik_leg_into, as the step loop      {t:8.1f} ns per leg per step  "
          f"(foot error mean {1e9 * err.mean():.2f} nm, max {1e9 * err.max():.2f} nm, {int(bad.sum())} misses)")
    if spec.leg.topology == "generic":
        for cap in (1, 2, 3, 4, 6):
            q[:] = q0
            _walk_ik(frames, c, feet, q, bad, cap)
            print(f"    with at most {cap} iteration(s): {100 * bad.mean():6.2f} % of the solves short of 1e-9 m")
    else:
        lo, hi = _branch_limits(spec.leg, spec.leg.knee)
        xyz, yaw = spec.mounts()
        args = (np.ascontiguousarray(xyz), np.cos(yaw), np.sin(yaw), K.topology_code(spec.leg),
                np.array([spec.leg.coxa_m, spec.leg.femur_m, spec.leg.tibia_m]), lo, hi, spec.leg.knee == "up",
                K.REACH_TOL_M, K.LIMIT_TOL_RAD)
        _walk_exact(frames, c, feet[:2], q, bad[:2])
        t = _best_ns(lambda: _walk_exact(frames, c, feet, q, bad), steps * n)
        print(f"  ik_hip_into, no dispatch           {t:8.1f} ns per leg per step")
        qf, ok = np.empty((n, 3)), np.empty(n, dtype=np.bool_)
        _walk_fast(feet[:2], *args, qf, ok)
        t = _best_ns(lambda: _walk_fast(feet, *args, qf, ok), steps * n)
        print(f"  feet_ik, the loop's analytic path  {t:8.1f} ns per leg per step")


def _round_trips(spec):
    frames, c = K.leg_frames(spec), K.ik_consts(spec.leg)
    rng = np.random.default_rng(16)
    q = rng.uniform(spec.leg.lower_rad, spec.leg.upper_rad, size=(10_000, spec.n_legs, 3))
    feet = K.foot_body_from_q(spec, q)
    start = np.clip(q + rng.uniform(-0.05, 0.05, q.shape), spec.leg.lower_rad, spec.leg.upper_rad)
    q_warm = start.copy()
    bad = np.zeros(q.shape[:2], dtype=np.bool_)
    for k in range(q.shape[0]):
        _walk_ik(frames, c, feet[k:k + 1], q_warm[k], bad[k:k + 1], K.DLS_MAX_ITER)
    warm = np.linalg.norm(K.foot_body_from_q(spec, q_warm) - feet, axis=-1)
    q_cold, clamped = K.q_from_foot_body(spec, feet, clamp=True)
    cold = np.linalg.norm(K.foot_body_from_q(spec, q_cold) - feet, axis=-1)
    n = q[..., 0].size
    print(f"  round trip FK(IK(FK(q))) - FK(q), {n} random reachable feet:")
    print(f"    warm (start <= 0.05 rad away, <= {K.DLS_MAX_ITER} it.)  mean {1e9 * warm.mean():.3f} nm, "
          f"max {1e9 * warm.max():.3f} nm, {int(bad.sum())} short of 1e-9 m")
    print(f"    from the neutral stance (<= {K.DLS_COLD_ITER} it.)  mean {1e9 * cold.mean():.3f} nm, "
          f"max {1e9 * cold.max():.3f} nm, {int(clamped.sum())} short of 1e-9 m")


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        toml = Path(tmp) / "tilt6.toml"
        if cli(["robots", "--import", str(MODEL), "--out", str(toml)]) != 0:
            sys.exit("import of tilt6.xml failed")
        tilt6 = load_robot_toml(toml)
        feet, q_plan = _planned_feet(str(toml))
        _walk_figures("tilt6, generic (damped least squares)", tilt6, feet, q_plan)
        _round_trips(tilt6)
    hexapod = get_robot("hexapod")
    feet, q_plan = _planned_feet("hexapod")
    _walk_figures("hexapod, yaw-pitch-pitch (closed form)", hexapod, feet, q_plan)


if __name__ == "__main__":
    main()
