"""The one exception type users see, the checks that raise it, and how messages name an input.

Every public boundary validates its input with these helpers so that a bad value gives a
one-line message in one style::

    <name> <value>: <what is wrong>; <what is allowed>      (a flag:  --beta 2: out of range; ...)
    <name> = <value>: <what is wrong>; <what is allowed>    (a key:   [base] duration_s = 1e+12: ...)

``<name>`` is what the user typed: code names an input by its internal name (``duration_s``,
``timestep_s``, ``legs``) and :func:`label` turns it into the flag, or the file, table and key,
that the caller registered with :func:`labelled` (the CLI registers every flag of the running
command, see :mod:`cpgait.cli`). The CLI prints ``cpgait <command>: error: <message>`` and exits
with status 2; it never shows a traceback for a :class:`CpgaitError`.
"""

from __future__ import annotations

import contextlib
import contextvars
import math
from typing import Iterable

import numpy as np


class CpgaitError(ValueError):
    """A user-facing error: bad input, bad configuration, or a run that cannot proceed."""


# ---- naming an input ------------------------------------------------------------------------------

_LABELS: contextvars.ContextVar[dict] = contextvars.ContextVar("cpgait_labels", default={})


def label(name: str) -> str:
    """How messages call input ``name`` right now: the flag (or file, table and key) registered
    with :func:`labelled`, else ``name`` itself."""
    return _LABELS.get().get(name, name)


@contextlib.contextmanager
def labelled(labels: dict[str, str] | None):
    """Within the block, messages call input ``k`` ``labels[k]`` (e.g. ``{"duration_s": "--duration"}``)."""
    token = _LABELS.set({**_LABELS.get(), **(labels or {})})
    try:
        yield
    finally:
        _LABELS.reset(token)


def show_value(value) -> str:
    """A value as a message shows it: numbers with ``%g``, an array by its size and what is bad in
    it (never its elements), anything else by ``repr``."""
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value)).lower()
    if isinstance(value, (float, np.floating)):
        return f"{float(value):g}"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (np.ndarray, list, tuple)) and np.size(value) > 4:
        arr = np.asarray(value)
        text = f"<array of shape {arr.shape}"
        if arr.dtype.kind in "fc":
            bad = int(np.size(arr) - np.count_nonzero(np.isfinite(arr)))
            text += f", {bad} not finite" if bad else ""
        return text + ">"
    if isinstance(value, (np.ndarray, list, tuple)):
        return "(" + ", ".join(show_value(v) for v in np.asarray(value).ravel().tolist()) + ")"
    return repr(value)


def shown(name: str, value) -> str:
    """``--flag VALUE`` for a flag, ``key = VALUE`` for any other name (a file's key, a field)."""
    lab = label(name)
    sep = " " if lab.startswith("-") else " = "
    return f"{lab}{sep}{show_value(value)}"


def bad_value(name: str, value, problem: str, allowed: str = "") -> CpgaitError:
    """The error for input ``name`` (labelled) holding ``value``: ``<name> <value>: problem; allowed``."""
    return CpgaitError(f"{shown(name, value)}: {problem}" + (f"; {allowed}" if allowed else ""))


def one_line(message: str) -> str:
    """``message`` on one line (whitespace runs, newlines included, become one space)."""
    return " ".join(str(message).split())


# ---- checks ----------------------------------------------------------------------------------------

def check_finite(name: str, value) -> None:
    """Raise if ``value`` (a scalar or array) holds NaN or inf."""
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise bad_value(name, value, "not finite (NaN or inf)", "finite numbers are required")


def _interval(lo, hi, lo_open=False, hi_open=False) -> str:
    if lo is not None and hi is not None:
        return f"in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
    if lo is not None:
        return f"{'>' if lo_open else '>='} {lo:g}"
    if hi is not None:
        return f"{'<' if hi_open else '<='} {hi:g}"
    return "finite"


def check_range(name: str, value: float, lo: float | None = None, hi: float | None = None,
                lo_open: bool = False, hi_open: bool = False, unit: str = "") -> float:
    """Check ``lo <= value <= hi`` (open ends where asked) and finiteness; return ``float(value)``."""
    allowed = "must be " + _interval(lo, hi, lo_open, hi_open) + (f" [{unit}]" if unit else "")
    if isinstance(value, (bool, np.bool_, str)):
        raise bad_value(name, value, "not a number", allowed)
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise bad_value(name, value, "not a number", allowed) from None
    if not math.isfinite(v):
        raise bad_value(name, value, "not finite", allowed)
    bad_lo = lo is not None and (v <= lo if lo_open else v < lo)
    bad_hi = hi is not None and (v >= hi if hi_open else v > hi)
    if bad_lo or bad_hi:
        raise bad_value(name, v, "out of range", allowed)
    return v


def check_positive(name: str, value: float, unit: str = "") -> float:
    """Check ``value > 0`` and finite."""
    return check_range(name, value, lo=0.0, lo_open=True, unit=unit)


def check_int(name: str, value, lo: int | None = None, hi: int | None = None) -> int:
    """Check that ``value`` is an integer in ``[lo, hi]``; return it as an ``int``."""
    allowed = "must be an integer" + ("" if lo is None and hi is None else " " + _interval(lo, hi))
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer, float)):
        raise bad_value(name, value, "not an integer", allowed)
    if isinstance(value, float) and (not math.isfinite(value) or value != int(value)):
        raise bad_value(name, value, "not an integer", allowed)
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise bad_value(name, v, "out of range", allowed)
    return v


def check_seed(name: str, value) -> int:
    """A random seed: an integer >= 0, the same rule for every command (numpy's generators refuse
    negative seeds; ``WalkConfig.seed`` has the same range)."""
    return check_int(name, value, lo=0)


def check_choice(name: str, value: str, choices: Iterable[str], what: str | None = None) -> str:
    """Check that ``value`` is one of ``choices``; the message lists the known ones. ``what``: the
    kind of thing (``gait``), for the message; default ``name``."""
    choices = list(choices)
    if value not in choices:
        what = what or ("value" if name.startswith("-") else name)
        raise bad_value(name, value, f"unknown {what}", f"known: {', '.join(map(str, choices))}")
    return value


def check_shape(name: str, arr: np.ndarray, expected: tuple) -> None:
    """Check an array's trailing shape; ``None`` in ``expected`` matches any size."""
    shape = np.shape(arr)
    if len(shape) < len(expected) or any(
        e is not None and s != e for s, e in zip(shape[len(shape) - len(expected):], expected)
    ):
        exp = "(..., " + ", ".join("*" if e is None else str(e) for e in expected) + ")"
        raise CpgaitError(f"{label(name)} has shape {shape}; expected {exp}")


GIB = float(2**30)


def check_size(what: str, needed_bytes: float, limit_bytes: float, setters: str) -> None:
    """Refuse a run whose arrays would take more than ``limit_bytes``: the message gives the memory
    it would need and the inputs that set it (``setters``, e.g. ``--duration and --legs``)."""
    if needed_bytes > limit_bytes:
        raise CpgaitError(f"{what} would need {needed_bytes / GIB:.3g} GiB of memory; at most "
                          f"{limit_bytes / GIB:g} GiB are allowed: lower {setters}")


class WriteError(CpgaitError):
    """Results that could not be written (a full disk, a folder that became read-only): the message
    says what was kept and where. The CLI exits with status 1 (a fault, not a bad input)."""

    exit_status = 1
