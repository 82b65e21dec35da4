"""Walk every model of the development corpus (``tests/models/corpus``) as a new user would: import
it with no options (a quadruped's import measures its trot's beta,
:mod:`cpgait.experiments.gait_beta`), then walk the crawl (wave, beta 0.8) and the trot (at the
robot's own beta) on a quadruped, the tripod and the wave (beta 0.8) on a hexapod, 20 s each in
MuJoCo at the robot's own default frequency, stroke and step height
(:mod:`cpgait.robots.similarity`). Prints each import's time and a markdown table with
the DESIGN.md 5a checks, measured after the first gait cycle, and the reason of every cell that
misses (issue 24):

* no fall; swing contact <= 2 %; stance unloaded <= statics + 5 points;
* body height within 5 mm of the plan; speed within 10 % of stroke x frequency / beta.

The trot is measured only (its targets are issue 25's). A model the importer refuses gets one row
with the refusal.

    python benchmarks/corpus_walks.py [--duration 20] [--workers 2] [--only a1,go2] [--out table.md]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import platform
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

CORPUS = Path(__file__).resolve().parents[1] / "tests" / "models" / "corpus"
MODELS = {   # name -> model file under CORPUS (the project's own test robots last: the hexapods that import)
    "menagerie_a1": "menagerie_a1/a1.xml",
    "menagerie_go2": "menagerie_go2/go2.xml",
    "menagerie_anymal_b": "menagerie_anymal_b/anymal_b.xml",
    "menagerie_barkour_vb": "menagerie_barkour_vb/barkour_vb.xml",
    "unitree_a1_urdf": "unitree_a1_urdf/a1.urdf",
    "unitree_aliengo_urdf": "unitree_aliengo_urdf/aliengo.urdf",
    "unitree_laikago_urdf": "unitree_laikago_urdf/laikago.urdf",
    "phantomx_urdf": "phantomx_urdf/phantomx.urdf",
    "own dog12": "../dog12.xml",
    "own bug6": "../bug6.urdf",
    "own tilt6": "../tilt6.xml",
}
#: Per leg count: (gait, beta or None for the robot's own default, checked by the 5a checks).
GAITS = {4: (("wave", 0.8, True), ("trot", None, False)), 6: (("tripod", 0.5, True), ("wave", 0.8, True))}
SWING_MAX, STANCE_EXTRA, HEIGHT_MM, SPEED_REL = 0.02, 0.05, 5.0, 0.10


def _quiet_main(argv):
    from cpgait.cli import main
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


def import_model(name: str, folder: Path) -> tuple[str | None, str, float]:
    """``(robot TOML path or None, the importer's last line, its wall time [s])``."""
    toml = folder / f"{name.replace(' ', '_')}.toml"
    t0 = time.perf_counter()
    rc, out, err = _quiet_main(["robots", "--import", str(CORPUS / MODELS[name]), "--out", str(toml), "--force"])
    text = (out + err).strip().splitlines()
    return (str(toml) if rc == 0 else None), (text[-1] if text else f"exit {rc}"), time.perf_counter() - t0


def walk(args) -> dict:
    toml, gait, beta, duration, folder = args
    out = Path(folder) / f"{Path(toml).stem}_{gait}_{beta}"
    given = [] if beta is None else ["--beta", str(beta)]
    rc, so, se = _quiet_main(["walk", "--robot", toml, "--backend", "mujoco", "--gait", gait, *given,
                              "--duration", str(duration), "--out", str(out), "--force", "--quiet"])
    if rc != 0:
        return {"error": (so + se).strip().splitlines()[-1]}
    import numpy as np
    m = json.loads((out / "metrics.json").read_text())
    tr = np.genfromtxt(out / "trace.csv", delimiter=",", names=True)
    after = tr["t"] >= min(1.0 / m["frequency_hz"], tr["t"][-1] / 2)
    m["roll_max_deg"] = float(np.degrees(np.max(np.abs(tr["body_roll"][after]))))
    m["pitch_max_deg"] = float(np.degrees(np.max(np.abs(tr["body_pitch"][after]))))
    return m


def verdict(m: dict, checked: bool) -> str:
    """'pass', 'measured' (the trot) or the reasons of a miss."""
    if "error" in m:
        return "refused: " + m["error"]
    miss = []
    if m["fell"]:
        miss.append("fell")
    if m["swing_contact_fraction"] > SWING_MAX:
        miss.append(f"swing contact {100 * m['swing_contact_fraction']:.1f} %")
    if m["stance_unloaded_fraction"] > m["statics_unloaded_fraction"] + STANCE_EXTRA:
        miss.append(f"stance unloaded {100 * m['stance_unloaded_fraction']:.1f} %")
    if abs(m["body_height_error_mm"]) > HEIGHT_MM:
        miss.append(f"body height {m['body_height_error_mm']:+.1f} mm")
    if abs(m["speed_mps"] / m["expected_speed_mps"] - 1.0) > SPEED_REL:
        miss.append(f"speed {m['speed_mps'] / m['expected_speed_mps']:.2f} of plan")
    if not checked:
        return "measured (issue 25 sets its targets)" + (": " + "; ".join(miss) if miss else "")
    return "pass" if not miss else "miss: " + "; ".join(miss)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--only", default=None, help="comma-separated corpus names")
    ap.add_argument("--out", default=None, help="also write the table to this markdown file")
    args = ap.parse_args()
    names = list(MODELS) if args.only is None else args.only.split(",")
    import mujoco
    import numba
    head = (f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, numba "
            f"{numba.__version__}, MuJoCo {mujoco.__version__}; {args.duration:g} s walks, metrics after the first cycle")
    print(head)
    rows = []
    t0 = time.time()
    with tempfile.TemporaryDirectory(prefix="cpgait-corpus-") as tmp:
        jobs, meta, took = [], [], []
        for name in names:
            toml, line, seconds = import_model(name, Path(tmp))
            took.append(f"{name} {seconds:.1f} s")
            if toml is None:
                why = line.split("error: ")[-1].replace(str(CORPUS.parents[2]) + "/", "")
                rows.append(f"| {name} | - | - | - | - | - | - | - | - | - | refused at import: {why} |")
                continue
            from cpgait.gaits import get_gait
            from cpgait.robots import get_robot
            from cpgait.robots.similarity import gait_defaults
            robot = get_robot(toml)
            g = gait_defaults(robot)
            for gait, beta, checked in GAITS[robot.n_legs]:
                jobs.append((toml, gait, beta, args.duration, tmp))
                own = robot.own_beta(gait) or get_gait(gait).default_beta
                meta.append((name, robot, g, gait, own if beta is None else beta, checked))
        with ProcessPoolExecutor(max_workers=max(1, args.workers)) as pool:
            results = list(pool.map(walk, jobs))
    for (name, robot, g, gait, beta, checked), m in zip(meta, results):
        what = (f"{robot.n_legs} legs, {robot.total_mass_kg:.1f} kg, {g['frequency_hz']:g} Hz, stroke "
                f"{g['stroke_mm']:g} mm, step {g['step_height_mm']:g} mm")
        if "error" in m:
            rows.append(f"| {name} | {what} | {gait} {beta:g} | - | - | - | - | - | - | - | {verdict(m, checked)} |")
            continue
        rows.append(f"| {name} | {what} | {gait} {beta:g} | {'yes' if m['fell'] else 'no'} | "
                    f"{m['speed_mps'] / m['expected_speed_mps']:.2f} | {100 * m['swing_contact_fraction']:.1f} | "
                    f"{100 * m['stance_unloaded_fraction']:.1f} ({100 * m['statics_unloaded_fraction']:.1f}) | "
                    f"{m['body_height_error_mm']:+.1f} | {m.get('roll_max_deg', float('nan')):.1f} / "
                    f"{m.get('pitch_max_deg', float('nan')):.1f} | {m.get('ik_clamped_steps', 0)} | "
                    f"{verdict(m, checked)} |")
    table = ["| model | robot (imported, its defaults) | gait, beta | fell | speed / planned | swing contact % | "
             "stance unloaded % (statics) | body height error mm | roll / pitch max deg | IK clamped steps | verdict |",
             "|---|---|---|---|---|---|---|---|---|---|---|", *rows]
    imports = "imports (one process, with their walks): " + ", ".join(took)
    text = head + f"; the table took {time.time() - t0:.0f} s\n\n{imports}\n\n" + "\n".join(table) + "\n"
    print(imports)
    print("\n".join(table))
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")


if __name__ == "__main__":
    sys.exit(main())
