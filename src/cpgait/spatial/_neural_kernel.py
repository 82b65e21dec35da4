"""Numba kernels of the FFNN (Models 1 and 2) and of its spatial stage, up to the foot-path offsets.

These kernels *are* the network's use: :class:`~.ffnn.FFNN` (``network_input``, ``output_layer``,
``joint_angles``, :func:`~.ffnn.forward`) and :class:`~.neural.FFNNSpatial` (``network_reference``,
``network_q``, ``path_offset_body``, ``solve``) wrap them, and the walk's compiled step loop calls
:func:`ffnn_offsets_into` directly. Per control step, for one robot::

    c   = cphase mod 1                                      companded phase (Eq. 4.1), per leg
    ref = ramp: c | uv: |s| (sin 2 pi c, cos 2 pi c) | acpo: |s| (cos 2 pi c, sin 2 pi c)
          | ctrnn: the pacemaker's recorded state at phase c      (s: the source's signal row)
    ref = ref / max(|ref|, 1e-12)   if the network is "unit"-normalised (section 4.2)
    x   = ([ref, mode] - in_offset) * in_scale              network input (mode: Model 1's shape input)
    h   = sigmoid(W1 x + b1);  y = W2 h + b2  (sigmoid(.) for Model 1's output layer)
    q   = out_offset + out_scale * y                        the trained leg's joint angles [rad]
    off = R_hip->body (FK_hip(q) - neutral_hip)             foot-path offset [m, body frame]

The caller adds each leg's neutral foot and DF and solves IK (the stage shared with the parametric path).

Parameters travel in one named container: :class:`FFNNArrays` (the network) or
:class:`FFNNStageParams` (the network plus what the stage needs), built once in Python by
``FFNN.kernel`` / ``FFNNSpatial.kernel``. Kernels allocate nothing: ``scratch`` is a float64
array of at least :func:`scratch_size` elements. Arithmetic follows the numpy code it replaced
(tested to 1e-12; the plain-loop dot products differ from BLAS in the last bits). No ``fastmath``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..kinematics.closed_form import fk_hip_into
from ..temporal._ctrnn_kernel import cycle_index

TWO_PI = 2.0 * np.pi

#: input kind -> the code stored in :attr:`FFNNStageParams.input_kind`.
KIND_CODES = {"ramp": 0, "uv": 1, "ctrnn": 2, "acpo": 3}
RAMP, UV, CTRNN, ACPO = 0, 1, 2, 3

#: the norm below which a ``unit`` reference is not rescaled further (as ``ffnn.network_input``).
UNIT_EPS = 1e-12


class FFNNArrays(NamedTuple):
    """A network for the kernels. ``w1 (K, M)``, ``b1 (K,)``, ``w2 (N, K)``, ``b2 (N,)``;
    ``in_offset, in_scale (M,)``; ``out_offset, out_scale (N,)`` [rad]; ``sigmoid_out``: Model 1's
    sigmoid output layer (else linear); ``unit_norm``: rescale the reference to the unit circle;
    ``has_mode``: the last input column is ``mode``."""

    w1: np.ndarray
    b1: np.ndarray
    w2: np.ndarray
    b2: np.ndarray
    in_offset: np.ndarray
    in_scale: np.ndarray
    out_offset: np.ndarray
    out_scale: np.ndarray
    sigmoid_out: bool
    unit_norm: bool
    has_mode: bool


class FFNNStageParams(NamedTuple):
    """One robot's FFNN spatial stage for the kernels: the :class:`FFNNArrays` fields, then
    ``input_kind`` (a :data:`KIND_CODES` value), ``mode`` (the resolved mode input; 0 without one),
    ``lengths (3,)`` [m] (coxa, femur, tibia of the trained leg), ``neutral_hip (3,)`` [m] (its
    neutral foot, hip frame), ``rot (3, 3)`` (its hip -> body rotation), ``cycle (C, 2)`` (for
    ``ctrnn`` networks the pacemaker's recorded cycle; else ``(1, 2)`` zeros, unused)."""

    w1: np.ndarray
    b1: np.ndarray
    w2: np.ndarray
    b2: np.ndarray
    in_offset: np.ndarray
    in_scale: np.ndarray
    out_offset: np.ndarray
    out_scale: np.ndarray
    sigmoid_out: bool
    unit_norm: bool
    has_mode: bool
    input_kind: int
    mode: float
    lengths: np.ndarray
    neutral_hip: np.ndarray
    rot: np.ndarray
    cycle: np.ndarray


def as_kernel_array(a) -> np.ndarray:
    """``a`` as a C-contiguous, writable float64 array (a view when it already is one), so every
    Python-side call reaches the kernels with the same signature (numba types read-only arrays apart)."""
    a = np.asarray(a, dtype=float)
    return a if a.flags.c_contiguous and a.flags.writeable else np.array(a)


def scratch_size(net) -> int:
    """Elements of the ``scratch`` the kernels need for ``net`` (an :class:`FFNNArrays` /
    :class:`FFNNStageParams`): input, hidden, output-layer and joint vectors, M + K + 2 N."""
    return net.w1.shape[1] + net.w1.shape[0] + 2 * net.w2.shape[0]


# --------------------------------------------------------------------------- per point (inlined)
@njit(cache=True, inline="always")
def _forward_row(w1, b1, w2, b2, sigmoid_out, x, h, y):
    """Forward pass of one normalised input ``x (M,)``: hidden ``h (K,)``, output layer ``y (N,)``."""
    k_hid, m_in = w1.shape
    for k in range(k_hid):
        a = 0.0
        for m in range(m_in):
            a += x[m] * w1[k, m]
        h[k] = 1.0 / (1.0 + math.exp(-(a + b1[k])))
    for n in range(w2.shape[0]):
        a = 0.0
        for k in range(k_hid):
            a += h[k] * w2[n, k]
        a = a + b2[n]
        y[n] = 1.0 / (1.0 + math.exp(-a)) if sigmoid_out else a


@njit(cache=True, inline="always")
def _normalise_row(unit_norm, has_mode, in_offset, in_scale, d, mode, x):
    """``x[:d]`` holds the reference: unit-normalise it, append ``mode``, apply the input scaling."""
    if unit_norm:
        r2 = 0.0
        for j in range(d):
            r2 += x[j] * x[j]
        r = max(math.sqrt(r2), UNIT_EPS)
        for j in range(d):
            x[j] = x[j] / r
    if has_mode:
        x[d] = mode
    for j in range(x.shape[0]):
        x[j] = (x[j] - in_offset[j]) * in_scale[j]


@njit(cache=True, inline="always")
def _joints_row(w1, b1, w2, b2, sigmoid_out, out_offset, out_scale, x, h, y, q):
    """Joint angles ``q (N,)`` [rad] of the normalised input ``x``: forward pass, output scaling."""
    _forward_row(w1, b1, w2, b2, sigmoid_out, x, h, y)
    for n in range(y.shape[0]):
        q[n] = out_offset[n] + out_scale[n] * y[n]


@njit(cache=True, inline="always")
def _reference_row(kind, cycle, c, signal, i, x):
    """The stage's reference for companded phase ``c`` and signal row ``signal[i] (d_s,)`` into ``x[:d]``;
    returns d."""
    c = c % 1.0
    if kind == RAMP:
        x[0] = c
        return 1
    if kind == CTRNN:
        k = cycle_index(c, cycle.shape[0])
        x[0] = cycle[k, 0]
        x[1] = cycle[k, 1]
        return 2
    r2 = 0.0
    for j in range(signal.shape[1]):
        r2 += signal[i, j] * signal[i, j]
    r = math.sqrt(r2)
    ang = TWO_PI * c
    if kind == ACPO:
        x[0] = r * math.cos(ang)
        x[1] = r * math.sin(ang)
    else:
        x[0] = r * math.sin(ang)
        x[1] = r * math.cos(ang)
    return 2


@njit(cache=True, inline="always")
def _split(w1, w2, scratch):
    """``scratch`` -> views ``x (M,)``, ``h (K,)``, ``y (N,)``, ``q (N,)``."""
    k_hid, m_in = w1.shape
    n_out = w2.shape[0]
    a = m_in + k_hid
    return scratch[:m_in], scratch[m_in:a], scratch[a:a + n_out], scratch[a + n_out:a + 2 * n_out]


@njit(cache=True, inline="always")
def _offset_row(lengths, neutral_hip, rot, q, foot, out, i):
    """``out[i] = R (FK_hip(q) - neutral_hip)``: the foot-path offset [m, body frame] of the trained
    leg's joint angles ``q (3,)``; ``foot (3,)`` scratch. FK: :func:`cpgait.kinematics.fk_hip_into`."""
    fk_hip_into(lengths[0], lengths[1], lengths[2], q, foot)
    d0 = foot[0] - neutral_hip[0]
    d1 = foot[1] - neutral_hip[1]
    d2 = foot[2] - neutral_hip[2]
    for a in range(3):
        out[i, a] = d0 * rot[a, 0] + d1 * rot[a, 1] + d2 * rot[a, 2]


# --------------------------------------------------------------------------- kernels
# Each kernel takes its container's fields out once, at the top, and passes the arrays to the
# inlined per-point helpers (a container field read inside the per-point loop costs reference counting).

@njit(cache=True)
def forward_into(w1, b1, w2, b2, sigmoid_out, x, h_out, y_out):
    """Forward pass of normalised inputs ``x (P, M)``: hidden ``h_out (P, K)``, output layer
    ``y_out (P, N)`` (before the output scaling). Weights ``w1 (K, M)``, ``b1 (K,)``, ``w2 (N, K)``, ``b2 (N,)``."""
    for p in range(x.shape[0]):
        _forward_row(w1, b1, w2, b2, sigmoid_out, x[p], h_out[p], y_out[p])


@njit(cache=True)
def network_input_into(net, ref, mode, out):
    """Normalised network inputs ``out (P, M)`` of references ``ref (P, d)`` and ``mode (P,)``
    (read only if ``net.has_mode``); ``net`` an :class:`FFNNArrays`."""
    unit_norm, has_mode, in_offset, in_scale = net.unit_norm, net.has_mode, net.in_offset, net.in_scale
    d = ref.shape[1]
    for p in range(ref.shape[0]):
        x = out[p]
        for j in range(d):
            x[j] = ref[p, j]
        _normalise_row(unit_norm, has_mode, in_offset, in_scale, d, mode[p] if has_mode else 0.0, x)


@njit(cache=True)
def joint_angles_into(net, ref, mode, scratch, out):
    """Joint angles ``out (P, N)`` [rad] of references ``ref (P, d)`` and ``mode (P,)`` (read only if
    ``net.has_mode``); ``net`` an :class:`FFNNArrays`; ``scratch`` of :func:`scratch_size` elements."""
    w1, b1, w2, b2 = net.w1, net.b1, net.w2, net.b2
    in_offset, in_scale, out_offset, out_scale = net.in_offset, net.in_scale, net.out_offset, net.out_scale
    sigmoid_out, unit_norm, has_mode = net.sigmoid_out, net.unit_norm, net.has_mode
    x, h, y, q = _split(w1, w2, scratch)
    d = ref.shape[1]
    for p in range(ref.shape[0]):
        for j in range(d):
            x[j] = ref[p, j]
        _normalise_row(unit_norm, has_mode, in_offset, in_scale, d, mode[p] if has_mode else 0.0, x)
        _joints_row(w1, b1, w2, b2, sigmoid_out, out_offset, out_scale, x, h, y, q)
        for n in range(q.shape[0]):
            out[p, n] = q[n]


@njit(cache=True)
def reference_into(st, cphase, signal, scratch, out):
    """The network's reference inputs ``out (R, d)`` (before normalisation) for companded phases
    ``cphase (R,)`` and the source's signal ``signal (R, d_s)``; ``st`` an :class:`FFNNStageParams`;
    ``scratch`` of :func:`scratch_size` elements."""
    kind, cycle = st.input_kind, st.cycle
    x, _, _, _ = _split(st.w1, st.w2, scratch)
    for i in range(cphase.shape[0]):
        d = _reference_row(kind, cycle, cphase[i], signal, i, x)
        for j in range(d):
            out[i, j] = x[j]


@njit(cache=True, inline="always")
def _stage_rows(cphase, signal, st, scratch, out, offsets):
    """Per row: reference -> network input -> forward pass -> joint angles ``q``; ``out[i]`` = ``q``
    (``offsets`` False) or the foot-path offset R (FK(q) - neutral) (``offsets`` True)."""
    w1, b1, w2, b2 = st.w1, st.b1, st.w2, st.b2
    in_offset, in_scale, out_offset, out_scale = st.in_offset, st.in_scale, st.out_offset, st.out_scale
    sigmoid_out, unit_norm, has_mode, kind, mode = st.sigmoid_out, st.unit_norm, st.has_mode, st.input_kind, st.mode
    lengths, neutral_hip, rot, cycle = st.lengths, st.neutral_hip, st.rot, st.cycle
    x, h, y, q = _split(w1, w2, scratch)
    for i in range(cphase.shape[0]):
        d = _reference_row(kind, cycle, cphase[i], signal, i, x)
        _normalise_row(unit_norm, has_mode, in_offset, in_scale, d, mode, x)
        _joints_row(w1, b1, w2, b2, sigmoid_out, out_offset, out_scale, x, h, y, q)
        if offsets:
            _offset_row(lengths, neutral_hip, rot, q, y, out, i)
        else:
            for n in range(3):
                out[i, n] = q[n]


@njit(cache=True)
def ffnn_q_into(cphase, signal, st, scratch, out):
    """The trained leg's joint angles ``out (R, 3)`` [rad] for ``cphase (R,)``, ``signal (R, d_s)``;
    ``st`` an :class:`FFNNStageParams`; ``scratch`` of :func:`scratch_size` elements."""
    _stage_rows(cphase, signal, st, scratch, out, False)


@njit(cache=True)
def ffnn_offsets_into(cphase, signal, st, scratch, out):
    """Foot-path offsets ``out (R, 3)`` [m, body frame] from the neutral foot, per leg (or any rows).

    cphase ``(R,)`` companded phases (Eq. 4.1); signal ``(R, d_s)`` the temporal source's signal
    (its norm is the magnitude of ``acpo``/``uv`` references; unused for ``ramp``/``ctrnn``; a
    ``(R, 1)`` array of ones gives unit magnitude); st an :class:`FFNNStageParams`; scratch of
    :func:`scratch_size` elements. Allocates nothing.
    """
    _stage_rows(cphase, signal, st, scratch, out, True)
