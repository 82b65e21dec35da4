"""ACPO coupled oscillators (Buchli 2004; the chapter's Eq. 1.3-1.5, sections 1.1, 4.1, 5.1, Fig. 12).

Each node is a 2-D limit-cycle oscillator q = (x, y), Eq. 1.4 with the sign of the printed
equation fixed (docs/conventions.md, errata)::

    dx/dt = g (r0 / r - 1) x - omega y
    dy/dt = g (r0 / r - 1) y + omega x,      r = sqrt(x^2 + y^2)

which converges to the circle of radius r0 and turns counter-clockwise at omega [rad/s].
Nodes are coupled by perturbations (Eq. 1.3 / 1.5): node i receives, from every neighbour j,
``p_ij = w_ij R(theta_ij) q_j``, neighbour j's state rotated by the desired phase difference
theta_ij = angle_i - angle_j = 2 pi (offset_j - offset_i) (offsets are phase lags behind LF, in
cycles). When the network is locked, each rotated neighbour points along q_i, so the coupling is
purely radial: the frequency stays omega and only the magnitude grows to
r0 g / (g - sum_j w_ij) (the magnitude swings of Fig. 9 appear while the network re-locks).

The coupling graph is data (:class:`CouplingGraph`): weights ``(N, N)`` and phase differences
``(N, N)``. :func:`coupling_from_offsets` builds it from a gait's offsets on a topology: ``"all"``
(all-to-all, Eq. 1.5) or ``"ladder"`` (Fig. 12's hexapod scheme for any even leg count:
contralateral legs 1-2, 3-4, ... and ipsilateral neighbours 1-3, 3-5, 2-4, 4-6, ...).

The step is the compiled :func:`acpo_rk4_step` (the step loop runs the same kernel);
:func:`acpo_derivative` is the vector field itself in numpy, for integrations with scipy's
``solve_ivp`` that check it. Both take a leading batch axis: ``q`` is ``(N, 2)`` or ``(B, N, 2)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import CpgaitError, check_choice, check_finite, check_positive
from ..legs import check_leg_count
from . import _acpo_kernel

TOPOLOGIES = ("all", "ladder")


@dataclass(frozen=True)
class ACPOParams:
    """Parameters of every ACPO node (Eq. 1.4).

    Attributes:
        omega: angular frequency [rad/s] (2 pi times the stepping frequency in Hz).
        r0: radius of the limit cycle (dimensionless state units).
        g: convergence gain to the limit cycle [1/s]; must exceed the total coupling weight of
            a node for the locked magnitude r0 g / (g - sum_j w_ij) to exist.
    """

    omega: float
    r0: float = 1.0
    g: float = 20.0

    def __post_init__(self):
        check_positive("omega", self.omega)
        check_positive("r0", self.r0)
        check_positive("g", self.g)

    @classmethod
    def from_frequency(cls, frequency_hz: float, **kw) -> "ACPOParams":
        """Parameters with ``omega = 2 pi frequency_hz``."""
        check_positive("frequency", frequency_hz)
        return cls(omega=2.0 * np.pi * float(frequency_hz), **kw)


@dataclass(frozen=True)
class CouplingGraph:
    """The coupling of an ACPO network: per directed edge i <- j a weight and a phase difference.

    Attributes:
        weights: ``(N, N)`` [1/s], ``weights[i, j]`` scales node j's pull on node i; zero = no edge;
            the diagonal is zero.
        phase_diff: ``(N, N)`` [rad], ``phase_diff[i, j]`` = desired angle_i - angle_j.
    """

    weights: np.ndarray
    phase_diff: np.ndarray

    def __post_init__(self):
        w = np.array(self.weights, dtype=float)
        th = np.array(self.phase_diff, dtype=float)
        if w.ndim != 2 or w.shape[0] != w.shape[1] or th.shape != w.shape:
            raise CpgaitError(f"coupling weights {w.shape} and phase_diff {th.shape} must be equal (N, N)")
        check_finite("coupling weights", w)
        check_finite("coupling phase_diff", th)
        if np.any(w < 0):
            raise CpgaitError("coupling weights must be >= 0")
        np.fill_diagonal(w, 0.0)
        w.setflags(write=False)
        th.setflags(write=False)
        object.__setattr__(self, "weights", w)
        object.__setattr__(self, "phase_diff", th)

    @property
    def n_nodes(self) -> int:
        return self.weights.shape[0]

    def rotation_terms(self) -> tuple[np.ndarray, np.ndarray]:
        """``(w cos theta, w sin theta)``, each ``(N, N)``: what the kernels multiply q_j by."""
        return self.weights * np.cos(self.phase_diff), self.weights * np.sin(self.phase_diff)


def topology_adjacency(topology: str, n_nodes: int) -> np.ndarray:
    """0/1 adjacency ``(N, N)`` of a named topology (see module docstring)."""
    check_choice("topology", topology, TOPOLOGIES)
    n = check_leg_count(n_nodes)
    if topology == "all":
        adj = np.ones((n, n)) - np.eye(n)
    else:
        adj = np.zeros((n, n))
        for i in range(0, n, 2):
            adj[i, i + 1] = adj[i + 1, i] = 1.0  # contralateral pair
        for i in range(n - 2):
            adj[i, i + 2] = adj[i + 2, i] = 1.0  # ipsilateral neighbours
    return adj


def coupling_from_offsets(offsets, topology: str = "all", strength: float = 4.0) -> CouplingGraph:
    """The coupling graph that locks the network to ``offsets``.

    Args:
        offsets: ``(N,)`` phase lags behind node 0, in cycles.
        topology: ``"all"`` or ``"ladder"``.
        strength: total coupling weight each node receives [1/s], shared equally over its edges.
    """
    off = np.asarray(offsets, dtype=float)
    check_finite("offsets", off)
    check_positive("coupling strength", strength)
    adj = topology_adjacency(topology, off.shape[0])
    weights = strength * adj / adj.sum(axis=1, keepdims=True)
    phase_diff = 2.0 * np.pi * (off[None, :] - off[:, None])
    return CouplingGraph(weights, phase_diff)


def locked_radius(params: ACPOParams, graph: CouplingGraph) -> np.ndarray:
    """Magnitude ``(N,)`` of each node once locked: r0 g / (g - sum_j w_ij) (needs g > sum_j w_ij)."""
    total = graph.weights.sum(axis=1)
    if np.any(total >= params.g):
        raise CpgaitError(f"ACPO gain g = {params.g:g} must exceed the total coupling {total.max():g}")
    return params.r0 * params.g / (params.g - total)


def acpo_derivative(q: np.ndarray, params: ACPOParams, graph: CouplingGraph) -> np.ndarray:
    """Eq. 1.3-1.5 in numpy: dq/dt for ``q`` of shape ``(..., N, 2)`` (the reference path)."""
    x, y = q[..., 0], q[..., 1]
    r = np.maximum(np.hypot(x, y), 1e-12)
    a = params.g * (params.r0 / r - 1.0)
    wc, ws = graph.rotation_terms()
    px = x @ wc.T - y @ ws.T  # sum_j w_ij (cos th_ij x_j - sin th_ij y_j)
    py = x @ ws.T + y @ wc.T
    return np.stack((a * x - params.omega * y + px, a * y + params.omega * x + py), axis=-1)


def acpo_rk4_step(q: np.ndarray, dt: float, params: ACPOParams, graph: CouplingGraph) -> np.ndarray:
    """One RK4 step of the network (numba fast path). ``q``: ``(N, 2)`` or ``(B, N, 2)``; returns the same shape.

    ``graph`` may also be a pair of precomputed :meth:`CouplingGraph.rotation_terms` arrays of
    shape ``(N, N)`` or ``(B, N, N)`` (one graph per network of the batch).
    """
    wc, ws = graph.rotation_terms() if isinstance(graph, CouplingGraph) else graph
    return _acpo_kernel.rk4_step(q, dt, params.r0, params.omega, params.g, wc, ws)


def random_state(rng: np.random.Generator, n_nodes: int, batch: tuple[int, ...] = (), r0: float = 1.0) -> np.ndarray:
    """Random initial states ``(*batch, N, 2)``: uniform phases, magnitudes in [0.2, 1.5] r0."""
    shape = tuple(batch) + (n_nodes,)
    ang = rng.uniform(0.0, 2.0 * np.pi, shape)
    rad = rng.uniform(0.2, 1.5, shape) * r0
    return np.stack((rad * np.cos(ang), rad * np.sin(ang)), axis=-1)


def state_from_phases(phases, radius: float = 1.0) -> np.ndarray:
    """States ``(..., 2)`` on the circle of ``radius`` at the given phases (cycles)."""
    ang = 2.0 * np.pi * np.asarray(phases, dtype=float)
    return np.stack((radius * np.cos(ang), radius * np.sin(ang)), axis=-1)
