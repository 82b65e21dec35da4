"""Every figure of cpgait. The only module that imports matplotlib (Agg backend, PNG files)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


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
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_gait_diagram(path: Path, t, stance, names, title: str = "") -> None:
    """``gait.png``: the gait diagram alone."""
    fig, ax = plt.subplots(figsize=(10, 0.5 * len(names) + 1.5))
    _stance_bars(ax, t, stance, names)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_feet(path: Path, feet_body, feet_world, contact, t, names, n_polygons: int = 6, title: str = "") -> None:
    """``feet.png``: foot paths in the body frame (side view x-z, the chapter's Z-Y plane of Fig. 8)
    and in the world's ground plane (top view x-y) with support polygons at a few instants.

    Args: feet_body, feet_world ``(T, N, 3)`` [m]; contact ``(T, N)`` bool; t ``(T,)`` [s].
    """
    from .stability import support_polygon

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
    ax2.legend(fontsize=7, loc="best")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_ssm(path: Path, t, series: dict, title: str = "") -> None:
    """``ssm.png``: static stability margin(s) over time. ``series``: label -> ``(T,)`` [m]."""
    fig, ax = plt.subplots(figsize=(10, 4))
    for label, v in series.items():
        ax.plot(t, 1e3 * np.asarray(v), lw=1.0, label=label)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("SSM [mm]")
    ax.set_title(title or "static stability margin (McGhee & Frank 1968)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
