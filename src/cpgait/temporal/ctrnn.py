"""Continuous-time recurrent neural networks (Beer; the chapter's Eq. 1.1-1.2, section 3.1).

Standard form (docs/conventions.md, errata: the printed Eq. 1.1 has the sigmoid's index wrong)::

    tau_i dy_i/dt = -y_i + sum_j w_ij sigma(y_j + theta_j) + I_i,      sigma(x) = 1 / (1 + e^-x)

``weights[i][j]`` is the weight from neuron j into neuron i. Any number of neurons; a leading
batch axis on every parameter and on the state lets a genetic algorithm evaluate a whole
population in one call (arrays broadcast: ``tau`` ``(..., M)``, ``weights`` ``(..., M, M)``).

A :class:`CTRNNPacemaker` turns a 2-neuron oscillator into a temporal reference: it measures the
limit cycle once, reads the phase of the state around the cycle's centre by atan2, and runs at
any requested frequency by scaling every time constant (the period of an autonomous ODE scales
exactly with its time constants).

The arithmetic is the compiled kernels of :mod:`._ctrnn_kernel` (one implementation); the functions
here broadcast and reshape numpy arrays onto them. The compiled walk calls the kernels directly with
the named containers :meth:`CTRNNParams.kernel_arrays` and :attr:`CTRNNPacemaker.kernel`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ..errors import CpgaitError, check_finite, check_positive
from . import _ctrnn_kernel as K


def sigmoid(x):
    """Eq. 1.2: the logistic sigmoid."""
    return 1.0 / (1.0 + np.exp(-np.asarray(x, dtype=float)))


class CTRNNArrays(NamedTuple):
    """A network's parameters as rows for the kernels: ``tau (P, M)``, ``weights (P, M, M)``,
    ``bias (P, M)``, ``inputs (P, M)``; P = 1 (shared by every state row) or one row per state."""

    tau: np.ndarray
    weights: np.ndarray
    bias: np.ndarray
    inputs: np.ndarray


@dataclass(frozen=True)
class CTRNNParams:
    """Parameters of an M-neuron CTRNN (Eq. 1.1). Arrays may carry a leading batch shape.

    Attributes:
        tau: ``(..., M)`` time constants [s], > 0.
        weights: ``(..., M, M)``, ``weights[..., i, j]`` from neuron j into neuron i.
        bias: ``(..., M)`` the biases theta.
        inputs: ``(..., M)`` constant external inputs I (zeros by default).
    """

    tau: np.ndarray
    weights: np.ndarray
    bias: np.ndarray
    inputs: np.ndarray | None = None
    _arrays: CTRNNArrays | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        tau = np.asarray(self.tau, dtype=float)
        w = np.asarray(self.weights, dtype=float)
        th = np.asarray(self.bias, dtype=float)
        m = tau.shape[-1] if tau.ndim else 0
        if m < 1 or w.shape[-2:] != (m, m) or th.shape[-1:] != (m,):
            raise CpgaitError(f"CTRNN shapes tau {tau.shape}, weights {w.shape}, bias {th.shape} "
                              "do not fit (..., M), (..., M, M), (..., M)")
        inp = np.zeros_like(th) if self.inputs is None else np.asarray(self.inputs, dtype=float)
        for name, arr in (("tau", tau), ("weights", w), ("bias", th), ("input", inp)):
            check_finite(f"CTRNN {name}", arr)
        if np.any(tau <= 0):
            raise CpgaitError(f"CTRNN tau = {tau.tolist()} must be > 0")
        for name, arr in (("tau", tau), ("weights", w), ("bias", th), ("inputs", inp)):
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "_arrays", self.kernel_arrays())

    @property
    def n_neurons(self) -> int:
        return self.tau.shape[-1]

    def kernel_arrays(self, batch_shape: tuple | None = None) -> "CTRNNArrays":
        """The parameters as the kernels' ``(P, ...)`` rows (:class:`CTRNNArrays`).

        batch_shape: the states' batch shape; ``None`` (or a network without batch axis) keeps
        P = 1 for an unbatched network and P = the batch size otherwise. Parameters are broadcast
        (copied) to a ``batch_shape`` that differs from theirs.
        """
        m = self.n_neurons
        pb = self.tau.shape[:-1]
        if not pb or batch_shape is None or tuple(batch_shape) == pb:
            if self._arrays is not None:
                return self._arrays
        else:
            pb = np.broadcast_shapes(pb, tuple(batch_shape))

        def rows(a, tail):
            return np.array(np.broadcast_to(a, pb + tail), dtype=float).reshape((-1,) + tail)  # owned, writable

        return CTRNNArrays(rows(self.tau, (m,)), rows(self.weights, (m, m)), rows(self.bias, (m,)),
                           rows(self.inputs, (m,)))

    def time_scaled(self, factor: float) -> "CTRNNParams":
        """The same network with every tau multiplied by ``factor`` (period scales by ``factor``)."""
        return CTRNNParams(self.tau * factor, self.weights, self.bias, self.inputs)


#: Beer (1995), "On the dynamics of small continuous-time recurrent neural networks", the
#: 2-neuron oscillator: self-weights 4.5, the weight from neuron 1 into neuron 2 is -1 and from
#: neuron 2 into neuron 1 is +1, theta = (-2.75, -1.75), tau = 1 (period about 29 s).
BEER_1995_OSCILLATOR = CTRNNParams(tau=[1.0, 1.0], weights=[[4.5, 1.0], [-1.0, 4.5]], bias=[-2.75, -1.75])


def _rows(a, width: int) -> np.ndarray:
    """``a`` as a C-contiguous, writable float64 ``(R, width)`` array (a view when it already is one),
    so every call has the same kernel signature."""
    a = np.asarray(a, dtype=float)
    if not (a.flags.c_contiguous and a.flags.writeable):
        a = np.array(a)
    return a.reshape(-1, width)


def _state_rows(y, params: CTRNNParams):
    """``(y_rows (R, M), arrays, batch_shape)``: states and parameters broadcast to one batch."""
    y = np.asarray(y, dtype=float)
    m = params.n_neurons
    if y.ndim == 0 or y.shape[-1] != m:
        raise ValueError(f"CTRNN state has shape {y.shape}; (..., {m}) is expected")
    pb = params.tau.shape[:-1]
    batch = y.shape[:-1] if not pb or pb == y.shape[:-1] else np.broadcast_shapes(pb, y.shape[:-1])
    if batch != y.shape[:-1]:
        y = np.broadcast_to(y, batch + (m,))
    return _rows(y, m), params.kernel_arrays(batch), batch


def ctrnn_derivative(y: np.ndarray, params: CTRNNParams) -> np.ndarray:
    """Eq. 1.1: dy/dt for states ``y`` ``(..., M)`` (kernel :func:`._ctrnn_kernel.derivative_into`)."""
    rows, a, batch = _state_rows(y, params)
    out = np.empty_like(rows)
    K.derivative_into(rows, a.tau, a.weights, a.bias, a.inputs, np.empty(rows.shape[1]), out)
    return out.reshape(batch + rows.shape[1:])


def ctrnn_rk4_step(y: np.ndarray, dt: float, params: CTRNNParams) -> np.ndarray:
    """One RK4 step of Eq. 1.1 for states ``y`` ``(..., M)`` (kernel :func:`._ctrnn_kernel.rk4_step_into`)."""
    rows, a, batch = _state_rows(y, params)
    out = np.empty_like(rows)
    K.rk4_step_into(rows, float(dt), a.tau, a.weights, a.bias, a.inputs,
                    np.empty((K.SCRATCH_ROWS,) + rows.shape), out)
    return out.reshape(batch + rows.shape[1:])


def advance(y: np.ndarray, dt: float, n_steps: int, params: CTRNNParams) -> np.ndarray:
    """The state ``(..., M)`` after ``n_steps`` RK4 steps (kernel :func:`._ctrnn_kernel.advance_into`)."""
    rows, a, batch = _state_rows(y, params)
    out = np.empty_like(rows)
    K.advance_into(rows, float(dt), int(n_steps), a.tau, a.weights, a.bias, a.inputs,
                   np.empty((K.SCRATCH_ROWS,) + rows.shape), out)
    return out.reshape(batch + rows.shape[1:])


def simulate(params: CTRNNParams, y0: np.ndarray, dt: float, n_steps: int) -> np.ndarray:
    """RK4 trajectory ``(n_steps + 1, ..., M)`` from ``y0`` ``(..., M)`` (kernel
    :func:`._ctrnn_kernel.trajectory_into`)."""
    rows, a, batch = _state_rows(y0, params)
    out = np.empty((int(n_steps) + 1,) + rows.shape)
    K.trajectory_into(rows, float(dt), a.tau, a.weights, a.bias, a.inputs,
                      np.empty((K.SCRATCH_ROWS,) + rows.shape), out)
    return out.reshape((int(n_steps) + 1,) + batch + rows.shape[1:])


def upward_crossings(signal: np.ndarray, dt: float, level) -> list[np.ndarray]:
    """Times [s] of upward crossings of ``level`` by ``signal`` ``(T, ...)``, per trailing index, interpolated."""
    sig = signal.reshape(signal.shape[0], -1)
    lev = np.broadcast_to(np.asarray(level, dtype=float).reshape(-1), (sig.shape[1],))
    out = []
    for k in range(sig.shape[1]):
        s = sig[:, k] - lev[k]
        idx = np.nonzero((s[:-1] < 0) & (s[1:] >= 0))[0]
        frac = -s[idx] / (s[idx + 1] - s[idx])
        out.append((idx + frac) * dt)
    return out


def measure_oscillation(params: CTRNNParams, dt: float = 0.02, settle_s: float = 100.0,
                        measure_s: float = 150.0, y0=None):
    """Period [s] and amplitude of neuron 0's output for every network of a batch.

    Integrates from ``y0`` (zeros by default), drops ``settle_s``, and measures the mean interval
    between upward crossings of the output's mid-level. Non-oscillating networks get period NaN.

    Returns:
        ``(period_s, amplitude)``, each of the batch shape; amplitude is the peak-to-peak output
        sigma(y_0 + theta_0) of neuron 0, in [0, 1].
    """
    shape = params.tau.shape
    y = np.zeros(shape) if y0 is None else np.asarray(y0, dtype=float)
    n_settle = int(round(settle_s / dt))
    n_meas = int(round(measure_s / dt))
    y = advance(y, dt, n_settle, params)
    traj = simulate(params, y, dt, n_meas)
    out0 = sigmoid(traj[..., 0] + params.bias[..., 0])
    amp = out0.max(axis=0) - out0.min(axis=0)
    mid = 0.5 * (out0.max(axis=0) + out0.min(axis=0))
    crossings = upward_crossings(out0, dt, mid)
    period = np.array([np.diff(c).mean() if len(c) >= 3 else np.nan for c in crossings])
    period = period.reshape(amp.shape)
    period = np.where(amp > 1e-3, period, np.nan)
    return period, amp


class PacemakerKernel(NamedTuple):
    """Everything the compiled step loop needs of a :class:`CTRNNPacemaker` (one named container).

    ``tau (1, 2)``, ``weights (1, 2, 2)``, ``bias (1, 2)``, ``inputs (1, 2)``: the time-scaled
    network as kernel rows (P = 1: shared by every leg); ``center (2,)``, ``direction`` (+1 / -1):
    the phase read-out; ``cycle (K, 2)``: the recorded cycle of ``state_at_phase``. Use with
    :func:`._ctrnn_kernel.rk4_step_into`, ``phase_into``, ``signal_into``, ``state_at_phase_into``.
    """

    tau: np.ndarray
    weights: np.ndarray
    bias: np.ndarray
    inputs: np.ndarray
    center: np.ndarray
    direction: float
    cycle: np.ndarray


def _phase(y, center, direction) -> np.ndarray:
    y = np.asarray(y, dtype=float)
    if y.ndim == 0 or y.shape[-1] != 2:
        raise ValueError(f"pacemaker state has shape {y.shape}; (..., 2) is expected")
    rows = _rows(y, 2)
    out = np.empty(rows.shape[0])
    K.phase_into(rows, center, float(direction), out)
    return out.reshape(y.shape[:-1])


@dataclass(frozen=True)
class CTRNNPacemaker:
    """A 2-neuron CTRNN used as a pacemaker (section 3.1): its state circles a centre.

    Build with :meth:`from_params`, which integrates the network, checks that it oscillates and
    records one cycle; the pacemaker then runs at ``frequency_hz`` by scaling tau.

    Attributes:
        params: the network, time-scaled to run at ``frequency_hz``.
        frequency_hz: the running frequency.
        center: ``(2,)`` centre of the limit cycle in state space.
        direction: +1 counter-clockwise, -1 clockwise (so the read-out phase increases).
        cycle: ``(K, 2)`` states sampled uniformly in time over one period, starting at phase 0.
        kernel: the same as a :class:`PacemakerKernel` for the compiled kernels (built here).
    """

    params: CTRNNParams
    frequency_hz: float
    center: np.ndarray
    direction: float
    cycle: np.ndarray
    kernel: PacemakerKernel = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if self.params.n_neurons != 2 or self.params.tau.ndim != 1:
            raise CpgaitError(f"a CTRNN pacemaker needs one 2-neuron network, got tau shape {self.params.tau.shape}")
        center = np.array(self.center, dtype=float)          # owned, writable: one kernel signature
        cycle = np.array(self.cycle, dtype=float)
        if center.shape != (2,) or cycle.ndim != 2 or cycle.shape[1] != 2 or len(cycle) < 1:
            raise CpgaitError(f"pacemaker center {center.shape} / cycle {cycle.shape} must be (2,) / (K, 2)")
        object.__setattr__(self, "center", center)
        object.__setattr__(self, "cycle", cycle)
        object.__setattr__(self, "direction", float(self.direction))
        a = self.params.kernel_arrays()
        object.__setattr__(self, "kernel", PacemakerKernel(a.tau, a.weights, a.bias, a.inputs, center,
                                                           self.direction, cycle))

    @classmethod
    def from_params(cls, params: CTRNNParams, frequency_hz: float, samples: int = 400) -> "CTRNNPacemaker":
        """Measure ``params``' limit cycle and build a pacemaker at ``frequency_hz``.

        Raises :class:`CpgaitError` when the network does not oscillate (it cannot pace).
        """
        check_positive("frequency", frequency_hz)
        if params.n_neurons != 2 or params.tau.ndim != 1:
            raise CpgaitError(f"a CTRNN pacemaker needs one 2-neuron network, got tau shape {params.tau.shape}")
        period, amp = measure_oscillation(params)
        if not np.isfinite(period) or amp < 0.05:
            raise CpgaitError("the CTRNN parameters do not oscillate (no limit cycle found from y = 0); "
                              "they cannot be used as a pacemaker")
        scaled = params.time_scaled((1.0 / frequency_hz) / float(period))
        t_period = 1.0 / frequency_hz
        dt = t_period / samples
        y = advance(np.zeros(2), dt, int(30 * samples), scaled)  # settle 30 periods
        traj = simulate(scaled, y, dt, 2 * samples)
        center = traj.mean(axis=0)
        d = traj[1:] - center
        cross = d[:-1, 0] * np.diff(d[:, 1]) - d[:-1, 1] * np.diff(d[:, 0])
        direction = 1.0 if cross.sum() > 0 else -1.0
        ph = _phase(traj, center, direction)
        # start the recorded cycle where the read-out phase wraps to 0
        start = int(np.nonzero(np.diff(ph) < -0.5)[0][0]) + 1
        cycle = traj[start:start + samples]
        return cls(scaled, float(frequency_hz), center, direction, cycle)

    def phase(self, y: np.ndarray) -> np.ndarray:
        """Read-out phase in [0, 1) of states ``(..., 2)`` (atan2 about ``center``, turning in ``direction``)."""
        return _phase(y, self.center, self.direction)

    def signal(self, y: np.ndarray) -> np.ndarray:
        """The neurons' outputs sigma(y + theta) (Eq. 1.2), ``(..., 2)`` in (0, 1), of states ``(..., 2)``."""
        y = np.asarray(y, dtype=float)
        rows = _rows(y, 2)
        out = np.empty_like(rows)
        K.signal_into(rows, self.kernel.bias, out)
        return out.reshape(y.shape)

    def state_at_phase(self, phases) -> np.ndarray:
        """States ``(..., 2)`` on the recorded cycle at the given phases (cycles; nearest sample in time)."""
        ph = np.asarray(phases, dtype=float)
        out = np.empty((ph.size, 2))
        K.state_at_phase_into(_rows(ph, 1).reshape(-1), self.cycle, out)
        return out.reshape(ph.shape + (2,))

    def step(self, y: np.ndarray, dt: float) -> np.ndarray:
        """One RK4 step of states ``(..., 2)`` (every state row runs this one network)."""
        y = np.asarray(y, dtype=float)
        rows = _rows(y, 2)
        out = np.empty_like(rows)
        k = self.kernel
        K.rk4_step_into(rows, float(dt), k.tau, k.weights, k.bias, k.inputs,
                        np.empty((K.SCRATCH_ROWS,) + rows.shape), out)
        return out.reshape(y.shape)
