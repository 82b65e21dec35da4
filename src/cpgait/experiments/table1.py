"""Table 1 and Fig. 8 (section 4.2): networks NN1-NN5 fed by one ACPO node, their foot paths and ripple.

Networks (from ``chapter_claims.toml``): K = 6, 8, 18, 25, 25 hidden units, 2M, 2M, 2M, 2M, 8M
point-by-point iterations (Model 2: linear output, no momentum, 100 random target points on the
path, learning rate 0.2), trained on the quadruped's LF leg IK of a ``rounded`` foot path (60 mm
stroke, 30 mm height), input ``acpo`` raw. Each network is trained with ``seeds`` seeds (3; 1 with
``quick``, which also divides the iterations by 10).

Test: one ACPO node (Eq. 1.4, uncoupled, r0 = 1, 1 Hz) is integrated by RK4 until locked and one
cycle of its state (``samples`` = 2000 points, uniform in time) feeds each network; FK of the
output gives the foot path in the chapter's Z-Y plane (our body-frame x forward and z up).

Ripple figures per network (:func:`ripple_metrics`), on the deviation ``d(t)`` of the network's
foot path from the target path over the cycle:

* ``rms_mm``: RMS of ``|d|`` [mm] (the ripple amplitude; median over seeds);
* ``ripple_harmonic``: the dominant harmonic of ``d`` (cycles per step cycle, >= 2; harmonic 1 is
  a shift of the whole path, not a ripple), i.e. ripple frequency / stepping frequency;
* ``ripple_centroid``: the amplitude-weighted mean harmonic over 2..50 (robust to which single
  peak wins).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..companding import compand
from ..io import write_csv
from ..robots import get_robot
from ..spatial.ffnn_io import save_ffnn
from ..spatial.neural import FFNNSpatial
from ..spatial.training import TrainConfig, ik_joint_targets, train, training_set
from ..spatial.trajectories import FootPath, foot_targets_body
from ..temporal.acpo import ACPOParams, CouplingGraph, acpo_rk4_step
from ..temporal.integrate import phase_of
from .common import claim, md_table, write_summary

NAME = "table1"
ROBOT = "quadruped"
LEG = "LF"
SHAPE = "rounded"
STROKE_M, HEIGHT_M = 0.06, 0.03
MAX_HARMONIC = 50


def acpo_node_cycle(samples: int, frequency_hz: float = 1.0, settle_cycles: int = 5) -> np.ndarray:
    """One cycle ``(samples, 2)`` of a single locked ACPO node (Eq. 1.4, r0 = 1), uniform in time."""
    params = ACPOParams.from_frequency(frequency_hz)
    graph = CouplingGraph(np.zeros((1, 1)), np.zeros((1, 1)))
    dt = 1.0 / frequency_hz / samples
    q = np.array([[0.3, 0.0]])
    for _ in range(settle_cycles * samples):
        q = acpo_rk4_step(q, dt, params, graph)
    out = np.empty((samples, 2))
    for k in range(samples):
        out[k] = q[0]
        q = acpo_rk4_step(q, dt, params, graph)
    return out


def ripple_metrics(path_xz: np.ndarray, target_xz: np.ndarray) -> dict:
    """Ripple figures (module docstring) of a closed path ``(T, 2)`` [m] against its target ``(T, 2)``."""
    d = np.asarray(path_xz) - np.asarray(target_xz)
    n = len(d)
    amp = np.sqrt((np.abs(np.fft.rfft(d, axis=0) / n) ** 2).sum(axis=1))
    k = np.arange(len(amp))
    sel = (k >= 2) & (k <= MAX_HARMONIC)
    return {"rms_mm": 1e3 * float(np.sqrt((d ** 2).sum(axis=1).mean())),
            "max_mm": 1e3 * float(np.sqrt((d ** 2).sum(axis=1)).max()),
            "ripple_harmonic": int(k[sel][np.argmax(amp[sel])]),
            "ripple_centroid": float((k[sel] * amp[sel]).sum() / amp[sel].sum())}


def networks(quick: bool) -> list[tuple[str, int, int]]:
    """``(name, K, iterations)`` of Table 1 (iterations / 10 when ``quick``)."""
    rows = claim(NAME)["networks"]
    return [(str(n), int(k), int(it) // (10 if quick else 1)) for n, k, it in rows]


def run(out_dir: Path, quick: bool = False, *, seeds: int | None = None, save_weights: bool = True) -> dict:
    """Train NN1-NN5, write ``table1.csv``, ``fig8_paths.csv``, ``fig8.png``, ``nn*.npz`` and the summary."""
    from .. import plots

    out_dir = Path(out_dir)
    n_seeds = (1 if quick else 3) if seeds is None else int(seeds)
    robot = get_robot(ROBOT)
    path = FootPath(SHAPE, STROKE_M, HEIGHT_M)
    targets = ik_joint_targets(robot, path, LEG, beta=0.5)
    samples = 2000
    node = acpo_node_cycle(samples)
    cph = compand(phase_of(node), 0.5)                       # beta = 0.5: the identity
    leg = robot.leg_index(LEG)
    n = robot.n_legs
    target = foot_targets_body(path, np.broadcast_to(cph[:, None], (samples, n)), robot.neutral_feet_body(),
                               beta=0.5)[:, leg]
    rows, paths, table = [], {}, []
    for name, k, iters in networks(quick):
        per_seed = []
        for seed in range(n_seeds):
            cfg = TrainConfig(method="online", hidden=k, iterations=iters, seed=seed)
            ts = training_set(targets, "acpo", n_points=cfg.points, sampling="random",
                              rng=np.random.default_rng(seed))
            net = train(ts, cfg, input_kind="acpo", robot=robot.name, leg=LEG,
                        extra_record={"shapes": [SHAPE], "stroke_m": STROKE_M, "step_height_m": HEIGHT_M,
                                      "beta": 0.5, "experiment": f"table1 {name}"})
            stage = FFNNSpatial(robot, net, "acpo")
            p = robot.neutral_feet_body()[leg] + stage.path_offset_body(cph, node)
            m = ripple_metrics(p[:, [0, 2]], target[:, [0, 2]])
            m["lms_pct"] = float(net.training["lms_pct"])
            m["seconds"] = float(net.training["seconds"])
            per_seed.append(m)
            if seed == 0:
                paths[name] = p
                if save_weights:
                    save_ffnn(net, out_dir / f"{name.lower()}.npz")
        med = {key: float(np.median([m[key] for m in per_seed])) for key in per_seed[0]}
        rows.append({"network": name, "K": k, "iterations": iters, "seeds": n_seeds, **med,
                     "rms_mm_per_seed": [m["rms_mm"] for m in per_seed]})
        table.append([name, k, f"{iters / 1e6:g}M", med["lms_pct"], med["rms_mm"], int(round(med["ripple_harmonic"])),
                      med["ripple_centroid"], med["seconds"]])

    write_csv(out_dir / "table1.csv", {
        "network_index": np.arange(1, len(rows) + 1), "K": np.array([r["K"] for r in rows]),
        "iterations": np.array([r["iterations"] for r in rows]),
        "lms_pct": np.array([r["lms_pct"] for r in rows]), "rms_mm": np.array([r["rms_mm"] for r in rows]),
        "max_mm": np.array([r["max_mm"] for r in rows]),
        "ripple_harmonic": np.array([r["ripple_harmonic"] for r in rows]),
        "ripple_centroid": np.array([r["ripple_centroid"] for r in rows]),
        "train_seconds": np.array([r["seconds"] for r in rows])})
    cols = {"phase": cph, "target_x_mm": 1e3 * target[:, 0], "target_z_mm": 1e3 * target[:, 2]}
    for name, p in paths.items():
        cols[f"{name}_x_mm"] = 1e3 * p[:, 0]
        cols[f"{name}_z_mm"] = 1e3 * p[:, 2]
    write_csv(out_dir / "fig8_paths.csv", cols)
    plots.plot_nn_paths(out_dir / "fig8.png", 1e3 * target[:, [0, 2]],
                        {f"{r['network']} (K={r['K']}, {r['iterations'] / 1e6:g}M)": 1e3 * paths[r["network"]][:, [0, 2]]
                         for r in rows},
                        title=f"Fig. 8: FFNN foot paths (FK), {ROBOT} {LEG}, {SHAPE} target, fed by one ACPO node")

    # ---- verdict ------------------------------------------------------------------------
    two_m = [r for r in rows[:4]]
    ks = np.array([r["K"] for r in two_m], dtype=float)
    cen = np.array([r["ripple_centroid"] for r in two_m])
    corr = float(np.corrcoef(ks, cen)[0, 1]) if np.ptp(cen) > 0 else 0.0
    freq_up = corr > 0.5 and cen[-1] > cen[0]
    amp_down = rows[4]["rms_mm"] < rows[3]["rms_mm"]
    verdict = ("agrees" if freq_up and amp_down else "partly" if (freq_up or amp_down) else "disagrees")
    verdict += (f": ripple centroid {'grows' if freq_up else 'does not grow clearly'} with K "
                f"(corr {corr:+.2f}, {cen[0]:.1f} -> {cen[-1]:.1f} harmonics, K 6 -> 25); ripple RMS "
                f"{'falls' if amp_down else 'does not fall'} from {rows[3]['rms_mm']:.3f} mm "
                f"({rows[3]['iterations'] / 1e6:g}M) to {rows[4]['rms_mm']:.3f} mm ({rows[4]['iterations'] / 1e6:g}M) at K = 25")
    ours = (f"Each network trained with {n_seeds} seed(s) (median shown) on the {SHAPE} path of {ROBOT} {LEG} and fed "
            f"one cycle of a locked ACPO node. Ripple harmonic centroid from K = 6 to 25 at equal iterations: "
            + ", ".join(f"{c:.1f}" for c in cen) + f"; ripple RMS at K = 25: {rows[3]['rms_mm']:.3f} mm after "
            f"{rows[3]['iterations'] / 1e6:g}M iterations, {rows[4]['rms_mm']:.3f} mm after {rows[4]['iterations'] / 1e6:g}M.")
    tab = md_table(["network", "K", "iterations", "LMS %", "ripple RMS [mm]", "dominant harmonic",
                    "harmonic centroid", "train s"], table)
    return write_summary(out_dir, NAME, ours=ours, verdict=verdict, table=tab,
                         record={"networks": rows, "centroid_k_corr": corr, "ripple_falls_with_iterations": amp_down,
                                 "ripple_frequency_grows_with_k": freq_up},
                         files=["table1.csv", "fig8_paths.csv", "fig8.png"]
                         + ([f"{r['network'].lower()}.npz" for r in rows] if save_weights else []), quick=quick)
