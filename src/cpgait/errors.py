"""The one exception type users see, and the checks that raise it.

Every public boundary validates its input with these helpers so that a bad value gives a
one-line message naming the field, the value and what is allowed. The CLI prints the message
and exits with status 2; it never shows a traceback for a :class:`CpgaitError`.
"""

from __future__ import annotations

import math
from typing import Iterable

import numpy as np


class CpgaitError(ValueError):
    """A user-facing error: bad input, bad configuration, or a run that cannot proceed."""


def check_finite(name: str, value) -> None:
    """Raise if ``value`` (a scalar or array) holds NaN or inf."""
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise CpgaitError(f"{name} = {value!r} is not finite; a finite number is required")


def check_range(name: str, value: float, lo: float | None = None, hi: float | None = None,
                lo_open: bool = False, hi_open: bool = False) -> float:
    """Check ``lo <= value <= hi`` (open ends where asked) and finiteness; return ``float(value)``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise CpgaitError(f"{name} = {value!r} is not a number") from None
    if not math.isfinite(v):
        raise CpgaitError(f"{name} = {value!r} is not finite; a finite number is required")
    bad_lo = lo is not None and (v <= lo if lo_open else v < lo)
    bad_hi = hi is not None and (v >= hi if hi_open else v > hi)
    if bad_lo or bad_hi:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        lo_s = "-inf" if lo is None else f"{lo:g}"
        hi_s = "inf" if hi is None else f"{hi:g}"
        raise CpgaitError(f"{name} = {v:g} is outside the allowed range {left}{lo_s}, {hi_s}{right}")
    return v


def check_positive(name: str, value: float) -> float:
    """Check ``value > 0`` and finite."""
    return check_range(name, value, lo=0.0, lo_open=True)


def check_choice(name: str, value: str, choices: Iterable[str]) -> str:
    """Check that ``value`` is one of ``choices``; the message lists the known ones."""
    choices = list(choices)
    if value not in choices:
        raise CpgaitError(f"unknown {name} {value!r}; known: {', '.join(choices)}")
    return value


def check_shape(name: str, arr: np.ndarray, expected: tuple) -> None:
    """Check an array's trailing shape; ``None`` in ``expected`` matches any size."""
    shape = np.shape(arr)
    if len(shape) < len(expected) or any(
        e is not None and s != e for s, e in zip(shape[len(shape) - len(expected):], expected)
    ):
        exp = "(..., " + ", ".join("*" if e is None else str(e) for e in expected) + ")"
        raise CpgaitError(f"{name} has shape {shape}; expected {exp}")


class WriteError(CpgaitError):
    """Results that could not be written (a full disk, a folder that became read-only): the message
    says what was kept and where. The CLI exits with status 1 (a fault, not a bad input)."""

    exit_status = 1
