"""MuJoCo backend speed: bare stepping vs the closed loop, and video rendering (prints figures).

For each robot: (1) the bare MuJoCo stepping speed of the same model (the default flat-ground model of
:mod:`cpgait.robots.mjcf`) holding constant controls (the home pose), (2) the closed-loop walk at the
default control rate (50 Hz, 10 physics steps per control step: controller, servo commands, sensing,
trace; the one step loop of :mod:`cpgait.pipeline.step`), without a stability loop, with BFP (the
default; reference preview and leg admittance included), with the sway reference, and with each kind
of sensory feedback (``load``, ``attitude``, ``placement``, ``fb_all``: :mod:`cpgait.temporal.feedback`), as real-time
factors (simulated s / wall s), best of ``--repeats`` interleaved timings, and their ratio (target:
>= 0.7 with a stability loop). The loop RTF
excludes building the model and the controller (the bare figure excludes building the model) and
includes the run's metrics; the whole-run RTF includes everything. The replay RTF is the physics
alone of the same walk (its servo references stepped open loop): walking costs MuJoCo more than
standing (contacts made and broken, sliding feet), so loop / replay is the controller's own share.
"controller us" is the wall time per control step of the same run with the physics steps removed,
"share" that time over the replay's physics time per period (the issue's "the controller costs at
most a fifth of the physics").
Then the frames per second of the offscreen video (640 x 480, EGL), rendering plus encoding.

    python benchmarks/bench_mujoco.py [--duration 20] [--repeats 3] [--video-seconds 4]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

from cpgait.backends.mujoco.backend import MujocoBackend, mujoco
from cpgait.robots import get_robot
from cpgait.pipeline.build import build
from cpgait.pipeline.config import WalkConfig, resolve
from cpgait.pipeline.walk import make_backend, run_walk

GAITS = {"quadruped": 0.75, "hexapod": 0.5}


def bare_rtf(robot: str, seconds: float) -> float:
    be = MujocoBackend(get_robot(robot), 0.01)
    m, d = be.model, be.data
    mujoco.mj_resetDataKeyframe(m, d, 0)
    n = int(round(seconds / m.opt.timestep))
    mujoco.mj_step(m, d, nstep=100)   # warm-up
    t0 = time.perf_counter()
    mujoco.mj_step(m, d, nstep=n)
    return seconds / (time.perf_counter() - t0)


def _walk_parts(cfg):
    cfg = resolve(cfg)
    built = build(cfg)
    return cfg, built, make_backend(cfg, built.robot)


def loop_rtf(cfg) -> tuple[float, float, float]:
    """Real-time factors of the closed-loop walk of ``cfg``: (run with the model and the stages built
    beforehand, as the bare stepping's model is; the whole ``run_walk`` including building them;
    the physics alone: the same model replaying the walk's servo references open loop)."""
    run_walk(cfg.replace(duration_s=1.0))   # warm-up (numba compilation, caches)
    cfg, built, backend = _walk_parts(cfg)
    t0 = time.perf_counter()
    res = run_walk(cfg, backend=backend, built=built)
    wall = time.perf_counter() - t0
    assert res.metrics["stop_reason"] == "completed", res.metrics.get("stop")
    t0 = time.perf_counter()
    run_walk(cfg)
    whole = time.perf_counter() - t0
    return cfg.duration_s / wall, cfg.duration_s / whole, replay_rtf(res.arrays["q"], backend)


def controller_us(cfg) -> float:
    """Wall time per control step [us] of the same closed-loop walk with the physics steps removed
    (``n_substeps = 0``: the model stands still; controller, sensing, stability loop, trace and the
    run's metrics run as usual): the controller's own cost."""
    cfg, built, backend = _walk_parts(cfg)
    backend.plant = backend.plant._replace(mujoco=backend.plant.mujoco._replace(n_substeps=0))
    t0 = time.perf_counter()
    res = run_walk(cfg, backend=backend, built=built)
    return (time.perf_counter() - t0) / (len(res.arrays["t"]) - 1) * 1e6


def replay_rtf(q_refs, backend) -> float:
    """Real-time factor of stepping ``backend``'s model through the references ``q_refs`` (K, N, 3)
    [rad], one control period each, with nothing else per period (the planned references: the leg
    admittance's small height offsets are not replayed)."""
    m, d = backend.model, backend.data
    backend.start(q_refs[0])
    refs = q_refs.reshape(len(q_refs), -1)
    n = backend.n_substeps
    t0 = time.perf_counter()
    for q in refs[1:]:
        d.ctrl[:] = q
        mujoco.mj_step(m, d, nstep=n)
    return (len(refs) - 1) * backend.dt / (time.perf_counter() - t0)


def video_fps(robot: str, seconds: float) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        cfg = WalkConfig(robot=robot, beta=GAITS[robot], backend="mujoco", duration_s=seconds,
                         video=os.path.join(tmp, "v.mp4"))
        m = run_walk(cfg).metrics
        return m["video_render_fps"]


def ffnn_weights(robot: str, folder: str) -> str:
    """A small Model 2 network for ``robot`` (trained in a few seconds; its quality does not matter here)."""
    from cpgait.cli import main as cli
    path = os.path.join(folder, f"{robot}.npz")
    rc = cli(["train", "--robot", robot, "--input", "acpo", "--input-norm", "unit", "--shape", "bezier",
              "--method", "online", "--hidden", "18", "--iterations", "200000", "--seed", "0", "--out", path,
              "--no-progress"])
    assert rc == 0
    return path


#: The walks measured: no stability loop, the default (the BFP loop), cpgait's sway reference (its
#: plan at build time included in the whole-run figure), and the sources and the spatial stage that
#: used to run in a slower Python step (the issue's list), all with the default loop.
VARIANTS = {
    "none": {"pcrg": "none"},
    "bfp": {},
    "sway": {"pcrg": "sway"},
    "ctrnn": {"temporal": "ctrnn"},
    "uv": {"temporal": "uv"},
    "ffnn": {"spatial": "ffnn"},
    "load": {"load_feedback": 2.0},           # the sensory feedback kinds (issue 25), each on the BFP walk
    "attitude": {"attitude_reflex": 0.5},
    "placement": {"placement_gain_s": 0.2},
    "fb_all": {"load_feedback": 2.0, "attitude_reflex": 0.5, "placement_gain_s": 0.2},
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds per measurement")
    ap.add_argument("--repeats", type=int, default=3, help="interleaved timings of each figure (the best is kept)")
    ap.add_argument("--video-seconds", type=float, default=4.0, help="simulated seconds of each video figure "
                    "(0: no video figures)")
    args = ap.parse_args()
    if not 0.0 < args.duration <= 600.0:
        ap.error(f"--duration {args.duration:g}: must be in (0, 600] s")
    if not 1 <= args.repeats <= 100:
        ap.error(f"--repeats {args.repeats}: must be in [1, 100]")
    if not 0.0 <= args.video_seconds <= 600.0:
        ap.error(f"--video-seconds {args.video_seconds:g}: must be in [0, 600] s (0: no video figures)")
    print(f"MuJoCo {mujoco.__version__}, MUJOCO_GL={os.environ.get('MUJOCO_GL')}, timestep 2 ms, control 50 Hz, "
          f"load average before {os.getloadavg()[0]:.2f}; best of {args.repeats}")
    print(f"{'robot':<10} {'walk':<8} {'bare RTF':>9} {'loop RTF':>9} {'ratio':>6} {'whole-run RTF':>14} "
          f"{'replay RTF':>11} {'loop/replay':>12} {'controller us':>14} {'share':>6}")
    with tempfile.TemporaryDirectory() as tmp:
        for robot in GAITS:
            weights = ffnn_weights(robot, tmp)
            cfgs = {}
            for name, kw in VARIANTS.items():
                kw = {**kw, "weights_file": weights} if kw.get("spatial") == "ffnn" else kw
                cfgs[name] = WalkConfig(robot=robot, beta=GAITS[robot], backend="mujoco", duration_s=args.duration,
                                        settle_s=0.0, **kw)
            bare = 0.0
            best = {name: (0.0, 0.0, 0.0) for name in cfgs}
            ctl = {name: float("inf") for name in cfgs}
            for _ in range(args.repeats):   # interleaved: other load on the machine only slows a run down
                bare = max(bare, bare_rtf(robot, args.duration))
                for name, cfg in cfgs.items():
                    best[name] = tuple(max(a, b) for a, b in zip(best[name], loop_rtf(cfg)))
                    ctl[name] = min(ctl[name], controller_us(cfg))
            for name in cfgs:
                loop, whole, replay = best[name]
                physics_us = 0.02 / replay * 1e6   # one 20 ms control period of the walk's physics
                print(f"{robot:<10} {name:<8} {bare:9.1f} {loop:9.1f} {loop / bare:6.2f} {whole:14.1f} "
                      f"{replay:11.1f} {loop / replay:12.2f} {ctl[name]:14.1f} {ctl[name] / physics_us:6.2f}")
    for robot in GAITS if args.video_seconds > 0 else ():
        print(f"video, {robot}: {video_fps(robot, args.video_seconds):.1f} frames/s (render + encode, 640 x 480)")


if __name__ == "__main__":
    main()
