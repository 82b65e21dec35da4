"""SSC-32 backend: host cost of one control step, and the serial link budget. Prints numbers only.

    python benchmarks/bench_ssc32.py
"""

import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from cpgait.backends.ssc32.driver import open_ssc32
from cpgait.backends.ssc32.protocol import BAUD_RATES, BITS_PER_BYTE
from cpgait.backends.ssc32.calibration import default_calibration_path, load_calibration


def main():
    warnings.simplefilter("ignore")
    for robot in ("quadruped", "hexapod"):
        cal = load_calibration(default_calibration_path(robot))
        with tempfile.TemporaryDirectory() as tmp:
            backend = open_ssc32(cal, dry_run=Path(tmp) / "dry.txt", control_hz=50, heartbeat_s=0.0)
            backend.start(cal.neutral_rad)
            rng = np.random.default_rng(0)
            qs = cal.neutral_rad + 0.05 * rng.standard_normal((2000, cal.n_legs, 3))
            t = time.perf_counter()
            for q in qs:
                backend.limit(q)
            t_limit = (time.perf_counter() - t) / len(qs)
            n0, b0 = backend.n_commands, backend.bytes_sent
            t = time.perf_counter()
            for q in qs:
                backend.apply(q)
            t_apply = (time.perf_counter() - t) / len(qs)
            per_cmd = (backend.bytes_sent - b0) / (backend.n_commands - n0)
            backend.close()
        print(f"{robot}: limit() {1e6 * t_limit:.1f} us/step, apply() to dry-run file {1e6 * t_apply:.1f} us/step, "
              f"{per_cmd:.1f} bytes/command")
        for baud in BAUD_RATES:
            wire_ms = 1000.0 * per_cmd * BITS_PER_BYTE / baud
            print(f"  {baud:>6} baud: {wire_ms:.2f} ms on the wire per command -> max {1000.0 / wire_ms:.0f} Hz")


if __name__ == "__main__":
    main()
