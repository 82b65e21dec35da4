"""Support-factor companding of the phase (the chapter's Eq. 4.1, section 4.1, Fig. 7).

The raw phase ``x`` of a temporal reference runs uniformly over [0, 1). The companding curve maps
it to the *companded* phase ``c`` with two straight segments whose slopes are set by the support
factor ``beta``: the first fraction ``beta`` of the cycle is stretched onto the support half
``[0, 0.5)``, the rest onto the transfer half ``[0.5, 1)``. A leg is in support while
``c < 0.5``, so the fraction of time in support equals ``beta`` whatever the spatial subsystem
does, and no network needs retraining when beta changes.
"""

from __future__ import annotations

import numpy as np

from .errors import check_range

SUPPORT_END: float = 0.5
"""The companded phase at which support ends and transfer begins: a leg is in support while its
companded phase ``c < SUPPORT_END`` (the chapter's Eq. 4.1; docs/conventions.md)."""


def check_beta(beta: float, name: str = "beta") -> float:
    """Validate a support factor: finite and strictly inside (0, 1)."""
    return check_range(name, beta, 0.0, 1.0, lo_open=True, hi_open=True)


def compand(x, beta: float):
    """Eq. 4.1: companded phase c(x, beta).

    c = x / (2 beta)                                     for x <= beta
    c = x / (2 (1 - beta)) + (1 - beta / (1 - beta)) / 2  for x >  beta

    Args:
        x: raw phase, any shape, values in [0, 1).
        beta: support factor in (0, 1), or an array broadcastable against ``x``.
    Returns:
        the companded phase, same shape as ``x``, in [0, 1): continuous, monotone, c(0) = 0,
        c(beta) = 0.5 and c(1) = 1.
    """
    x = np.asarray(x, dtype=float)
    beta = np.asarray(beta, dtype=float)
    support = x / (2.0 * beta)
    transfer = x / (2.0 * (1.0 - beta)) + 0.5 * (1.0 - beta / (1.0 - beta))
    return np.where(x <= beta, support, transfer)


def expand(c, beta: float):
    """Inverse of Eq. 4.1: the raw phase x whose companded phase is ``c`` (same shapes)."""
    c = np.asarray(c, dtype=float)
    beta = np.asarray(beta, dtype=float)
    support = 2.0 * beta * c
    transfer = 2.0 * (1.0 - beta) * (c - 0.5 * (1.0 - beta / (1.0 - beta)))
    return np.where(c <= 0.5, support, transfer)


def in_stance(cphase):
    """Stance flag: True where the companded phase is in support, ``c < 0.5`` (same shape)."""
    return np.asarray(cphase) < SUPPORT_END
