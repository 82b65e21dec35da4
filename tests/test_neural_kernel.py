"""The compiled FFNN and FFNN-spatial-stage kernels against the numpy code they replaced.

The ``_old_*`` functions are a copy of the numpy implementation of ``cpgait.spatial.ffnn`` /
``cpgait.spatial.neural`` (and of the numpy ``kinematics.fk_hip`` they used) before they became
wrappers of ``cpgait.spatial._neural_kernel``: the oracle, for every input kind, both output
layers, raw / unit input, with and without the ``mode`` input (agreement to 1e-12).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from cpgait import kinematics
from cpgait.errors import CpgaitError
from cpgait.robots import get_robot
from cpgait.spatial import _neural_kernel as NK
from cpgait.spatial import ffnn as F
from cpgait.spatial.neural import FFNNSpatial
from cpgait.temporal.ctrnn import BEER_1995_OSCILLATOR, CTRNNPacemaker

TOL = 1e-12


# --------------------------------------------------------------------------- the oracle (old numpy code)
def _old_sigmoid(a):
    return 1.0 / (1.0 + np.exp(-np.asarray(a, dtype=float)))


def _old_forward(w1, b1, w2, b2, x, sigmoid_out):
    h = _old_sigmoid(x @ w1.T + b1)
    a = h @ w2.T + b2
    return h, (_old_sigmoid(a) if sigmoid_out else a)


def _old_network_input(net, ref, mode=None):
    d = F.INPUT_KINDS[net.input_kind]
    ref = np.asarray(ref, dtype=float)
    if d == 1 and (ref.ndim == 0 or ref.shape[-1] != 1):
        ref = ref[..., None]
    if net.input_norm == "unit":
        r = np.linalg.norm(ref, axis=-1, keepdims=True)
        ref = ref / np.maximum(r, 1e-12)
    if net.has_mode:
        m = np.broadcast_to(np.asarray(mode, dtype=float), ref.shape[:-1])[..., None]
        ref = np.concatenate([ref, m], axis=-1)
    return (ref - net.in_offset) * net.in_scale


def _old_output_layer(net, x_n):
    x_n = np.asarray(x_n, dtype=float)
    _, y = _old_forward(net.w1, net.b1, net.w2, net.b2, x_n.reshape(-1, net.n_inputs), net.output == "sigmoid")
    return y.reshape(x_n.shape[:-1] + (net.n_outputs,))


def _old_joint_angles(net, ref, mode=None):
    return net.out_offset + net.out_scale * _old_output_layer(net, _old_network_input(net, ref, mode))


def _old_fk_hip(leg, q):
    l1, l2, l3 = float(leg.coxa_m), float(leg.femur_m), float(leg.tibia_m)
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    rho = l1 + l2 * np.cos(q2) + l3 * np.cos(q2 + q3)
    z = l2 * np.sin(q2) + l3 * np.sin(q2 + q3)
    return np.stack([rho * np.cos(q1), rho * np.sin(q1), z], axis=-1)


def _old_state_at_phase(cycle, phases):
    k = np.mod(np.round(np.mod(np.asarray(phases, dtype=float), 1.0) * len(cycle)), len(cycle))
    return cycle[k.astype(int)]


def _old_network_reference(stage, cphase, signal=None):
    c = np.mod(np.asarray(cphase, dtype=float), 1.0)
    kind = stage.net.input_kind
    if kind == "ramp":
        return c[..., None]
    if kind == "ctrnn":
        return _old_state_at_phase(stage.pacemaker.cycle, c)
    r = 1.0 if signal is None else np.linalg.norm(np.asarray(signal, dtype=float), axis=-1)
    ang = 2.0 * np.pi * c
    if kind == "acpo":
        return np.stack((r * np.cos(ang), r * np.sin(ang)), axis=-1)
    return np.stack((r * np.sin(ang), r * np.cos(ang)), axis=-1)


def _old_network_q(stage, cphase, signal=None):
    return _old_joint_angles(stage.net, _old_network_reference(stage, cphase, signal), stage.mode)


def _old_path_offset_body(stage, cphase, signal=None):
    p_hip = _old_fk_hip(stage.robot.leg, _old_network_q(stage, cphase, signal))
    i = stage.robot.leg_index(stage.trained_leg)
    rot = stage.robot.hip_frames[1][i]
    return (p_hip - stage.robot.neutral_feet_hip()[i]) @ rot.T


# --------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def quad():
    return get_robot("quadruped")


@pytest.fixture(scope="module")
def pacemaker():
    return CTRNNPacemaker.from_params(BEER_1995_OSCILLATOR, 1.0)


def _net(robot, kind, norm, output, mode, hidden=18, seed=0, leg="LF"):
    rng = np.random.default_rng(seed)
    m = F.INPUT_KINDS[kind] + (mode is not None)
    w1, b1, w2, b2 = F.init_weights(rng, m, hidden, 3)
    lo, hi = np.array(robot.leg.lower_rad), np.array(robot.leg.upper_rad)
    mid, half = 0.5 * (lo + hi), 0.25 * (hi - lo)
    out_offset, out_scale = F.output_scaling(output, mid - half, mid + half)
    return F.FFNN(w1, b1, w2, b2, output, rng.uniform(-0.2, 0.2, m), rng.uniform(0.5, 2.0, m), out_offset,
                  out_scale, kind, norm, None if mode is None else (1.0, 3.0), robot.name, leg)


CASES = list(itertools.product(("ramp", "uv", "ctrnn", "acpo"), ("raw", "unit"), ("sigmoid", "linear"),
                               (None, 2.2)))


def _close(a, b):
    np.testing.assert_allclose(a, b, rtol=TOL, atol=TOL)


# --------------------------------------------------------------------------- the network
@pytest.mark.parametrize("sig", [True, False])
def test_forward_equals_the_numpy_oracle(sig):
    rng = np.random.default_rng(1)
    for m, k in ((1, 6), (3, 25), (2, 30)):
        w = F.init_weights(rng, m, k, 3)
        x = rng.normal(size=(40, m))
        for got, want in zip(F.forward(*w, x, sig), _old_forward(*w, x, sig)):
            _close(got, want)


@pytest.mark.parametrize("kind,norm,output,mode", CASES)
def test_network_input_and_joint_angles_equal_the_oracle(quad, kind, norm, output, mode):
    net = _net(quad, kind, norm, output, mode)
    rng = np.random.default_rng(2)
    d = F.INPUT_KINDS[kind]
    ref = rng.normal(0, 1.5, (5, 4, d))
    ref[0, 0] = 0.0                                         # the unit normalisation's floor
    modes = [mode] if mode is None else [mode, rng.uniform(1.0, 3.0, (5, 4))]   # scalar and per point
    for m in modes:
        _close(net.network_input(ref, m), _old_network_input(net, ref, m))
        _close(net.joint_angles(ref, m), _old_joint_angles(net, ref, m))
    x = rng.normal(size=(6, net.n_inputs))
    _close(net.output_layer(x), _old_output_layer(net, x))
    if d == 1:                                               # a ramp reference may come without its axis
        _close(net.joint_angles(ref[..., 0], mode), _old_joint_angles(net, ref[..., 0], mode))


def test_network_validation_stays_in_python(quad):
    net = _net(quad, "uv", "raw", "sigmoid", 2.0)
    with pytest.raises(CpgaitError, match="outside the trained range"):
        net.joint_angles(np.zeros((3, 2)), 3.5)
    with pytest.raises(CpgaitError, match="mode is required"):
        net.joint_angles(np.zeros((3, 2)))
    with pytest.raises(CpgaitError):
        net.joint_angles(np.full((3, 2), np.nan), 2.0)
    plain = _net(quad, "uv", "raw", "sigmoid", None)
    with pytest.raises(CpgaitError, match="no mode input"):
        plain.network_input(np.zeros((3, 2)), 2.0)


# --------------------------------------------------------------------------- the spatial stage
@pytest.mark.parametrize("kind,norm,output,mode", CASES)
def test_stage_reference_q_and_offsets_equal_the_oracle(quad, pacemaker, kind, norm, output, mode):
    for leg in ("LF", "RH"):                                 # the rotation of a right hind trained leg
        stage = FFNNSpatial(quad, _net(quad, kind, norm, output, mode, leg=leg), kind, mode,
                            pacemaker if kind == "ctrnn" else None)
        rng = np.random.default_rng(3)
        c = rng.random((6, 4))
        c[0] = [0.0, 0.5, 0.999999, 1.0]
        sig = rng.normal(0, 1.2, (6, 4, 2 if kind != "ramp" else 1))
        for s in (sig, None):
            _close(stage.network_reference(c, s), _old_network_reference(stage, c, s))
            _close(stage.network_q(c, s), _old_network_q(stage, c, s))
            _close(stage.path_offset_body(c, s), _old_path_offset_body(stage, c, s))
        # one robot, as the compiled step loop calls it: rows = legs, caller-owned scratch and output
        out = np.full((4, 3), np.nan)
        scratch = np.empty(NK.scratch_size(stage.kernel))
        NK.ffnn_offsets_into(c[1], np.ascontiguousarray(sig[1]), stage.kernel, scratch, out)
        _close(out, _old_path_offset_body(stage, c[1], sig[1]))


def test_solve_equals_the_oracle_composition(quad):
    """solve = neutral + offsets + DF -> IK with clamp (the IK stage unchanged)."""
    stage = FFNNSpatial(quad, _net(quad, "acpo", "unit", "linear", None), "acpo")
    rng = np.random.default_rng(4)
    c, sig, df = rng.random((8, 4)), rng.normal(0, 1, (8, 4, 2)), rng.uniform(-0.01, 0.01, (8, 2))
    out = stage.solve(c, None, df, sig)
    feet = quad.neutral_feet_body() + _old_path_offset_body(stage, c, sig)
    feet[..., :2] += df[:, None, :]
    q, clamped = kinematics.q_from_foot_body(quad, feet, clamp=True)
    feet = np.where(clamped[..., None], kinematics.foot_body_from_q(quad, q), feet)
    _close(out.q, q)
    _close(out.feet_body, feet)
    np.testing.assert_array_equal(out.clamped, clamped)


def test_stage_container_is_complete_and_typed(quad, pacemaker):
    """One named container; owned writable float64 arrays and plain scalars (one kernel signature)."""
    for kind in ("uv", "ctrnn"):
        st = FFNNSpatial(quad, _net(quad, kind, "raw", "sigmoid", 2.0), kind, 2.0,
                         pacemaker if kind == "ctrnn" else None).kernel
        assert isinstance(st, NK.FFNNStageParams)
        for name, v in st._asdict().items():
            if isinstance(v, np.ndarray):
                assert v.dtype == np.float64 and v.flags.writeable and v.flags.c_contiguous, name
        assert isinstance(st.sigmoid_out, bool) and isinstance(st.input_kind, int) and isinstance(st.mode, float)
        assert st.input_kind == NK.KIND_CODES[kind] and st.mode == 2.0
        assert st.cycle.shape == ((len(pacemaker.cycle), 2) if kind == "ctrnn" else (1, 2))
