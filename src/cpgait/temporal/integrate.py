"""Fixed-step classical Runge-Kutta (RK4), the integrator of every temporal source.

The oscillators run at the control period, so the step is fixed: one call advances the state by
one control step. Pure functions: state in, state out, no hidden state.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

Derivative = Callable[..., np.ndarray]


def rk4_step(f: Derivative, y: np.ndarray, dt: float, *args) -> np.ndarray:
    """One RK4 step of the autonomous system ``dy/dt = f(y, *args)``.

    Args:
        f: the vector field; takes ``y`` (any shape) and ``args``, returns an array of y's shape.
        y: the state (any shape, e.g. ``(batch, n_nodes, 2)``).
        dt: the step [s].
    Returns:
        the state after ``dt``, same shape as ``y``.
    """
    k1 = f(y, *args)
    k2 = f(y + 0.5 * dt * k1, *args)
    k3 = f(y + 0.5 * dt * k2, *args)
    k4 = f(y + dt * k3, *args)
    return y + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def rk4_trajectory(f: Derivative, y0: np.ndarray, dt: float, n_steps: int, *args) -> np.ndarray:
    """Integrate ``n_steps`` RK4 steps; returns the states ``(n_steps + 1, *y0.shape)``, y0 first."""
    out = np.empty((n_steps + 1,) + np.shape(y0))
    out[0] = y0
    y = np.asarray(y0, dtype=float)
    for k in range(n_steps):
        y = rk4_step(f, y, dt, *args)
        out[k + 1] = y
    return out


def phase_of(xy: np.ndarray, center=(0.0, 0.0), direction: float = 1.0) -> np.ndarray:
    """Phase read-out in [0, 1) of 2-D state vectors by atan2 (section 4.1).

    Args:
        xy: ``(..., 2)`` vectors.
        center: the point the cycle turns around (the origin for ACPO and UV).
        direction: +1 when the cycle turns counter-clockwise, -1 for clockwise.
    Returns:
        ``(...)`` phases in [0, 1), increasing with time.
    """
    xy = np.asarray(xy, dtype=float)
    ang = np.arctan2(direction * (xy[..., 1] - center[1]), xy[..., 0] - center[0])
    return np.mod(ang / (2.0 * np.pi), 1.0)


def normalise(xy: np.ndarray, radius: float = 1.0, eps: float = 1e-12) -> np.ndarray:
    """The optional normalisation stage of section 4.2 (Fig. 9): rescale each ``(..., 2)`` vector to
    length ``radius`` so gait-change amplitude swings do not reach the spatial subsystem."""
    xy = np.asarray(xy, dtype=float)
    r = np.linalg.norm(xy, axis=-1, keepdims=True)
    return radius * xy / np.maximum(r, eps)
