"""What ``--rosbag`` adds to a walk (prints figures).

Times the whole command ``cpgait walk --backend mujoco --duration 20 --out DIR`` (a fresh process
each time, warm numba cache: a user's every run after the first) without and with ``--rosbag``,
interleaved, ``--repeats`` times each; then, in this process, :func:`cpgait.ros.bag.write_walk_bag`
alone on one 20 s walk's result. Prints the medians and the share the bag adds.

    python benchmarks/bench_rosbag.py [--repeats 5] [--robot quadruped] [--duration 20]
"""

from __future__ import annotations

import argparse
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _command(out: Path, robot: str, duration: float, bag: bool) -> float:
    cmd = [sys.executable, "-m", "cpgait.cli", "walk", "--backend", "mujoco", "--robot", robot, "--duration",
           str(duration), "--out", str(out), "--force", "--quiet"] + (["--rosbag"] if bag else [])
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True)
    return time.perf_counter() - t0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--robot", default="quadruped")
    p.add_argument("--duration", type=float, default=20.0)
    args = p.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench_rosbag_"))
    try:
        _command(tmp / "warm", args.robot, 1.0, True)   # the numba cache and the imports' own caches
        plain, bagged = [], []
        for i in range(args.repeats):
            plain.append(_command(tmp / f"plain{i}", args.robot, args.duration, False))
            bagged.append(_command(tmp / f"bag{i}", args.robot, args.duration, True))
        from cpgait.pipeline.config import WalkConfig
        from cpgait.pipeline.walk import run_walk
        from cpgait.ros.bag import write_walk_bag

        result = run_walk(WalkConfig(backend="mujoco", robot=args.robot, duration_s=args.duration))
        alone = []
        for i in range(args.repeats):
            t0 = time.perf_counter()
            write_walk_bag(tmp / f"alone{i}", result)
            alone.append(time.perf_counter() - t0)
        size = sum(f.stat().st_size for f in (tmp / "alone0").iterdir())
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    a, b = statistics.median(plain), statistics.median(bagged)
    print(f"machine: {platform.machine()}, {platform.python_version()}; robot {args.robot}, {args.duration:g} s MuJoCo walk, "
          f"{args.repeats} repeats (median, interleaved)")
    print(f"cpgait walk:            {a:.2f} s (runs {', '.join(f'{x:.2f}' for x in plain)})")
    print(f"cpgait walk --rosbag:   {b:.2f} s (runs {', '.join(f'{x:.2f}' for x in bagged)})")
    print(f"--rosbag adds:          {b - a:+.2f} s = {100 * (b - a) / a:+.1f} % (goal <= 15 %)")
    print(f"write_walk_bag alone:   {statistics.median(alone):.3f} s ({len(result.arrays['t'])} steps, "
          f"{size / 1e6:.1f} MB)")


if __name__ == "__main__":
    main()
