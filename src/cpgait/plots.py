"""Every figure of cpgait. The only module that imports matplotlib (Agg backend, PNG files)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _save(fig, path: Path, title: str = "", title_size: float | None = None) -> None:
    """The end of every figure: the optional overall title, a tight layout, the PNG, and close."""
    if title:
        fig.suptitle(title, fontsize=title_size)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _stance_bars(ax, t: np.ndarray, stance: np.ndarray, names) -> None:
    """Gait diagram: a black bar per leg where the foot is in support (legs top to bottom)."""
    n = stance.shape[1]
    for i in range(n):
        s = stance[:, i].astype(int)
        edges = np.flatnonzero(np.diff(np.concatenate(([0], s, [0]))))
        for a, b in zip(edges[0::2], edges[1::2]):
            t0, t1 = t[a], t[min(b, len(t) - 1)]
            ax.broken_barh([(t0, t1 - t0)], (n - 1 - i - 0.4, 0.8), facecolors="0.15")
    ax.set_yticks(range(n))
    ax.set_yticklabels(list(reversed(names)))
    ax.set_xlim(t[0], t[-1])
    ax.set_xlabel("time [s]")
    ax.set_title("gait diagram (bars: foot in support)")


def plot_phases(path: Path, t, signal, phase, stance, names, title: str = "") -> None:
    """``phases.png``: oscillator outputs (x components), raw phases and the gait diagram.

    Args: t ``(T,)`` [s]; signal ``(T, N, d)``; phase, stance ``(T, N)``; names: leg names.
    """
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    for i, name in enumerate(names):
        axes[0].plot(t, signal[:, i, 0], label=name, lw=1.2)
        axes[1].plot(t, phase[:, i], lw=1.0, label=name)
    axes[0].set_ylabel("x (first state component)")
    axes[0].legend(ncol=len(names), fontsize=8, loc="upper right")
    axes[0].set_title(title or "temporal subsystem")
    axes[1].set_ylabel("raw phase [cycles]")
    _stance_bars(axes[2], t, stance, names)
    _save(fig, path)


def plot_gait_diagram(path: Path, t, stance, names, title: str = "") -> None:
    """``gait.png``: the gait diagram alone."""
    fig, ax = plt.subplots(figsize=(10, 0.5 * len(names) + 1.5))
    _stance_bars(ax, t, stance, names)
    if title:
        ax.set_title(title)
    _save(fig, path)


def plot_feet(path: Path, feet_body, feet_world, contact, t, names, n_polygons: int = 6, title: str = "") -> None:
    """``feet.png``: foot paths in the body frame (side view x-z, the chapter's Z-Y plane of Fig. 8)
    and in the world's ground plane (top view x-y) with support polygons at a few instants.

    Args: feet_body, feet_world ``(T, N, 3)`` [m]; contact ``(T, N)`` bool; t ``(T,)`` [s].
    """
    from .stability.geometry import support_polygon

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(13, 5.5))
    for i, name in enumerate(names):
        x0 = 0.5 * (feet_body[:, i, 0].max() + feet_body[:, i, 0].min())
        ax1.plot(1e3 * (feet_body[:, i, 0] - x0), 1e3 * feet_body[:, i, 2], lw=1.2, label=name)
        ax2.plot(1e3 * feet_world[:, i, 0], 1e3 * feet_world[:, i, 1], lw=0.8)
    ax1.set_xlabel("x forward [mm], relative to the middle of each foot's stroke (body frame)")
    ax1.set_ylabel("z up [mm] (body frame)")
    ax1.set_title("foot paths, side view (the chapter's Z-Y plane)")
    ax1.legend(fontsize=8, ncol=2)
    ax1.set_aspect("equal", adjustable="datalim")
    idx = np.linspace(0, len(t) - 1, n_polygons + 2).astype(int)[1:-1]
    cmap = plt.get_cmap("viridis")
    for j, k in enumerate(idx):
        poly = support_polygon(feet_world[k, :, :2], contact[k])
        if len(poly) >= 3:
            closed = np.vstack((poly, poly[:1]))
            ax2.fill(1e3 * closed[:, 0], 1e3 * closed[:, 1], alpha=0.15, color=cmap(j / max(1, len(idx) - 1)))
            ax2.plot(1e3 * closed[:, 0], 1e3 * closed[:, 1], lw=1.0, color=cmap(j / max(1, len(idx) - 1)),
                     label=f"support t={t[k]:.1f} s")
    ax2.set_xlabel("x [mm] (world)")
    ax2.set_ylabel("y [mm] (world)")
    ax2.set_title("feet on the ground plane, support polygons")
    ax2.set_aspect("equal", adjustable="datalim")
    if ax2.get_legend_handles_labels()[0]:
        ax2.legend(fontsize=7, loc="best")
    else:   # a trot or a pace: two feet down, a line of support
        ax2.text(0.02, 0.02, "no support polygon of 3 or more feet at the sampled instants", transform=ax2.transAxes,
                 fontsize=8)
    _save(fig, path, title)


def plot_ssm(path: Path, t, series: dict, title: str = "", bound=None, stance=None, contact=None,
             leg_names=None) -> None:
    """``ssm.png``: static stability margin(s) over time. ``series``: label -> ``(T,)`` [m];
    ``bound`` (T,) [m]: the largest margin any point could have had on each step's support, dashed.
    With ``stance`` and ``contact`` (T, N) bool and ``leg_names``, a panel below shows each leg's
    planned support (light) against its measured contact (dark), on the same time axis."""
    if stance is None or contact is None:
        fig, ax = plt.subplots(figsize=(10, 4))
    else:
        fig, (ax, ax_c) = plt.subplots(2, 1, figsize=(10, 6), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
        stance, contact = np.asarray(stance, dtype=bool), np.asarray(contact, dtype=bool)
        n = stance.shape[1]
        for i in range(n):
            y = n - 1 - i
            ax_c.fill_between(t, y - 0.4, y + 0.4, where=stance[:, i], color="0.8", step="post", lw=0,
                              label="planned support" if i == 0 else None)
            ax_c.fill_between(t, y - 0.2, y + 0.2, where=contact[:, i], color="0.15", step="post", lw=0,
                              label="measured contact" if i == 0 else None)
        ax_c.set_yticks(range(n))
        ax_c.set_yticklabels(list(leg_names)[::-1] if leg_names is not None else range(n - 1, -1, -1))
        ax_c.set_xlabel("time [s]")
        ax_c.legend(fontsize=8, loc="upper right", ncol=2)
    if bound is not None:
        ax.plot(t, 1e3 * np.asarray(bound), color="0.5", lw=0.9, ls="--", label="bound (best point of the support)")
    for label, v in series.items():
        ax.plot(t, 1e3 * np.asarray(v), lw=1.0, label=label)
    ax.axhline(0.0, color="k", lw=0.8)
    if stance is None or contact is None:
        ax.set_xlabel("time [s]")
    ax.set_ylabel("SSM [mm]")
    ax.set_title(title or "static stability margin (McGhee & Frank 1968)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    _save(fig, path)


# --------------------------------------------------------------------------- reproductions (cpgait reproduce)
def plot_training_curves(path: Path, curves: dict, *, ylabel: str = "LMS error [%]", title: str = "") -> None:
    """Fig. 5: training error against epoch. ``curves``: label -> ``(epochs (E,), error (E,))``."""
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for label, (x, y) in curves.items():
        ax.plot(x, y, lw=1.4, label=label)
    ax.set_yscale("log")
    ax.set_xlabel("epoch")
    ax.set_ylabel(ylabel)
    ax.set_title(title or "FFNN training error")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    _save(fig, path)


def plot_shape_modulation(path: Path, panels: dict, targets: dict, title: str = "") -> None:
    """Fig. 6: foot paths (side view, mm) at several ``mode`` values, one panel per network.

    panels: panel title -> {mode: ``(T, 2)`` path [mm]}; targets: label -> ``(T, 2)`` trained shapes [mm].
    """
    fig, axes = plt.subplots(1, len(panels), figsize=(6 * len(panels), 4.8), squeeze=False)
    cmap = plt.get_cmap("coolwarm")
    for ax, (name, paths) in zip(axes[0], panels.items()):
        modes = sorted(paths)
        for m in modes:
            s = (m - modes[0]) / max(modes[-1] - modes[0], 1e-9)
            p = paths[m]
            ax.plot(p[:, 0], p[:, 1], color=cmap(s), lw=1.3, label=f"mode {m:g}")
        for label, p in targets.items():
            ax.plot(p[:, 0], p[:, 1], "k--", lw=0.8, alpha=0.6)
        ax.set_title(name, fontsize=10)
        ax.set_xlabel("x forward [mm]")
        ax.set_ylabel("z up [mm]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.legend(fontsize=7, ncol=2)
    _save(fig, path, title)


def plot_nn_paths(path: Path, target, paths: dict, title: str = "") -> None:
    """Fig. 8: one panel per network, its foot path against the target in the Z-Y plane.

    target ``(T, 2)`` and paths (label -> ``(T, 2)``): (x forward, z up) [mm].
    """
    n = len(paths)
    fig, axes = plt.subplots(1, n, figsize=(3.6 * n, 3.8), squeeze=False, sharey=True)
    for ax, (label, p) in zip(axes[0], paths.items()):
        ax.plot(target[:, 0], target[:, 1], "k--", lw=0.9, label="target")
        ax.plot(p[:, 0], p[:, 1], lw=1.2, color="C3", label="network")
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("x forward [mm]")
        ax.set_aspect("equal", adjustable="datalim")
    axes[0][0].set_ylabel("z up [mm]")
    axes[0][0].legend(fontsize=7)
    _save(fig, path, title, title_size=10)


def plot_acpo_magnitude(path: Path, t, raw, normalised, names, switch_t=None, title: str = "") -> None:
    """Fig. 9: ACPO node vector magnitude ``(T, N)`` over time ``(T,)`` [s], raw and after normalisation."""
    fig, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for ax, data, label in ((axes[0], raw, "without normalisation"), (axes[1], normalised, "with normalisation")):
        for i, name in enumerate(names):
            ax.plot(t, data[:, i], lw=1.1, label=name)
        if switch_t is not None:
            ax.axvline(switch_t, color="k", ls=":", lw=0.9)
        ax.set_ylabel("|q|")
        ax.set_title(label, fontsize=10)
        ax.grid(alpha=0.3)
    axes[0].legend(ncol=len(names), fontsize=8)
    axes[1].set_xlabel("time [s]")
    _save(fig, path, title)


def plot_shoulder_acc(path: Path, t, series: dict, names, title: str = "") -> None:
    """Fig. 10: shoulder vertical acceleration per leg. series: label -> ``(T, N)`` [m/s^2]."""
    n = len(names)
    fig, axes = plt.subplots(n, 1, figsize=(10, 1.9 * n + 1), sharex=True, squeeze=False)
    for i, name in enumerate(names):
        ax = axes[i][0]
        for label, acc in series.items():
            ax.plot(t, acc[:, i], lw=0.8, label=label, alpha=0.85)
        ax.set_ylabel(f"{name} [m/s$^2$]")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8, ncol=len(series))
    axes[-1][0].set_xlabel("time [s]")
    _save(fig, path, title or "shoulder vertical accelerations")


def plot_table2(path: Path, conditions: list[str], controllers: list[str], ours: dict, ours_std: dict,
                published: dict, title: str = "") -> None:
    """``table2.png``: mean SSM per condition and controller, ours (bars, +- std over repeats) beside
    the chapter's published values (markers). ``ours``/``ours_std``/``published``: (condition, ctrl) -> mm."""
    n_c, n_k = len(conditions), len(controllers)
    width = 0.8 / n_k
    fig, ax = plt.subplots(figsize=(max(9, 1.6 * n_c), 5))
    x = np.arange(n_c)
    for j, k in enumerate(controllers):
        xs = x - 0.4 + width * (j + 0.5)
        vals = [ours.get((c, k), np.nan) for c in conditions]
        errs = [ours_std.get((c, k)) or 0.0 for c in conditions]
        bars = ax.bar(xs, vals, width, yerr=errs, capsize=2, label=f"{k} (ours)")
        pub = [published.get((c, k), np.nan) for c in conditions]
        ax.plot(xs, pub, "k_", markersize=14, markeredgewidth=2,
                label="published (chapter)" if j == 0 else None)
        del bars
    ax.set_xticks(x)
    ax.set_xticklabels([c.replace(" (", "\n(") for c in conditions], fontsize=8)
    ax.set_ylabel("average SSM [mm]")
    ax.set_title(title or "Table 2: average static stability margin by PCRG")
    ax.legend(fontsize=8, ncol=3)
    ax.grid(axis="y", alpha=0.3)
    _save(fig, path)


def plot_convergence(path: Path, generations, best, population_mean, title: str = "") -> None:
    """``convergence.png`` of ``cpgait optimize``: the best feasible objective so far and the mean of
    each generation's feasible candidates, per generation."""
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(generations, best, "-o", markersize=3, label="best so far")
    ax.plot(generations, population_mean, ".", alpha=0.6, label="generation mean (feasible)")
    ax.set_xlabel("generation")
    from matplotlib.ticker import MaxNLocator
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))   # generations are whole numbers
    ax.set_ylabel("objective")
    ax.set_title(title or "convergence")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    _save(fig, path)


def plot_pareto(path: Path, names, directions, objectives, feasible, front, title: str = "") -> None:
    """``pareto.png`` of a Pareto search: every evaluation (``objectives`` (n, k), ``feasible`` (n,)
    bools: infeasible ones grey crosses) and the front (``front`` (m, k)) highlighted and joined, in
    one panel for 2 objectives, in one panel per pair of objectives for more. ``names``,
    ``directions``: each objective's metric and ``maximize`` / ``minimize`` (the axis labels)."""
    k = len(names)
    pairs = [(i, j) for i in range(k) for j in range(i + 1, k)]
    cols = min(3, len(pairs))
    rows = -(-len(pairs) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 4.2 * rows), squeeze=False)
    for ax in axes.flat[len(pairs):]:
        ax.axis("off")
    objectives, front = np.asarray(objectives, float), np.asarray(front, float)
    feasible = np.asarray(feasible, bool)
    for ax, (i, j) in zip(axes.flat, pairs):
        ax.plot(objectives[~feasible, i], objectives[~feasible, j], "x", color="0.6", markersize=4,
                label="infeasible")
        ax.plot(objectives[feasible, i], objectives[feasible, j], "o", color="tab:blue", alpha=0.45,
                markersize=4, label="feasible")
        if len(front):
            order = np.argsort(front[:, i])
            line = "-o" if k == 2 else "o"   # a 2-D front is a staircase of points; a projection is not a line
            ax.plot(front[order, i], front[order, j], line, color="tab:red", markersize=6, label="Pareto front")
        ax.set_xlabel(f"{names[i]} ({directions[i]})")
        ax.set_ylabel(f"{names[j]} ({directions[j]})")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    _save(fig, path, title)


#: Cell colours of the gait atlas (:func:`plot_gait_atlas`).
ATLAS_COLOURS = {"executed": "#2e7d32", "walked": "#f9a825", "fell": "#c62828"}


def plot_gait_atlas(path: Path, table: dict, robots: list[str], feedback: list[str]) -> None:
    """``atlas.png``: one panel per robot (three to a row), its gaits (rows) by feedback setting (columns), each cell
    coloured executed / walked / fell and labelled with its speed over planned and swing contact.
    ``table``: (robot, gait, feedback) -> the cell's dict (``verdict``, ``speed_ratio``,
    ``swing_contact_fraction``)."""
    import matplotlib.patches as mpatches


    cols = min(3, len(robots))
    rows = -(-len(robots) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.4 * cols, 3.6 * rows + 0.8), squeeze=False)
    for ax in axes.flat[len(robots):]:
        ax.axis("off")
    for ax, robot in zip(axes.flat, robots):
        gaits = sorted({g for (r, g, _f) in table if r == robot})
        for i, gait in enumerate(gaits):
            for j, fb in enumerate(feedback):
                cell = table.get((robot, gait, fb))
                if cell is None:
                    continue
                ax.add_patch(mpatches.Rectangle((j, i), 0.95, 0.9, color=ATLAS_COLOURS[cell["verdict"]]))
                ax.text(j + 0.47, i + 0.45, f"{cell['speed_ratio']:.2f}\n{100 * cell['swing_contact_fraction']:.0f}%",
                        ha="center", va="center", fontsize=7, color="white")
        ax.set_xlim(0, len(feedback))
        ax.set_ylim(len(gaits), 0)
        ax.set_xticks([j + 0.47 for j in range(len(feedback))], feedback, rotation=30, ha="right")
        ax.set_yticks([i + 0.45 for i in range(len(gaits))], gaits, fontsize=8)
        ax.set_title(Path(robot).stem, fontsize=10)
        ax.set_xlabel("feedback")
    handles = [mpatches.Patch(color=c, label=k) for k, c in ATLAS_COLOURS.items()]
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=8)
    fig.suptitle("gait atlas: speed / planned and swing contact per cell (MuJoCo)", fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 0.95))
    fig.savefig(path, dpi=110)
    plt.close(fig)
