"""Phase relations that the load feedback shifts by itself (issue 25; Owaki and Ishiguro 2017).

The built-in quadruped in MuJoCo, nearly uncoupled ACPO oscillators (``--coupling``, default
0.05 1/s: the gait's offsets hardly pull), started locked at a registry gait's offsets, with the
local load feedback (Tegotae) at ``--sigma`` [rad/s] and without it, for each stepping frequency;
beta 0.6, no stability loop, flat ground, ``--duration`` s. Over the last ``--window`` s it measures
each leg's phase relative to LF (the circular mean of the phase difference, in cycles), how tightly
it holds (the mean resultant length R, 1 = locked), and names the registry gait whose offsets are
nearest. ``--repeats`` seeded repeats per cell (repeat ``r``: ``seed = r`` and the start
perturbations of Table 2, as the gait atlas's); no start ramp and no foot placement, so that
every start gait begins alike and the load feedback acts alone. Prints a markdown table (per cell: the repeats' circular mean, the lowest R, and the
nearest gait of each repeat) and draws ``--figure`` (one panel per start gait: each repeat's
relative phases against the frequency, with the feedback and without).

    python benchmarks/phase_shifts.py [--sigma 2] [--coupling 0.05] [--duration 15] [--repeats 3]
        [--workers 2] [--figure docs/img/phase_shifts.png]
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

START_GAITS = ("wave", "pace", "bound")
FREQUENCIES = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5)
NAMED = ("wave", "trot", "pace", "bound", "transverse_gallop", "rotary_gallop")
BETA = 0.6
#: The start perturbations of every repeat (as Table 2's and the gait atlas's).
PERTURBATION = {"phase_jitter": 0.02, "pose_jitter_mm": 2.0, "yaw_jitter_deg": 1.0}


def relative_phases(phase: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each leg's phase relative to leg 0 ``(N - 1,)`` [cycle, 0-1] and its mean resultant length
    ``(N - 1,)`` over the rows of ``phase`` ``(T, N)`` [cycle]."""
    z = np.exp(2j * np.pi * (phase[:, 1:] - phase[:, :1]))
    mean = z.mean(axis=0)
    return (np.angle(mean) / (2 * np.pi)) % 1.0, np.abs(mean)


def nearest_gait(rel: np.ndarray) -> tuple[str, float]:
    """The registry gait (4 legs, beta 0.6) whose offsets are nearest to ``rel`` (3,) [cycle],
    and the largest circular distance of the three [cycle]."""
    from cpgait.gaits import get_gait

    best = None
    for name in NAMED:
        off = get_gait(name).offsets(BETA, 4)
        target = (off[1:] - off[0]) % 1.0   # the gaits' offsets are phase lags: the phase is -offset
        d = np.abs(((-target - rel) + 0.5) % 1.0 - 0.5)
        if best is None or d.max() < best[1]:
            best = (name, float(d.max()))
    return best


def one(args: tuple) -> dict:
    gait, hz, sigma, coupling, duration, window, seed = args
    import cpgait

    r = cpgait.walk(robot="quadruped", gait=gait, beta=BETA, frequency_hz=hz, coupling=coupling,
                    load_feedback=sigma, pcrg="none", backend="mujoco", duration_s=duration, start_ramp_s=0.0,
                    placement_gain_s=0.0,
                    seed=seed, **PERTURBATION)
    a, m = r.arrays, r.metrics
    rel, hold = relative_phases(a["phase"][a["t"] >= duration - window])
    name, dist = nearest_gait(rel)
    return {"gait": gait, "hz": hz, "sigma": sigma, "seed": seed, "rel": rel.tolist(), "hold": hold.tolist(), "nearest": name,
            "distance": dist, "fell": bool(m["fell"]), "speed_mps": float(m["speed_mps"])}


def _shown(rel: float) -> float:
    """A relative phase [cycle] in [-0.3, 0.7): a lag just under a whole cycle drawn just below 0."""
    return (rel + 0.3) % 1.0 - 0.3


def figure(rows: list[dict], path: str, sigma: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(START_GAITS), figsize=(4.2 * len(START_GAITS), 3.6), sharey=True)
    legs, colours = ("RF", "LH", "RH"), ("tab:blue", "tab:orange", "tab:green")
    for ax, gait in zip(axes, START_GAITS):
        for s, fill in ((0.0, "none"), (sigma, None)):
            sel = [r for r in rows if r["gait"] == gait and r["sigma"] == s]
            cells = _cells(sel)
            for j, (leg, c) in enumerate(zip(legs, colours)):
                ax.plot([r["hz"] for r in sel], [_shown(r["rel"][j]) for r in sel], "o", ms=3.5, color=c,
                        mfc=fill if fill else c, alpha=0.8)
                ax.plot([k[1] for k in cells], [_shown(v["rel"][j]) for v in cells.values()], ls="-" if s else ":",
                        color=c, label=f"{leg}{'' if s else ' (no feedback)'}")
        for y in (0.0, 0.5):
            ax.axhline(y, color="0.85", lw=0.8, zorder=0)
        top = _cells([r for r in rows if r["gait"] == gait and r["sigma"] == sigma])
        for (_, hz, _), v in top.items():
            ax.annotate(v["nearest"].replace("transverse_", "t-").replace("rotary_", "r-"), (hz, 0.74),
                        ha="center", fontsize=7, rotation=45, annotation_clip=False)
        ax.set_title(f"started as {gait}", pad=28)
        ax.set_xlabel("stepping frequency [Hz]")
        ax.set_ylim(-0.32, 0.72)
    axes[0].set_ylabel("phase relative to LF [cycle]")
    axes[-1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
    fig.suptitle(f"load feedback sigma {sigma:g} rad/s (solid) and none (dotted); dots: each repeat, lines: their "
                 f"circular mean; labels: the nearest gait of the mean",
                 fontsize=9, y=0.995)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def _cells(rows: list[dict]) -> dict:
    """Per cell ``(gait, hz, sigma)``, over its repeats: the circular mean of the relative phases
    ``rel`` (3,), the lowest hold ``hold_min`` (3,), the nearest gait of that mean, and each
    repeat's nearest gait (``each``)."""
    out: dict = {}
    for key in sorted({(r["gait"], r["hz"], r["sigma"]) for r in rows}, key=lambda k: (k[0], k[1], k[2])):
        sel = [r for r in rows if (r["gait"], r["hz"], r["sigma"]) == key]
        z = np.exp(2j * np.pi * np.array([r["rel"] for r in sel])).mean(axis=0)
        rel = (np.angle(z) / (2 * np.pi)) % 1.0
        out[key] = {"rel": rel.tolist(), "hold_min": np.min([r["hold"] for r in sel], axis=0).tolist(),
                    "nearest": nearest_gait(rel)[0], "each": [r["nearest"] for r in sel],
                    "fell": sum(r["fell"] for r in sel), "speed_mps": float(np.mean([r["speed_mps"] for r in sel])),
                    "n": len(sel)}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sigma", type=float, default=2.0, help="load feedback gain [rad/s]")
    ap.add_argument("--coupling", type=float, default=0.05, help="ACPO coupling [1/s]")
    ap.add_argument("--duration", type=float, default=15.0, help="each walk [s]")
    ap.add_argument("--window", type=float, default=5.0, help="the measured end of each walk [s]")
    ap.add_argument("--repeats", type=int, default=3, help="seeded repeats per cell (seed = repeat)")
    ap.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--figure", default=None, help="write the figure here (PNG)")
    args = ap.parse_args()
    if not 0 < args.window < args.duration:
        raise SystemExit(f"--window {args.window}: must be in (0, --duration {args.duration}) [s]")
    if not 1 <= args.repeats <= 20:
        raise SystemExit(f"--repeats {args.repeats}: must be in [1, 20]")
    jobs = [(g, hz, s, args.coupling, args.duration, args.window, r)
            for g in START_GAITS for hz in FREQUENCIES for s in (0.0, args.sigma) for r in range(args.repeats)]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(one, jobs))
    print(f"{len(rows)} walks of {args.duration:g} s in {time.perf_counter() - t0:.0f} s, {args.workers} workers, "
          f"{platform.machine()} ({os.cpu_count()} CPUs); coupling {args.coupling:g} 1/s, beta {BETA}")
    print("\n| started as | Hz | sigma | RF, LH, RH relative to LF [cycle], mean of the repeats | held (R), lowest | "
          "nearest gait of the mean | each repeat's | fell | speed mm/s |\n|---|---|---|---|---|---|---|---|---|")
    for (gait, hz, sigma), v in _cells(rows).items():
        rel = ", ".join(f"{x:.2f}" for x in v["rel"])
        hold = ", ".join(f"{x:.2f}" for x in v["hold_min"])
        each = ", ".join(v["each"])
        print(f"| {gait} | {hz:g} | {sigma:g} | {rel} | {hold} | {v['nearest']} | {each} | {v['fell']} / {v['n']} | "
              f"{1000 * v['speed_mps']:.0f} |")
    if args.figure:
        figure(rows, args.figure, args.sigma)
        print(f"\nfigure -> {args.figure}")


if __name__ == "__main__":
    main()
