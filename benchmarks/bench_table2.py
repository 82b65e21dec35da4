"""Wall time of ``cpgait reproduce table2`` at its defaults (7 conditions x 5 controllers x 5 repeats
x 30 s in MuJoCo = 175 trials, the default workers); prints figures, asserts nothing.

    python benchmarks/bench_table2.py [--workers N] [--repeats N] [--duration S]

Runs the same code as the command (:func:`cpgait.experiments.table2.run`) into a fresh temporary
folder, so no earlier store is resumed. Target: <= 10 minutes on this project's 2-core machine.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from cpgait.experiments import table2


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=None, help="parallel trials (default: the number of CPUs)")
    ap.add_argument("--repeats", type=int, default=None, help="repeats per cell (default: the table's, 5)")
    ap.add_argument("--duration", type=float, default=None, help="seconds per trial (default: the table's, 30)")
    args = ap.parse_args()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"CPUs: {os.cpu_count()}, load average (1 min) before: {load:.2f}")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        record = table2.run(Path(tmp) / "table2", workers=args.workers, repeats=args.repeats,
                            duration=args.duration, progress=False)
        wall = time.perf_counter() - t0
    print(f"reproduce table2: {record['trials']} MuJoCo trials in {wall:.1f} s wall "
          f"({wall / 60:.2f} min; target <= 10 min)")
    print(f"verdict: {record['verdict']}")


if __name__ == "__main__":
    main()
