"""Fig. 9 (section 4.2): the ACPO node vector magnitude through a gait change, with and without the
normalisation stage.

The quadruped's ACPO network (all-to-all coupling 4 /s, gain 20 /s, r0 = 1, 1 Hz) starts locked
in the crawl (wave gait, beta = 0.75) and is switched abruptly to the trot (beta 0.5 kept by the
gait's range rule) at ``switch_s`` (6 s of 12; 3 s of 6 with ``quick``). Recorded per node: the
magnitude ``|q|`` of the state (what a ``raw`` network reads) and of the normalised signal (the
stage of section 4.2, :func:`cpgait.temporal.integrate.normalise`), and the phase-locking error
against the target offsets.

Figures: the locked magnitude before the switch, the largest relative excursion
``max |(|q| - r_locked)| / r_locked`` after it, the time until every node is back within 1 %, and
the final locking error [cycles].
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io import write_csv
from ..legs import leg_names
from ..temporal.run import phase_errors, run_cpg
from ..temporal.schedule import gait_schedule
from ..temporal.sources import make_source
from .common import md_table, write_summary

NAME = "fig9"


def run(out_dir: Path, quick: bool = False, *, gait: str = "crawl", switch_to: str = "trot",
        frequency_hz: float = 1.0) -> dict:
    """Run the network twice (raw, normalised); write ``fig9.csv``, ``fig9.png`` and the summary."""
    from .. import plots

    out_dir = Path(out_dir)
    duration, switch = (6.0, 3.0) if quick else (12.0, 6.0)
    dt = 0.005
    n = 4
    names = leg_names(n)
    schedule, beta = gait_schedule(gait, None, n, switch_to=switch_to, switch_at_s=switch)
    traces = {}
    for label, norm in (("raw", False), ("normalised", True)):
        src = make_source("acpo", frequency_hz, normalised=norm)
        traces[label] = run_cpg(src, schedule, beta, duration, dt)
    tr = traces["raw"]
    t = tr.t
    raw = np.linalg.norm(tr.signal, axis=-1)
    normed = np.linalg.norm(traces["normalised"].signal, axis=-1)
    err = phase_errors(tr.phase, tr.offsets)
    cols = {"t": t}
    for i, name in enumerate(names):
        cols[f"mag_raw_{name}"] = raw[:, i]
    for i, name in enumerate(names):
        cols[f"mag_normalised_{name}"] = normed[:, i]
    for i, name in enumerate(names):
        cols[f"lock_error_{name}"] = err[:, i]
    write_csv(out_dir / "fig9.csv", cols)
    plots.plot_acpo_magnitude(out_dir / "fig9.png", t, raw, normed, names, switch_t=switch,
                              title=f"Fig. 9: ACPO |q| through a gait change ({gait} -> {switch_to} at {switch:g} s)")
    before = (t > switch - 1.0) & (t < switch)
    after = t >= switch
    res = {}
    for label, mag in (("raw", raw), ("normalised", normed)):
        r_lock = float(mag[before].mean())
        rel = np.abs(mag - r_lock) / r_lock
        exc = float(rel[after].max())
        off = np.flatnonzero((rel[after] > 0.01).any(axis=1))
        settle = float(t[after][off[-1]] - switch) if off.size else 0.0
        res[label] = {"locked_magnitude": r_lock, "max_relative_excursion": exc, "settle_s": settle}
    final_lock = float(np.abs(err[-1]).max())
    raw_swing = res["raw"]["max_relative_excursion"]
    norm_swing = res["normalised"]["max_relative_excursion"]
    agrees = raw_swing > 0.05 and norm_swing < 1e-6 and final_lock < 0.01
    verdict = ((f"agrees: the raw magnitude swings by up to {100 * raw_swing:.1f} % at the change while the phases "
                f"re-lock (final locking error {final_lock:.4f} cycles); normalised it stays constant "
                f"({100 * norm_swing:.2g} %)") if agrees else
               f"disagrees: raw swing {100 * raw_swing:.1f} %, normalised {100 * norm_swing:.2g} %, "
               f"final locking error {final_lock:.4f} cycles")
    ours = (f"Quadruped ACPO network at {frequency_hz:g} Hz, {gait} -> {switch_to} at {switch:g} s (abrupt, no "
            f"transition). Locked magnitude {res['raw']['locked_magnitude']:.3f} (r0 g / (g - sum w)); after the "
            f"change the raw magnitude needs {res['raw']['settle_s']:.2f} s to return within 1 %.")
    table = md_table(["signal", "locked magnitude", "max excursion after the change [%]", "back within 1 % after [s]"],
                     [[k, v["locked_magnitude"], 100 * v["max_relative_excursion"], v["settle_s"]] for k, v in res.items()])
    return write_summary(out_dir, NAME, ours=ours, verdict=verdict, table=table,
                         record={"magnitude": res, "final_lock_error_cycles": final_lock, "switch_s": switch},
                         files=["fig9.csv", "fig9.png"], quick=quick)
