"""The two-layer feed-forward network of Models 1 and 2 (chapter sections 3.1 and 4.1).

    x_n = (x - in_offset) * in_scale                      normalised input (M,)
    h   = sigmoid(W1 x_n + b1)                             K sigmoid hidden units (Eq. 1.2's logistic)
    a   = W2 h + b2                                        (N,) N = 3 joints
    y   = sigmoid(a)  (Model 1, "sigmoid" output)    or    y = a  (Model 2, "linear" output)
    q   = out_offset + out_scale * y                       joint angles [rad]

Model 1 maps its bounded sigmoid outputs linearly onto the joint ranges (``out_offset = lo``,
``out_scale = hi - lo``: y in (0, 1) covers [lo, hi]); Model 2's output layer is linear (the fixed
scaling only keeps its units O(1), it can be folded into ``W2, b2``). Training minimises
``0.5 * sum (y - t)^2`` in the output layer's units, ``t = (q_target - out_offset) / out_scale``.

Inputs (``INPUT_KINDS``): the temporal reference at companded phase ``c``, plus optionally the
``mode`` input of section 3.2 (the shape selector) as a last column:

=========  ====  =============================================================================
kind       dim   signal
=========  ====  =============================================================================
``ramp``   1     ``c`` (the cyclic saw-tooth)
``uv``     2     ``(sin 2 pi c, cos 2 pi c)`` (Eq. 3.1 with A = B = 1)
``ctrnn``  2     the 2-neuron CTRNN pacemaker's state at phase ``c``
``acpo``   2     the ACPO node state at phase ``c``: ``r (cos 2 pi c, sin 2 pi c)``; ``input_norm``
                 ``"raw"`` feeds the state as is, ``"unit"`` after the normalisation of
                 section 4.2 (rescaled to the unit circle)
=========  ====  =============================================================================

A ``mode`` outside the range the network was trained on is **refused** (:class:`CpgaitError`):
the chapter shows the network's modulation is unreliable even inside it (Fig. 6).

The arithmetic is the compiled kernels of :mod:`._neural_kernel` (one implementation: the forward
pass, the input normalisation and the output scaling); this module validates and wraps them. File
I/O of the weights is in :mod:`.ffnn_io`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np

from ..errors import CpgaitError, check_choice, check_finite, check_shape
from . import _neural_kernel as NK

OUTPUTS: tuple[str, ...] = ("sigmoid", "linear")
"""Output layers: ``sigmoid`` (Model 1, scaled to the joint ranges) and ``linear`` (Model 2)."""

INPUT_KINDS: dict[str, int] = {"ramp": 1, "uv": 2, "ctrnn": 2, "acpo": 2}
"""Temporal-reference input kinds and their dimension."""

INPUT_NORMS: tuple[str, ...] = ("raw", "unit")
"""``unit``: 2-D state rescaled to the unit circle before the network (section 4.2); else ``raw``."""

MODE_TOL = 1e-9
"""A mode this far outside the trained range still counts as inside."""


# --------------------------------------------------------------------------- pure math
def forward(w1, b1, w2, b2, x, sigmoid_out: bool):
    """Forward pass on normalised inputs (kernel :func:`._neural_kernel.forward_into`).

    w1 (K, M), b1 (K,), w2 (N, K), b2 (N,); x (P, M). Returns ``(h (P, K), y (P, N))``: hidden
    activations and the output layer's values (before the output scaling).
    """
    w1, b1, w2, b2, x = (NK.as_kernel_array(a) for a in (w1, b1, w2, b2, x))
    if x.ndim != 2 or x.shape[1] != w1.shape[1]:
        raise ValueError(f"FFNN inputs have shape {x.shape}; (P, {w1.shape[1]}) is expected")
    h = np.empty((x.shape[0], w1.shape[0]))
    y = np.empty((x.shape[0], w2.shape[0]))
    NK.forward_into(w1, b1, w2, b2, bool(sigmoid_out), x, h, y)
    return h, y


def loss(w1, b1, w2, b2, x, t, sigmoid_out: bool) -> float:
    """Mean over points of ``0.5 * sum_n (y_n - t_n)^2``; x (P, M), t (P, N)."""
    _, y = forward(w1, b1, w2, b2, x, sigmoid_out)
    return 0.5 * float(np.sum((y - t) ** 2)) / len(x)


def gradient(w1, b1, w2, b2, x, t, sigmoid_out: bool):
    """Back-propagation: gradient of :func:`loss` (the mean over the P points of x, t).

    Returns ``(loss, (g_w1, g_b1, g_w2, g_b2))`` with the weights' shapes. With P = 1 this is the
    point-by-point update of the numba kernel (:mod:`._ffnn_kernel`), which is tested against it.
    """
    h, y = forward(w1, b1, w2, b2, x, sigmoid_out)
    p = len(x)
    err = y - t
    d = err * y * (1.0 - y) if sigmoid_out else err          # (P, N) output deltas
    dh = (d @ w2) * h * (1.0 - h)                            # (P, K) hidden deltas
    grads = (dh.T @ x / p, dh.sum(axis=0) / p, d.T @ h / p, d.sum(axis=0) / p)
    return 0.5 * float(np.sum(err ** 2)) / p, grads


def init_weights(rng: np.random.Generator, n_inputs: int, n_hidden: int, n_outputs: int = 3):
    """Random initial weights ``(w1, b1, w2, b2)``, seeded by ``rng``.

    Hidden units get weights N(0, 2^2 / M) and biases U(-1, 1) so that their sigmoid edges are
    spread over the (normalised, O(1)) input range; output weights N(0, 1 / K), biases 0.
    """
    w1 = rng.normal(0.0, 2.0 / np.sqrt(n_inputs), (n_hidden, n_inputs))
    b1 = rng.uniform(-1.0, 1.0, n_hidden)
    w2 = rng.normal(0.0, 1.0 / np.sqrt(n_hidden), (n_outputs, n_hidden))
    b2 = np.zeros(n_outputs)
    return w1, b1, w2, b2


# --------------------------------------------------------------------------- the model
def _frozen(a) -> np.ndarray:
    arr = np.array(a, dtype=float)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class FFNN:
    """A trained (or initial) network with everything needed to use it safely.

    Attributes
    ----------
    w1, b1, w2, b2 : ndarray
        Weights, shapes (K, M), (K,), (N, K), (N,). ``M = input dim + (1 if mode)``.
    output : str
        ``sigmoid`` or ``linear`` (:data:`OUTPUTS`).
    in_offset, in_scale : ndarray (M,)
        Input normalisation ``x_n = (x - in_offset) * in_scale`` (mode column included).
    out_offset, out_scale : ndarray (N,) [rad]
        Output scaling ``q = out_offset + out_scale * y``.
    input_kind : str
        One of :data:`INPUT_KINDS`.
    input_norm : str
        ``raw`` or ``unit`` (:data:`INPUT_NORMS`).
    mode_range : tuple (lo, hi) or None
        The trained range of the ``mode`` input; ``None`` when the network has no mode input.
    robot, leg : str or None
        The robot and leg whose IK produced the targets (checked on load).
    training : dict
        JSON-able record of the training configuration and result (method, iterations, seed,
        shapes, LMS error, loss curve ...).
    """

    w1: np.ndarray
    b1: np.ndarray
    w2: np.ndarray
    b2: np.ndarray
    output: str
    in_offset: np.ndarray
    in_scale: np.ndarray
    out_offset: np.ndarray
    out_scale: np.ndarray
    input_kind: str
    input_norm: str = "raw"
    mode_range: tuple | None = None
    robot: str | None = None
    leg: str | None = None
    training: dict = field(default_factory=dict)
    kernel: NK.FFNNArrays = field(init=False, repr=False, compare=False)
    """The network as the kernels' named container (built here; writable copies of the weights)."""

    def __post_init__(self):
        check_choice("output", self.output, OUTPUTS)
        check_choice("input_kind", self.input_kind, INPUT_KINDS)
        check_choice("input_norm", self.input_norm, INPUT_NORMS)
        for name in ("w1", "b1", "w2", "b2", "in_offset", "in_scale", "out_offset", "out_scale"):
            arr = _frozen(getattr(self, name))
            check_finite(name, arr)
            object.__setattr__(self, name, arr)
        k, m = self.w1.shape if self.w1.ndim == 2 else (0, 0)
        n = self.w2.shape[0] if self.w2.ndim == 2 else 0
        if (k < 1 or self.b1.shape != (k,) or self.w2.shape != (n, k) or self.b2.shape != (n,)
                or n < 1):
            raise CpgaitError(f"FFNN weight shapes w1 {self.w1.shape}, b1 {self.b1.shape}, w2 {self.w2.shape}, "
                              f"b2 {self.b2.shape} do not fit (K, M), (K,), (N, K), (N,)")
        want_m = INPUT_KINDS[self.input_kind] + (self.mode_range is not None)
        if m != want_m:
            raise CpgaitError(f"FFNN w1 has {m} inputs; input_kind {self.input_kind!r}"
                              f"{' with a mode input' if self.mode_range is not None else ''} needs {want_m}")
        for name, size in (("in_offset", m), ("in_scale", m), ("out_offset", n), ("out_scale", n)):
            if getattr(self, name).shape != (size,):
                raise CpgaitError(f"FFNN {name} has shape {getattr(self, name).shape}; ({size},) is required")
        if self.mode_range is not None:
            lo, hi = (float(v) for v in self.mode_range)
            check_finite("mode_range", (lo, hi))
            if not lo <= hi:
                raise CpgaitError(f"mode_range = {self.mode_range!r} is not allowed; lo <= hi is required")
            object.__setattr__(self, "mode_range", (lo, hi))
        try:
            object.__setattr__(self, "training", json.loads(json.dumps(dict(self.training))))
        except (TypeError, ValueError) as exc:
            raise CpgaitError(f"FFNN training record is not JSON-able: {exc}") from None
        object.__setattr__(self, "kernel", NK.FFNNArrays(
            *(np.array(getattr(self, name)) for name in ("w1", "b1", "w2", "b2", "in_offset", "in_scale",
                                                        "out_offset", "out_scale")),
            self.output == "sigmoid", self.input_norm == "unit", self.has_mode))

    # ---- architecture ---------------------------------------------------------------------
    @property
    def n_inputs(self) -> int:
        """M, the network's input count (reference dimension + mode)."""
        return self.w1.shape[1]

    @property
    def n_hidden(self) -> int:
        """K, the number of hidden units."""
        return self.w1.shape[0]

    @property
    def n_outputs(self) -> int:
        """N, the number of outputs (3 joints)."""
        return self.w2.shape[0]

    @property
    def has_mode(self) -> bool:
        return self.mode_range is not None

    def architecture(self) -> dict:
        """The architecture record saved in weight files and compared on load."""
        return {"n_inputs": self.n_inputs, "n_hidden": self.n_hidden, "n_outputs": self.n_outputs,
                "output": self.output, "input_kind": self.input_kind, "input_norm": self.input_norm,
                "has_mode": self.has_mode}

    # ---- use --------------------------------------------------------------------------------
    def _checked_input(self, ref, mode):
        """Validated ``(ref (P, d), mode (P,), batch shape)`` for the kernels (see :meth:`network_input`)."""
        d = INPUT_KINDS[self.input_kind]
        ref = np.asarray(ref, dtype=float)
        if d == 1 and (ref.ndim == 0 or ref.shape[-1] != 1):
            ref = ref[..., None]
        check_shape("ref", ref, (d,))
        check_finite("ref", ref)
        shape = ref.shape[:-1]
        if self.has_mode:
            if mode is None:
                raise CpgaitError(f"mode is required: this network was trained with a mode input "
                                  f"in [{self.mode_range[0]:g}, {self.mode_range[1]:g}]")
            m = np.asarray(mode, dtype=float)
            check_finite("mode", m)
            lo, hi = self.mode_range
            if m.size and (m.min() < lo - MODE_TOL or m.max() > hi + MODE_TOL):
                bad = m.min() if m.min() < lo - MODE_TOL else m.max()
                raise CpgaitError(f"mode = {bad:g} is outside the trained range [{lo:g}, {hi:g}]; "
                                  "the network refuses to extrapolate")
            m = NK.as_kernel_array(np.broadcast_to(m, shape)).reshape(-1)
        elif mode is not None:
            raise CpgaitError("mode was given but this network has no mode input")
        else:
            m = np.zeros(0)
        return NK.as_kernel_array(ref).reshape(-1, d), m, shape

    def network_input(self, ref, mode=None) -> np.ndarray:
        """Normalised network inputs ``(..., M)`` from the reference ``(..., d)`` and ``mode``.

        ``mode``: a scalar or ``(...)`` array, required iff the network has a mode input, inside
        ``mode_range`` (else :class:`CpgaitError`). For ``input_norm = "unit"`` the reference is
        rescaled to the unit circle here. Kernel :func:`._neural_kernel.network_input_into`.
        """
        rows, m, shape = self._checked_input(ref, mode)
        out = np.empty((rows.shape[0], self.n_inputs))
        NK.network_input_into(self.kernel, rows, m, out)
        return out.reshape(shape + (self.n_inputs,))

    def output_layer(self, x_n) -> np.ndarray:
        """Output-layer values ``(..., N)`` (before the output scaling) of normalised inputs ``(..., M)``."""
        x_n = np.asarray(x_n, dtype=float)
        k = self.kernel
        _, y = forward(k.w1, k.b1, k.w2, k.b2, x_n.reshape(-1, self.n_inputs), k.sigmoid_out)
        return y.reshape(x_n.shape[:-1] + (self.n_outputs,))

    def joint_angles(self, ref, mode=None) -> np.ndarray:
        """Joint angles ``(..., N)`` [rad] for references ``(..., d)`` (and ``mode``); kernel
        :func:`._neural_kernel.joint_angles_into` (input normalisation, forward pass, output scaling)."""
        rows, m, shape = self._checked_input(ref, mode)
        out = np.empty((rows.shape[0], self.n_outputs))
        NK.joint_angles_into(self.kernel, rows, m, np.empty(NK.scratch_size(self.kernel)), out)
        return out.reshape(shape + (self.n_outputs,))

    def with_weights(self, w1, b1, w2, b2, training: dict | None = None) -> "FFNN":
        """A copy with new weights (and optionally a new training record)."""
        return FFNN(w1, b1, w2, b2, self.output, self.in_offset, self.in_scale, self.out_offset,
                    self.out_scale, self.input_kind, self.input_norm, self.mode_range, self.robot,
                    self.leg, self.training if training is None else training)

    def weights(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Writable copies of ``(w1, b1, w2, b2)``."""
        return self.w1.copy(), self.b1.copy(), self.w2.copy(), self.b2.copy()


def output_scaling(output: str, lo, hi) -> tuple[np.ndarray, np.ndarray]:
    """``(out_offset, out_scale)`` mapping the output layer onto ``[lo, hi]`` per joint [rad].

    Sigmoid: y in (0, 1) -> [lo, hi]. Linear: y in [-1, 1] -> [lo, hi].
    """
    check_choice("output", output, OUTPUTS)
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    if np.any(hi <= lo):
        raise CpgaitError(f"output range lo = {lo.tolist()} hi = {hi.tolist()}; lo < hi is required per joint")
    if output == "sigmoid":
        return lo, hi - lo
    return 0.5 * (lo + hi), 0.5 * (hi - lo)


def check_compatible(net: FFNN, *, what: str = "weights", **expected) -> None:
    """Refuse a network whose architecture, input or robot differs from ``expected``.

    Keys: any of :meth:`FFNN.architecture`'s plus ``robot`` and ``leg``; a ``None`` value is not checked.
    Raises :class:`CpgaitError` naming the field, what the file holds and what is required.
    """
    have = net.architecture() | {"robot": net.robot, "leg": net.leg}
    for key, want in expected.items():
        if key not in have:
            raise CpgaitError(f"unknown FFNN field {key!r}; known: {', '.join(have)}")
        if want is not None and have[key] != want:
            raise CpgaitError(f"{what} was trained with {key} = {have[key]!r}; this use needs {key} = {want!r}")
