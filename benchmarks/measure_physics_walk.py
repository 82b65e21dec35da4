"""The figures of docs/physics-walk.md (issue 12): does the MuJoCo walk do what was planned?

    python benchmarks/measure_physics_walk.py [--duration 20] [--out measured.json]

20 s MuJoCo walks on the current defaults, metrics after the first cycle: the chapter's crawl
(``--beta 0.75``), the default walk's gait (beta 0.85) and the hexapod tripod, each with no loop and
with every PCRG. Prints one JSON line per walk (swing contact, stance unloaded against statics,
support deficit, body height error, the loaded-COP and true-COM margins, speed, energy) and writes
them all to ``--out``; asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import time

from cpgait.pipeline.config import WalkConfig
from cpgait.pipeline.walk import run_walk
from cpgait.stability.pcrg import PCRG_KINDS

CASES = {"crawl75": dict(beta=0.75), "b85": dict(beta=0.85), "tri": dict(robot="hexapod", gait="tripod")}
KEYS = ["fell", "swing_contact_fraction", "stance_unloaded_fraction", "statics_unloaded_fraction",
        "support_deficit_fraction", "body_height_error_mm", "ssm_mean_mm", "ssm_min_mm", "ssm_com_mean_mm",
        "ssm_com_min_mm", "ssm_com_negative_fraction", "speed_mps", "energy_j", "df_saturated_fraction"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--out", default="measured.json")
    args = ap.parse_args()
    out = {}
    for name, kw in CASES.items():
        for pcrg in PCRG_KINDS:
            t0 = time.time()
            m = run_walk(WalkConfig(backend="mujoco", duration_s=args.duration, pcrg=pcrg, **kw)).metrics
            out[f"{name}_{pcrg}"] = {k: m.get(k) for k in KEYS}
            print(name, pcrg, f"{time.time() - t0:.0f}s", json.dumps(out[f"{name}_{pcrg}"]), flush=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
