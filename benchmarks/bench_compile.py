"""The wait before the first step: cold (an empty numba cache, a fresh install) and warm (prints figures).

In a fresh Python process with an empty numba cache directory (``NUMBA_CACHE_DIR``, a new
temporary folder) it times, from the start of the process:

1. ``cpgait walk --backend mujoco --duration 2`` (the CLI's own ``main``) to the end of its first
   step: the moment ``Walk.start`` has returned (the step loop compiled, or loaded, and the start
   row sensed) and the first chunk of steps ran;
2. then, in the same process, the first ``env.step`` of ``cpgait/Quadruped-v0`` (MuJoCo), from
   ``gymnasium.make``;
3. then the first ``step`` of a kinematic ``gymnasium.make_vec("cpgait/QuadrupedKinematic-v0",
   num_envs=4)`` (the batched controller), from ``make_vec``;

and the whole walk command. Then the same again in a second fresh process on the cache the first
one filled: the warm start a user sees on every later run. With ``--profile`` the cold process
also lists numba's compile time per function (numba's ``numba:compile`` events: the time inside
each function's own compile, less that of the functions it compiled on the way), the largest
first.

    python benchmarks/bench_compile.py [--profile 25] [--keep-cache DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time

CHILD = r"""
import json, sys, time, collections
t_start = float(sys.argv[1])
stamps = {}
profile = int(sys.argv[3])
from numba.core import event
events = []
class Rec(event.Listener):
    def on_start(self, ev): events.append((time.perf_counter(), True, ev))
    def on_end(self, ev): events.append((time.perf_counter(), False, ev))
if profile:
    event.register("numba:compile", Rec())
import cpgait.pipeline.walk as W
original = W.Walk.run_to
def run_to(self, k):
    out = original(self, k)
    stamps.setdefault("walk_first_step_s", time.time() - t_start)
    return out
W.Walk.run_to = run_to
from cpgait.cli import main
rc = main(["walk", "--backend", "mujoco", "--duration", "2", "--out", sys.argv[2], "--quiet", "--force"])
stamps["walk_command_s"] = time.time() - t_start
t0 = time.time()
import gymnasium, numpy as np
import cpgait.envs
env = gymnasium.make("cpgait/Quadruped-v0")
env.reset(seed=0)
env.step(np.zeros(env.action_space.shape, dtype=np.float32))
stamps["env_first_step_s"] = time.time() - t0
env.close()
t0 = time.time()
vec = gymnasium.make_vec("cpgait/QuadrupedKinematic-v0", num_envs=4)
vec.reset(seed=0)
vec.step(np.zeros(vec.action_space.shape, dtype=np.float32))
stamps["vec_first_step_s"] = time.time() - t0
vec.close()
if profile:
    stack, excl = [], collections.Counter()
    for ts, start, ev in events:
        f = ev.data["dispatcher"].py_func
        name = f"{f.__module__}.{f.__qualname__}"
        if start:
            stack.append([name, ts, 0.0])
        else:
            n, t1, child = stack.pop()
            excl[n] += ts - t1 - child
            if stack:
                stack[-1][2] += ts - t1
    stamps["compile_s"] = sum(excl.values())
    stamps["compiled_functions"] = len(excl)
    stamps["top"] = excl.most_common(profile)
print("BENCH " + json.dumps(stamps))
sys.exit(rc)
"""


def run(cache_dir: str, out: str, profile: int) -> dict:
    env = {**os.environ, "NUMBA_CACHE_DIR": cache_dir}
    t = time.time()
    p = subprocess.run([sys.executable, "-c", CHILD, repr(t), out, str(profile)], env=env, capture_output=True,
                       text=True)
    line = [ln for ln in p.stdout.splitlines() if ln.startswith("BENCH ")]
    if p.returncode != 0 or not line:
        sys.exit(f"bench_compile: the timed process failed ({p.returncode}):\n{p.stderr[-2000:]}")
    return json.loads(line[-1][6:])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--profile", type=int, default=0, help="list the N functions numba spent most time compiling")
    ap.add_argument("--keep-cache", default=None, help="use (and keep) this numba cache folder instead of a temporary one")
    args = ap.parse_args()
    import numba
    import mujoco
    print(f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, numba {numba.__version__}, "
          f"MuJoCo {mujoco.__version__}, load average before {os.getloadavg()[0]:.2f}")
    with tempfile.TemporaryDirectory(prefix="cpgait-bench-compile-") as tmp:
        cache = args.keep_cache or os.path.join(tmp, "numba-cache")
        os.makedirs(cache, exist_ok=True)
        for label, profile in (("cold (empty numba cache)", args.profile), ("warm (the cache the cold run filled)", 0)):
            r = run(cache, os.path.join(tmp, "walk"), profile)
            print(f"{label}: first walk step {r['walk_first_step_s']:.1f} s (walk command {r['walk_command_s']:.1f} s); "
                  f"then first env.step {r['env_first_step_s']:.1f} s; first make_vec step {r['vec_first_step_s']:.1f} s")
            if profile:
                print(f"  numba compiled {r['compiled_functions']} functions in {r['compile_s']:.1f} s; the largest "
                      f"(own time, less what they compiled on the way):")
                for name, s in r["top"]:
                    print(f"  {s:6.2f} s  {name}")


if __name__ == "__main__":
    main()
