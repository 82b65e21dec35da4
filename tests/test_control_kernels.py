"""The controller's numba glue equals its numpy twins."""

import numpy as np

from cpgait import _control_kernel
from cpgait.companding import compand


def reference_weights(cphase, slope):
    """The oracle: per-leg load share profile, 1 in support, 0 in transfer, linear ramps of width ``slope``."""
    c = np.asarray(cphase)
    if slope <= 0.0:
        return (c < 0.5).astype(float)
    w = np.minimum(1.0, np.minimum(c, 0.5 - c) / slope)
    return np.where(c < 0.5, np.maximum(w, 0.0), 0.0)


def reference_forces(cphase, slope, weight_n):
    """The oracle: the weight shared in proportion to :func:`reference_weights`."""
    w = reference_weights(cphase, slope)
    total = w.sum(axis=-1, keepdims=True)
    return np.where(total > 0, weight_n * w / np.where(total > 0, total, 1.0), 0.0)
from cpgait.temporal.integrate import phase_of


def test_phase_readout_kernel_equals_numpy():
    q = np.random.default_rng(0).normal(size=(50, 6, 2))
    out = np.empty((50, 6))
    _control_kernel.phase_from_xy(q, out)
    np.testing.assert_allclose(out, phase_of(q), atol=1e-15)
    assert out.min() >= 0 and out.max() < 1


def test_compand_and_forces_kernel_equals_numpy():
    rng = np.random.default_rng(1)
    phase = rng.uniform(0, 1, (40, 6))
    beta = rng.uniform(0.3, 0.9, (40, 6))
    for slope in (0.0, 0.05, 0.2):
        c = np.empty_like(phase)
        f = np.empty_like(phase)
        _control_kernel.compand_and_forces(phase, beta, slope, 20.0, c, f)
        np.testing.assert_allclose(c, compand(phase, beta), atol=1e-15)
        np.testing.assert_allclose(f, reference_forces(c, slope, 20.0), atol=1e-12)
        loaded = f.sum(axis=1) > 0
        np.testing.assert_allclose(f.sum(axis=1)[loaded], 20.0)


def test_reference_weights_profile():
    c = np.array([0.0, 0.025, 0.05, 0.25, 0.45, 0.475, 0.4999, 0.5, 0.75])
    w = reference_weights(c, 0.05)
    np.testing.assert_allclose(w[:7], [0.0, 0.5, 1.0, 1.0, 1.0, 0.5, 0.002], atol=1e-9)
    assert w[7] == 0 and w[8] == 0


def test_threaded_kernels_equal_the_serial_ones():
    rng = np.random.default_rng(2)
    big = _control_kernel.PARALLEL_MIN_BATCH + 7
    q = rng.normal(size=(big, 6, 2))
    out = np.empty((big, 6))
    _control_kernel.phase_from_xy(q, out)
    np.testing.assert_allclose(out, phase_of(q), atol=1e-15)
    beta = rng.uniform(0.3, 0.9, (big, 6))
    c = np.empty_like(out)
    f = np.empty_like(out)
    _control_kernel.compand_and_forces(out, beta, 0.1, 20.0, c, f)
    np.testing.assert_allclose(c, compand(out, beta), atol=1e-15)
    np.testing.assert_allclose(f, reference_forces(c, 0.1, 20.0), atol=1e-12)
