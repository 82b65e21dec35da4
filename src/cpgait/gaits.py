"""Gaits as phase relations between legs (sections 4.1 and 5.1, Fig. 12).

A gait is a vector of per-leg phase offsets: the phase lag of each leg behind leg 1 (LF), in
cycles, in [0, 1). The temporal subsystem locks its oscillators to those offsets; the support
factor beta (how long each foot is down, as a fraction of the cycle) is applied afterwards by the
companding curve (Eq. 4.1), so one offset pattern serves a range of beta.

The *wave gait* family works for any even number of legs (docs/conventions.md): successive
ipsilateral legs, front to back, lag by beta; contralateral legs differ by half a cycle.
beta = 0.75 gives the quadruped crawl and beta = 0.5 the hexapod tripod.
Offsets of the other gaits are in leg order of :func:`cpgait.legs.leg_names`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .companding import check_beta, compand, in_stance
from .errors import CpgaitError, check_choice
from .legs import check_leg_count, leg_names

#: A gait with this many feet or fewer in planned support at some phase of its cycle balances only
#: dynamically (a trot's or a pace's pair, a bound's): it gets the start ramp, the foot placement
#: and no stability-loop integral by default (:func:`cpgait.pipeline.config.resolve`).
DYNAMIC_MAX_FEET_DOWN = 2

def wave_offsets(beta: float, n_legs: int) -> np.ndarray:
    """Wave-gait offsets ``(n_legs,)`` in [0, 1): left leg of pair k lags ``k * beta``; right = left + 0.5."""
    n = check_leg_count(n_legs)
    pairs = np.arange(n // 2)
    left = np.mod(pairs * beta, 1.0)
    out = np.empty(n)
    out[0::2] = left
    out[1::2] = np.mod(left + 0.5, 1.0)
    return out


def _fixed(*offsets: float) -> Callable[[float, int], np.ndarray]:
    table = np.array(offsets, dtype=float)

    def offsets_fn(beta: float, n_legs: int) -> np.ndarray:
        return table.copy()

    return offsets_fn


@dataclass(frozen=True)
class GaitSpec:
    """A named gait.

    Attributes:
        name: registry key.
        description: one line for ``cpgait gaits``.
        beta_range: (lo, hi), the support factors the gait is meant for (inclusive).
        default_beta: the beta used when none is given.
        legs: the leg counts it is defined for; ``None`` means any even number >= 4.
        offsets_fn: ``(beta, n_legs) -> (n_legs,)`` phase lags behind LF, in cycles.
        default_frequency_hz: the stepping frequency [Hz] on the built-in robots when none is given
            (another robot's is scaled to its size, :mod:`cpgait.robots.similarity`): 0.5 for the
            statically stable gaits, :data:`DYNAMIC_FREQUENCY_HZ` for those with two feet or fewer
            down, which balance only by stepping fast (docs/gaits.md).
    """

    name: str
    description: str
    beta_range: tuple[float, float]
    default_beta: float
    legs: tuple[int, ...] | None
    offsets_fn: Callable[[float, int], np.ndarray] = field(repr=False)
    default_frequency_hz: float = 0.5

    def allows(self, n_legs: int) -> bool:
        """Whether the gait is defined for ``n_legs`` legs (``legs`` None: for any count)."""
        return self.legs is None or n_legs in self.legs

    def check(self, beta: float, n_legs: int, name: str = "beta") -> float:
        """Validate ``beta`` and ``n_legs`` for this gait; returns beta as float. ``name``: how the
        message calls the value (a CLI flag such as ``--switch-beta``)."""
        n = check_leg_count(n_legs)
        if not self.allows(n):
            allowed = ", ".join(str(k) for k in self.legs)
            raise CpgaitError(f"gait {self.name!r} is defined for {allowed} legs, not legs = {n}")
        b = check_beta(beta, name)
        lo, hi = self.beta_range
        if not lo <= b <= hi:
            raise CpgaitError(f"{name} = {b:g} is outside the range [{lo:g}, {hi:g}] of gait {self.name!r}")
        return b

    def min_feet_down(self, beta: float | None = None, n_legs: int = 4, samples: int = 1000) -> int:
        """The fewest feet in planned support over a cycle at ``beta`` (default: ``default_beta``),
        sampled at ``samples`` phases: 2 or fewer is a gait that balances only dynamically."""
        b = self.default_beta if beta is None else beta
        t = (np.arange(samples)[:, None] + 0.5) / samples   # mid-samples: no lift-off exactly on one
        raw = np.mod(t - self.offsets(b, n_legs)[None, :], 1.0)   # each leg's phase: LF's less its offset
        return int(in_stance(compand(raw, b)).sum(axis=1).min())

    def is_dynamic(self, beta: float | None = None, n_legs: int = 4) -> bool:
        """Whether the gait at ``beta`` has :data:`DYNAMIC_MAX_FEET_DOWN` feet or fewer in planned
        support at some phase (:meth:`min_feet_down`): it balances only by stepping."""
        return self.min_feet_down(beta, n_legs) <= DYNAMIC_MAX_FEET_DOWN

    def offsets(self, beta: float | None = None, n_legs: int = 4) -> np.ndarray:
        """Validated per-leg offsets ``(n_legs,)`` in [0, 1) for this beta (default: ``default_beta``)."""
        b = self.check(self.default_beta if beta is None else beta, n_legs)
        return np.mod(np.asarray(self.offsets_fn(b, n_legs), dtype=float), 1.0)


_GAITS: dict[str, GaitSpec] = {}


def register_gait(spec: GaitSpec) -> GaitSpec:
    """Add a gait to the registry (a new gait is one call; names must be unique)."""
    if spec.name in _GAITS:
        raise CpgaitError(f"gait {spec.name!r} is already registered")
    _GAITS[spec.name] = spec
    return spec


def get_gait(name: str) -> GaitSpec:
    """The registered gait called ``name``; an unknown name lists the known ones."""
    check_choice("gait", name, _GAITS)
    return _GAITS[name]


def gait_names() -> tuple[str, ...]:
    """Names of every registered gait, in registration order."""
    return tuple(_GAITS)


def gait_offsets(name: str, beta: float | None, n_legs: int) -> np.ndarray:
    """Shorthand: ``get_gait(name).offsets(beta, n_legs)``."""
    return get_gait(name).offsets(beta, n_legs)


def gait_table(name: str, beta: float | None, n_legs: int) -> dict[str, float]:
    """Offsets by leg name, for reports."""
    return dict(zip(leg_names(n_legs), gait_offsets(name, beta, n_legs).tolist()))


#: The built-ins' default stepping frequency [Hz] of the dynamic gaits (trot, pace, bound, gallops):
#: the built-in quadruped's trot at beta 0.5 keeps 0.8 % swing contact, roll and pitch within 3 deg
#: and 1.03 x the planned speed at 3 Hz (30 s, flat and 10 mm uneven ground), against 18-30 %
#: swing contact at 0.5-2 Hz (docs/gaits.md). The pace, bound and gallops take it too, untried at
#: it as the others are measured (a static 0.5 Hz leaves them no chance).
DYNAMIC_FREQUENCY_HZ = 3.0

# --- the registry ---------------------------------------------------------------------------
# Quadruped offsets are in the order LF RF LH RH, hexapod ones in LF RF LM RM LH RH.
register_gait(GaitSpec(
    "wave", "wave gait, any even leg count: ipsilateral legs lag by beta front to back, "
    "contralateral by 0.5 (beta 0.75 = the chapter's quadruped crawl, 0.5 = hexapod tripod; default 0.85, "
    "at which the quadruped's crawl does not tip: docs/physics-walk.md)",
    (0.5, 0.98), 0.85, None, wave_offsets))
register_gait(GaitSpec(
    "crawl", "quadruped crawl: LF, RH, RF, LH in turn, one foot in the air at a time (wave gait)",
    (0.75, 0.98), 0.85, (4,), wave_offsets))
register_gait(GaitSpec(
    "trot", "quadruped trot: diagonal pairs (LF+RH, RF+LH) in phase, the pairs half a cycle apart",
    (0.4, 0.8), 0.5, (4,), _fixed(0.0, 0.5, 0.5, 0.0), DYNAMIC_FREQUENCY_HZ))
register_gait(GaitSpec(
    "pace", "quadruped pace: lateral pairs (LF+LH, RF+RH) in phase, the pairs half a cycle apart",
    (0.4, 0.8), 0.5, (4,), _fixed(0.0, 0.5, 0.0, 0.5), DYNAMIC_FREQUENCY_HZ))
register_gait(GaitSpec(
    "bound", "quadruped bound: the front pair and the hind pair each in phase, half a cycle apart",
    (0.3, 0.7), 0.5, (4,), _fixed(0.0, 0.0, 0.5, 0.5), DYNAMIC_FREQUENCY_HZ))
register_gait(GaitSpec(
    "transverse_gallop", "quadruped transverse gallop: LF, RF, then LH, RH (leads on the same "
    "side; offsets after Hildebrand)", (0.2, 0.6), 0.4, (4,), _fixed(0.0, 0.1, 0.5, 0.6), DYNAMIC_FREQUENCY_HZ))
register_gait(GaitSpec(
    "rotary_gallop", "quadruped rotary gallop: LF, RF, then RH, LH (footfalls go round the body; "
    "offsets after Hildebrand)", (0.2, 0.6), 0.4, (4,), _fixed(0.0, 0.1, 0.6, 0.5), DYNAMIC_FREQUENCY_HZ))
register_gait(GaitSpec(
    "tripod", "hexapod tripod: LF+RM+LH and RF+LM+RH alternate, three feet always down",
    (0.5, 0.7), 0.5, (6,), _fixed(0.0, 0.5, 0.5, 0.0, 0.0, 0.5)))
register_gait(GaitSpec(
    "tetrapod", "hexapod tetrapod: diagonal leg pairs (LF+RM, LH+RF, LM+RH) step in turn, "
    "four feet always down", (0.667, 0.85), 0.667, (6,),
    _fixed(0.0, 1 / 3, 2 / 3, 0.0, 1 / 3, 2 / 3)))
register_gait(GaitSpec(
    "ripple", "hexapod ripple: a wave on each side, the sides half a cycle apart (wave gait "
    "offsets at beta = 2/3)", (0.6, 0.85), 0.667, (6,),
    lambda beta, n: wave_offsets(2 / 3, n)))
