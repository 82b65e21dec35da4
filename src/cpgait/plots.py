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
