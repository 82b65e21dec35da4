"""A leg's dimensions and joint limits: its link lengths, the joint ranges of its knee branch, and the
margin of joint angles to the limits (``leg`` a :class:`~cpgait.robots.spec.LegSpec`)."""

from __future__ import annotations

import numpy as np

from ..errors import CpgaitError


def _lengths(leg):
    return float(leg.coxa_m), float(leg.femur_m), float(leg.tibia_m)


def _limits(leg):
    return np.asarray(leg.lower_rad, dtype=float), np.asarray(leg.upper_rad, dtype=float)


def _branch_limits(leg, knee: str):
    """Joint limits ``lo (3,)``, ``hi (3,)`` of the knee branch: the tibia range cut at 0."""
    lo, hi = _limits(leg)
    if knee == "up":
        hi = np.array([hi[0], hi[1], min(hi[2], 0.0)])
    else:
        lo = np.array([lo[0], lo[1], max(lo[2], 0.0)])
    if lo[2] > hi[2]:
        raise CpgaitError(f"knee = {knee!r} needs tibia angles {'< 0' if knee == 'up' else '> 0'}, but the "
                          f"tibia limits are [{np.degrees(leg.lower_rad[2]):g}, "
                          f"{np.degrees(leg.upper_rad[2]):g}] deg")
    return lo, hi


def _knee_of(leg, knee):
    k = leg.knee if knee is None else knee
    if k not in ("up", "down"):
        raise CpgaitError(f"knee = {k!r} is not allowed; 'up' or 'down' is required")
    return k


def joint_margin_rad(leg, q) -> np.ndarray:
    """Distance [rad] of each joint angle ``q (..., 3)`` to its nearer limit (negative = outside)."""
    lo, hi = _limits(leg)
    q = np.asarray(q, dtype=float)
    return np.minimum(q - lo, hi - q)
