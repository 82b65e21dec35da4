"""Leg numbering, the one place it is defined (docs/conventions.md).

Legs are numbered as in the chapter: odd legs (1, 3, 5, ...) on the left, even legs on the right,
front to back. In code legs are 0-based: index ``i`` is chapter leg ``i + 1``; index ``2k`` is the
left leg of pair ``k`` and ``2k + 1`` the right leg. Pair 0 is the front (``F``), the last pair the
hind (``H``); a single middle pair is ``M``, several are ``M1``, ``M2``, ...

    quadruped  LF RF LH RH
    hexapod    LF RF LM RM LH RH
    octopod    LF RF LM1 RM1 LM2 RM2 LH RH
"""

from __future__ import annotations

from functools import lru_cache

from .errors import bad_value, check_int

JOINTS: tuple[str, str, str] = ("coxa", "femur", "tibia")
"""Joint names of every 3-DOF leg, proximal to distal: coxa (yaw), femur (pitch), tibia (pitch)."""


#: Most legs a robot may have (every stage and the trace grow with the legs; the chapter's robots have 4 and 6).
MAX_LEGS = 64


def check_leg_count(n_legs, name: str = "legs") -> int:
    """Return ``n_legs`` as an int if it is even and in ``[4, MAX_LEGS]``, else raise
    :class:`~cpgait.errors.CpgaitError` naming ``name``."""
    allowed = f"an even number in [4, {MAX_LEGS}] is required"
    n = check_int(name, n_legs)
    if n < 4 or n > MAX_LEGS or n % 2:
        raise bad_value(name, n, "out of range" if n % 2 == 0 else "not even", allowed)
    return n


@lru_cache(maxsize=None)
def leg_names(n_legs: int) -> tuple[str, ...]:
    """Names of the legs of an ``n_legs`` robot in chapter order (see module docstring)."""
    n = check_leg_count(n_legs)
    pairs = n // 2
    if pairs == 2:
        rows = ["F", "H"]
    elif pairs == 3:
        rows = ["F", "M", "H"]
    else:
        rows = ["F"] + [f"M{k}" for k in range(1, pairs - 1)] + ["H"]
    return tuple(f"{side}{row}" for row in rows for side in ("L", "R"))


def leg_side(index: int) -> int:
    """+1 for a left leg (even 0-based index), -1 for a right leg."""
    return 1 if index % 2 == 0 else -1


def leg_pair(index: int) -> int:
    """The pair (row) of a leg, 0 = front."""
    return index // 2
