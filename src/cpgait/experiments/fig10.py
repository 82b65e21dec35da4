"""Fig. 10 (sections 4.2 and 5): shoulder vertical accelerations per leg in MuJoCo, the FFNN spatial
subsystem (Model 2) against the parametric one (Model 3).

Both walks: the quadruped, ACPO crawl (wave gait, beta = 0.75) at 0.5 Hz, the ``bezier`` foot
path (60 mm stroke, 30 mm height), MuJoCo backend on flat ground, 10 s (4 s with ``quick``).
The FFNN is trained for it like Table 1's networks: K = 18, 2M point-by-point iterations (200k
with ``quick``), on the LF leg's IK of the same bezier path, ``acpo`` input with the unit
normalisation of section 4.2 (so the gait's locked magnitude does not distort it; only the
network's ripple differs from the parametric path).

Figures per leg: the RMS of the shoulder's vertical acceleration after the first cycle
[m/s^2], and its RMS above 4 times the stepping frequency (the ripple band, by FFT), for both.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import CpgaitError
from ..io import write_csv
from ..robots import get_robot
from ..spatial.ffnn_io import save_ffnn
from ..spatial.training import TrainConfig, ik_joint_targets, train, training_set
from ..spatial.trajectories import FootPath
from ..pipeline.config import WalkConfig, resolve
from .common import md_table, write_summary

NAME = "fig10"
FREQ_HZ = 0.5


def check_available() -> None:
    """Raise :class:`CpgaitError` when the MuJoCo backend cannot be used here."""
    try:
        from ..backends.mujoco import backend as _backend  # noqa: F401  (it imports mujoco)
    except ImportError as exc:
        raise CpgaitError(f"reproduce fig10 needs the MuJoCo backend (pip install mujoco): {exc}") from None


def _band_rms(x: np.ndarray, dt: float, f_lo: float) -> np.ndarray:
    """RMS ``(N,)`` of the part of ``x`` ``(T, N)`` above ``f_lo`` [Hz]."""
    x = x - x.mean(axis=0)
    spec = np.fft.rfft(x, axis=0)
    f = np.fft.rfftfreq(len(x), dt)
    spec[f < f_lo] = 0.0
    return np.sqrt(np.mean(np.fft.irfft(spec, n=len(x), axis=0) ** 2, axis=0))


def run(out_dir: Path, quick: bool = False) -> dict:
    """Train the FFNN, walk twice in MuJoCo, write ``fig10.csv``, ``fig10.png``, ``ffnn.npz`` and the summary."""
    from .. import plots
    from ..pipeline.walk import run_walk

    check_available()
    out_dir = Path(out_dir)
    robot = get_robot("quadruped")
    path = FootPath("bezier", 0.06, 0.03)
    cfg_t = TrainConfig(method="online", hidden=18, iterations=200_000 if quick else 2_000_000, seed=0)
    jt = ik_joint_targets(robot, path, "LF", beta=0.5)
    ts = training_set(jt, "acpo", n_points=cfg_t.points, sampling="random", rng=np.random.default_rng(0))
    net = train(ts, cfg_t, input_kind="acpo", input_norm="unit", robot=robot.name, leg="LF",
                extra_record={"shapes": ["bezier"], "stroke_m": 0.06, "step_height_m": 0.03, "beta": 0.5,
                              "experiment": "fig10"})
    weights = save_ffnn(net, out_dir / "ffnn.npz")
    duration = 4.0 if quick else 10.0
    base = WalkConfig(robot=robot.name, gait="wave", frequency_hz=FREQ_HZ, temporal="acpo", shape="bezier",
                      duration_s=duration, backend="mujoco")
    runs = {"parametric": run_walk(resolve(base)),
            "ffnn": run_walk(resolve(base.replace(spatial="ffnn", weights_file=str(weights))))}
    names = robot.leg_names
    t = runs["parametric"].arrays["t"]
    n = min(len(r.arrays["t"]) for r in runs.values())
    t = t[:n]
    settled = t >= 1.0 / FREQ_HZ
    dt = float(t[1] - t[0])
    cols = {"t": t}
    acc, stats = {}, {}
    for label, r in runs.items():
        a = np.asarray(r.arrays["acc_z"])[:n]
        acc[label] = a
        for i, leg in enumerate(names):
            cols[f"acc_{label}_{leg}_z"] = a[:, i]
        rms = np.sqrt(np.mean((a[settled] - a[settled].mean(axis=0)) ** 2, axis=0))
        band = _band_rms(a[settled], dt, 4.0 * FREQ_HZ)
        stats[label] = {"rms_per_leg": dict(zip(names, rms.tolist())), "ripple_band_rms_per_leg": dict(zip(names, band.tolist())),
                        "rms_mean": float(rms.mean()), "ripple_band_rms_mean": float(band.mean()),
                        "stop_reason": r.metrics.get("stop_reason"), "speed_mps": r.metrics.get("speed_mps")}
    write_csv(out_dir / "fig10.csv", cols)
    plots.plot_shoulder_acc(out_dir / "fig10.png", t, acc, names,
                            title="Fig. 10: shoulder vertical accelerations, MuJoCo, crawl 0.5 Hz (FFNN vs parametric)")
    f, p = stats["ffnn"], stats["parametric"]
    ratio = f["ripple_band_rms_mean"] / max(p["ripple_band_rms_mean"], 1e-12)
    verdict = (f"agrees: the FFNN's shoulders shake more in the ripple band (> {4 * FREQ_HZ:g} Hz): "
               f"{f['ripple_band_rms_mean']:.3f} vs {p['ripple_band_rms_mean']:.3f} m/s^2 RMS (x{ratio:.2f})"
               if ratio > 1.1 else
               f"disagrees: ripple-band RMS FFNN {f['ripple_band_rms_mean']:.3f} vs parametric "
               f"{p['ripple_band_rms_mean']:.3f} m/s^2 (x{ratio:.2f})")
    ours = (f"Quadruped crawl in MuJoCo for {duration:g} s; FFNN K = 18 trained {cfg_t.iterations / 1e6:g}M iterations "
            f"(training LMS {net.training['lms_pct']:.2f} %).")
    table = md_table(["leg", "parametric RMS", "FFNN RMS", f"parametric RMS > {4 * FREQ_HZ:g} Hz",
                      f"FFNN RMS > {4 * FREQ_HZ:g} Hz"],
                     [[leg, p["rms_per_leg"][leg], f["rms_per_leg"][leg], p["ripple_band_rms_per_leg"][leg],
                       f["ripple_band_rms_per_leg"][leg]] for leg in names])
    return write_summary(out_dir, NAME, ours=ours, verdict=verdict, table=table + "\n\n(m/s^2)",
                         record={"stats": stats, "ripple_band_ratio": ratio},
                         files=["fig10.csv", "fig10.png", "ffnn.npz"], quick=quick)
