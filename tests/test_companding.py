"""Eq. 4.1: the companding curve's properties."""

import numpy as np
import pytest

from cpgait.companding import compand, expand, in_stance

BETAS = [0.05, 0.3, 0.5, 0.75, 0.85, 0.97]


@pytest.mark.parametrize("beta", BETAS)
def test_endpoints_and_breakpoint(beta):
    assert compand(0.0, beta) == pytest.approx(0.0)
    assert compand(beta, beta) == pytest.approx(0.5)
    assert compand(1.0, beta) == pytest.approx(1.0)


@pytest.mark.parametrize("beta", BETAS)
def test_continuous_and_monotone(beta):
    x = np.linspace(0, 1, 200001)
    c = compand(x, beta)
    d = np.diff(c)
    assert d.min() > 0
    slope_max = max(1 / (2 * beta), 1 / (2 * (1 - beta)))
    assert d.max() <= slope_max * (x[1] - x[0]) * (1 + 1e-9)  # no jump anywhere


@pytest.mark.parametrize("beta", BETAS)
def test_inverse(beta):
    x = np.random.default_rng(0).uniform(0, 1, 1000)
    np.testing.assert_allclose(expand(compand(x, beta), beta), x, atol=1e-12)


@pytest.mark.parametrize("beta", BETAS)
def test_fraction_of_time_in_support_is_beta(beta):
    t = np.arange(100000) / 100000  # uniform raw phase over one cycle
    assert in_stance(compand(t, beta)).mean() == pytest.approx(beta, abs=2e-5)
