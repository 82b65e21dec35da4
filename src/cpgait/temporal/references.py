"""Model 1's simple temporal references (section 3.1, Fig. 2): the UV circle and the cyclic ramp.

Both are closed-form functions of time, so they need no integration; their "state" is the
running angle, which keeps the step API identical to the oscillators'.
"""

from __future__ import annotations

import numpy as np


def uv_circle(angle, a: float = 1.0, b: float = 1.0) -> np.ndarray:
    """Eq. 3.1 (errata: omega_s = omega_c = omega, phi_s = phi_c = phi): ``(U, V) = (A sin a, B cos a)``.

    Args:
        angle: ``omega t + phi`` [rad], any shape.
    Returns:
        ``(..., 2)`` the (U, V) vector: with A = B = 1 the unit circle, turning clockwise in the
        (U, V) plane as the angle grows.
    """
    angle = np.asarray(angle, dtype=float)
    return np.stack((a * np.sin(angle), b * np.cos(angle)), axis=-1)


def uv_phase(uv: np.ndarray) -> np.ndarray:
    """Phase in [0, 1) of UV vectors ``(..., 2)``: the angle omega t + phi modulo one cycle."""
    uv = np.asarray(uv, dtype=float)
    return np.mod(np.arctan2(uv[..., 0], uv[..., 1]) / (2.0 * np.pi), 1.0)


def ramp(angle) -> np.ndarray:
    """The cyclic ramp: ``(omega t + phi) / 2 pi`` modulo 1, a saw-tooth in [0, 1) (any shape)."""
    return np.mod(np.asarray(angle, dtype=float) / (2.0 * np.pi), 1.0)
