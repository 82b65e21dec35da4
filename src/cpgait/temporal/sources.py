"""One step interface over every temporal source: ACPO network, UV circle, ramp, CTRNN pacemaker.

A source is an immutable description; its state is an explicit array the caller holds. Every
source offers the same four calls (the array API; the step loop runs each kind by its code):

    state = source.init_state(offsets, shift=0)   # (..., N, d) legs locked at the offsets, each
                                                  # phase advanced by shift [cycle] (a start jitter)
    state = source.step(state, dt, offsets)       # one control period
    source.phase(state)   -> (..., N)   raw phase in [0, 1), leg i = phase of LF - offset_i
    source.signal(state)  -> (..., N, d) what a neural spatial subsystem reads (d = 2, ramp 1)

and ``source.kernel_fields(offset_sets)``: its own fields of the compiled step loop's
:class:`cpgait.temporal._source_kernel.Temporal` (the others are placeholders).

Only the ACPO network is coupled: it re-locks to new ``offsets`` smoothly while running (a gait
change). The other sources are free-running per leg (Model 1's fixed offsets): they take the
offsets at ``init_state`` only, and ``coupled`` is False so a gait change is refused.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from .. import _control_kernel
from ..errors import check_choice, check_positive
from .acpo import ACPOParams, coupling_from_offsets, acpo_rk4_step, locked_radius, state_from_phases
from .ctrnn import CTRNNPacemaker, sigmoid
from .integrate import normalise, phase_of
from .references import ramp, uv_circle

SOURCE_ACPO, SOURCE_UV, SOURCE_RAMP, SOURCE_CTRNN = 0, 1, 2, 3

#: Every source kind and the code the compiled step loop (:mod:`cpgait.pipeline.step`) runs it by.
SOURCE_CODES = {"acpo": SOURCE_ACPO, "uv": SOURCE_UV, "ramp": SOURCE_RAMP, "ctrnn": SOURCE_CTRNN}

SOURCE_KINDS = tuple(SOURCE_CODES)


@dataclass(frozen=True)
class ACPOSource:
    """The ACPO network (Eq. 1.3-1.5) as a temporal source.

    Attributes:
        params: node parameters (omega, r0, g).
        topology: ``"all"`` (Eq. 1.5) or ``"ladder"`` (Fig. 12).
        coupling: total coupling weight per node [1/s].
        normalised: apply the normalisation stage of section 4.2 to :meth:`signal`.
    """

    params: ACPOParams
    topology: str = "all"
    coupling: float = 4.0
    normalised: bool = False
    kind: str = field(default="acpo", init=False)
    coupled: bool = field(default=True, init=False)
    dim: int = field(default=2, init=False)
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def terms(self, offsets: np.ndarray):
        """Rotation terms of the coupling graph for ``offsets`` ``(N,)`` or ``(B, N)`` (memoised;
        the same read-only array as last time, as :meth:`GaitSchedule.offsets_at` returns, is a hit
        without hashing)."""
        last = self._cache.get("last")
        if last is not None and last[0] is offsets:
            return last[1]
        off = np.asarray(offsets, dtype=float)
        key = off.tobytes() + bytes(str(off.shape), "ascii")
        hit = self._cache.get(key)
        if hit is None:
            if off.ndim == 1:
                hit = coupling_from_offsets(off, self.topology, self.coupling).rotation_terms()
            else:
                pairs = [coupling_from_offsets(o, self.topology, self.coupling).rotation_terms()
                         for o in off.reshape(-1, off.shape[-1])]
                hit = tuple(np.stack([p[k] for p in pairs]) for k in range(2))
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[key] = hit
        if isinstance(offsets, np.ndarray) and not offsets.flags.writeable:
            self._cache["last"] = (offsets, hit)
        return hit

    def kernel_fields(self, offset_sets: np.ndarray) -> dict:
        """Its fields of the step loop's ``Temporal``: the node parameters, the coupling weights and
        the coupling terms of each of the schedule's offset sets ``(S, N)``."""
        graphs = [coupling_from_offsets(off, self.topology, self.coupling) for off in offset_sets]
        terms = [g.rotation_terms() for g in graphs]
        return {"r0": float(self.params.r0), "g": float(self.params.g), "normalise": bool(self.normalised),
                "weights": np.array(graphs[0].weights, dtype=float),
                "terms_c": np.array([c for c, _ in terms], dtype=float),
                "terms_s": np.array([s for _, s in terms], dtype=float)}

    def with_frequency(self, frequency_hz: float) -> "ACPOSource":
        """The same network turning at ``frequency_hz`` (its state stays valid: phases continue)."""
        return dataclasses.replace(self, params=dataclasses.replace(self.params, omega=2.0 * np.pi * frequency_hz))

    def init_state(self, offsets, rng: np.random.Generator | None = None, shift=0.0) -> np.ndarray:
        """Locked state at ``offsets`` (radius at lock), each phase advanced by ``shift`` [cycle]
        (scalar or per leg), or random states when ``rng`` is given."""
        off = np.asarray(offsets, dtype=float)
        if rng is not None:
            from .acpo import random_state
            return random_state(rng, off.shape[-1], off.shape[:-1], self.params.r0)
        graph = coupling_from_offsets(off.reshape(-1, off.shape[-1])[0], self.topology, self.coupling)
        radius = locked_radius(self.params, graph)[0]
        return state_from_phases(np.asarray(shift, dtype=float) - off, radius)

    def step(self, state: np.ndarray, dt: float, offsets) -> np.ndarray:
        return acpo_rk4_step(state, dt, self.params, self.terms(offsets))

    def phase(self, state: np.ndarray) -> np.ndarray:
        if state.ndim == 3 and state.dtype == np.float64:  # (B, N, 2): the numba read-out
            out = np.empty(state.shape[:2])
            _control_kernel.phase_from_xy(state, out)
            return out
        return phase_of(state)

    def signal(self, state: np.ndarray) -> np.ndarray:
        return normalise(state, self.params.r0) if self.normalised else np.asarray(state)


@dataclass(frozen=True)
class _AngleSource:
    """Free-running references whose state is the running angle omega t + phi per leg."""

    omega: float

    coupled = False

    def __post_init__(self):
        check_positive("omega", self.omega)

    def init_state(self, offsets, rng: np.random.Generator | None = None, shift=0.0) -> np.ndarray:
        off = np.asarray(offsets, dtype=float)
        start = 2.0 * np.pi * (np.asarray(shift, dtype=float) - off)
        if rng is not None:
            start = start + rng.uniform(0.0, 2.0 * np.pi, off.shape[:-1] + (1,))
        return start

    def with_frequency(self, frequency_hz: float):
        return dataclasses.replace(self, omega=2.0 * np.pi * frequency_hz)

    def kernel_fields(self, offset_sets) -> dict:
        """None of its own: the step loop turns the angle at ``Temporal.omega``."""
        return {}

    def step(self, state, dt, offsets=None):
        return state + self.omega * dt

    def phase(self, state):
        return np.mod(np.asarray(state) / (2.0 * np.pi), 1.0)


@dataclass(frozen=True)
class UVSource(_AngleSource):
    """The UV circle of Eq. 3.1 (A = B = 1), one per leg, phase-shifted by the offsets."""

    kind = "uv"
    dim = 2

    def signal(self, state):
        return uv_circle(state)


@dataclass(frozen=True)
class RampSource(_AngleSource):
    """The cyclic ramp (Fig. 2), one per leg."""

    kind = "ramp"
    dim = 1

    def signal(self, state):
        return ramp(state)[..., None]


@dataclass(frozen=True)
class CTRNNSource:
    """A 2-neuron CTRNN pacemaker per leg (section 3.1), started at the legs' offsets."""

    pacemaker: CTRNNPacemaker
    kind: str = field(default="ctrnn", init=False)
    coupled: bool = field(default=False, init=False)
    dim: int = field(default=2, init=False)

    def init_state(self, offsets, rng: np.random.Generator | None = None, shift=0.0) -> np.ndarray:
        off = np.asarray(offsets, dtype=float) - np.asarray(shift, dtype=float)
        if rng is not None:
            off = off + rng.uniform(0.0, 1.0, off.shape[:-1] + (1,))
        return self.pacemaker.state_at_phase(-off)

    def kernel_fields(self, offset_sets) -> dict:
        """Its fields of the step loop's ``Temporal``: the pacemaker's kernel rows, its limit cycle's
        centre and direction."""
        pk = self.pacemaker.kernel
        rows = {"ctrnn_tau": pk.tau, "ctrnn_w": pk.weights, "ctrnn_bias": pk.bias, "ctrnn_input": pk.inputs,
                "ctrnn_center": pk.center}
        return {**{k: np.ascontiguousarray(v, dtype=float) for k, v in rows.items()},
                "ctrnn_direction": float(pk.direction)}

    def with_frequency(self, frequency_hz: float) -> "CTRNNSource":
        """The same network time-scaled to ``frequency_hz`` (the state stays on its limit cycle)."""
        return CTRNNSource(CTRNNPacemaker.from_params(self.pacemaker.params, frequency_hz))

    def step(self, state, dt, offsets=None):
        return self.pacemaker.step(state, dt)

    def phase(self, state):
        return self.pacemaker.phase(state)

    def signal(self, state):
        """The neurons' outputs sigma(y + theta), ``(..., N, 2)`` in (0, 1)."""
        return sigmoid(np.asarray(state) + self.pacemaker.params.bias)


def make_source(kind: str, frequency_hz: float, *, topology: str = "all", coupling: float = 4.0,
                gain: float = 20.0, normalised: bool = False, ctrnn: CTRNNPacemaker | None = None):
    """Build a temporal source by name (``acpo``, ``uv``, ``ramp``, ``ctrnn``) at ``frequency_hz``."""
    check_choice("temporal source", kind, SOURCE_KINDS)
    check_positive("frequency", frequency_hz)
    omega = 2.0 * np.pi * float(frequency_hz)
    if kind == "acpo":
        return ACPOSource(ACPOParams(omega=omega, g=gain), topology, coupling, normalised)
    if kind == "uv":
        return UVSource(omega)
    if kind == "ramp":
        return RampSource(omega)
    if ctrnn is None:
        from .ctrnn import BEER_1995_OSCILLATOR
        ctrnn = CTRNNPacemaker.from_params(BEER_1995_OSCILLATOR, frequency_hz)
    elif abs(ctrnn.frequency_hz - frequency_hz) > 1e-12:
        ctrnn = CTRNNPacemaker.from_params(ctrnn.params, frequency_hz)
    return CTRNNSource(ctrnn)
