"""The CTRNN-synthesis GA: finds an oscillator at the target frequency (checked by an independent
solve_ivp integration), deterministic by seed, refuses an unreachable target; the CLI file plugs
into the temporal subsystem; non-oscillating parameters are refused as a pacemaker."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cpgait.cli import main
from cpgait.errors import CpgaitError
from cpgait.temporal import ga
from cpgait.temporal.ctrnn import BEER_1995_OSCILLATOR, CTRNNParams, ctrnn_derivative

TARGET_HZ = 2.0
FAST = ga.GAConfig(population=120, generations=40, seed=0)


@pytest.fixture(scope="module")
def result():
    return ga.synthesize_ctrnn(TARGET_HZ, FAST)


def _independent_frequency(d: dict, target_hz: float) -> float:
    """Frequency of neuron 0's output by scipy's adaptive RK45 (not our RK4, not our crossing code)."""
    tau, w, th = (np.array(d[k], dtype=float) for k in ("tau", "weights", "bias"))
    inp = np.array(d.get("input", [0.0, 0.0]), dtype=float)

    def f(_t, y):  # written out from DESIGN.md's errata form of Eq. 1.1
        s = 1.0 / (1.0 + np.exp(-(y + th)))
        return (-y + w @ s + inp) / tau

    t_end = 30.0 / target_hz
    sol = solve_ivp(f, (0.0, t_end), [0.0, 0.0], method="RK45", rtol=1e-9, atol=1e-11, dense_output=True)
    t = np.linspace(t_end / 3, t_end, 200_000)
    o = 1.0 / (1.0 + np.exp(-(sol.sol(t)[0] + th[0])))
    mid = 0.5 * (o.max() + o.min())
    up = np.flatnonzero((o[:-1] < mid) & (o[1:] >= mid))
    return (len(up) - 1) / (t[up[-1]] - t[up[0]])


def test_ga_finds_an_oscillator_within_5_percent_checked_by_solve_ivp(result):
    assert result.reached
    f = _independent_frequency(result.to_json(), TARGET_HZ)
    assert abs(f / TARGET_HZ - 1.0) < 0.05
    assert abs(result.frequency_hz / f - 1.0) < 0.01        # our measurement agrees with scipy's
    assert result.amplitude >= FAST.min_amplitude


def test_ga_respects_bounds_and_improves(result):
    b = ga.GABounds()
    p = result.params
    assert np.all((p.tau >= b.tau_s[0]) & (p.tau <= b.tau_s[1]))
    assert np.all((p.weights >= b.weight[0]) & (p.weights <= b.weight[1]))
    assert np.all((p.bias >= b.bias[0]) & (p.bias <= b.bias[1]))
    best = result.history["best"]
    assert all(b2 >= b1 for b1, b2 in zip(best, best[1:]))    # elitism: the best never gets worse
    assert len(best) == result.generations + 1


def test_ga_is_deterministic_by_seed():
    cfg = ga.GAConfig(population=30, generations=3, seed=7)
    a, b = ga.run_ga(1.0, cfg), ga.run_ga(1.0, cfg)
    np.testing.assert_array_equal(a.params.weights, b.params.weights)
    assert a.history == b.history
    c = ga.run_ga(1.0, ga.GAConfig(population=30, generations=3, seed=8))
    assert not np.array_equal(a.params.weights, c.params.weights)


def test_batched_measure_matches_one_by_one():
    rng = np.random.default_rng(0)
    genes = ga.initial_population(rng, 6, ga.GABounds())
    params = ga.decode(genes, ga.GABounds())
    f_batch, a_batch = ga.measure(params, 1.0, dt=0.004)
    for i in range(6):
        one = CTRNNParams(params.tau[i:i + 1], params.weights[i:i + 1], params.bias[i:i + 1])
        f1, a1 = ga.measure(one, 1.0, dt=0.004)
        np.testing.assert_allclose(a1[0], a_batch[i], rtol=1e-12)
        assert (np.isnan(f1[0]) and np.isnan(f_batch[i])) or f1[0] == pytest.approx(f_batch[i], rel=1e-12)


def test_fitness_prefers_the_target_and_a_usable_amplitude():
    fit = ga.fitness(np.array([1.0, 1.2, 0.8, np.nan, 1.0]), np.array([0.5, 0.5, 0.5, 0.0, 0.1]), 1.0, 0.3)
    assert fit[0] == 0.0 and fit[0] > fit[1] and fit[0] > fit[2] and fit[0] > fit[4]
    assert fit[3] < min(fit[1], fit[2], fit[4])
    assert fit[1] == pytest.approx(-np.log(1.2)) and fit[2] == pytest.approx(-np.log(1.25))   # scale-free


def test_unreachable_frequency_is_refused_with_the_best_found():
    with pytest.raises(CpgaitError, match="best found"):
        ga.synthesize_ctrnn(500.0, ga.GAConfig(population=12, generations=2, seed=0))


@pytest.mark.parametrize("kw", [{"population": 2}, {"elite": 300}, {"tolerance": 0.0}, {"seed": -1}])
def test_config_validation(kw):
    with pytest.raises(CpgaitError):
        ga.GAConfig(**kw)


def test_bounds_validation():
    with pytest.raises(CpgaitError):
        ga.GABounds(tau_s=(0.0, 1.0))
    with pytest.raises(CpgaitError):
        ga.GABounds(weight=(5.0, -5.0))


def test_cli_writes_a_file_that_plugs_into_the_temporal_subsystem(tmp_path, capsys):
    from cpgait.temporal.sources import make_source
    from cpgait.pipeline.build import load_ctrnn

    out = tmp_path / "osc.json"
    assert main(["synthesize-ctrnn", "--frequency", "2", "--seed", "0", "--population", "120",
                 "--generations", "40", "--out", str(out), "--no-progress"]) == 0
    d = json.loads(out.read_text())
    assert set(d) >= {"tau", "weights", "bias", "input", "frequency_hz"}
    assert np.shape(d["weights"]) == (2, 2) and len(d["tau"]) == 2
    assert abs(d["frequency_hz"] / 2.0 - 1) < 0.05
    # weights[i][j] from neuron j into neuron i: the file's derivative is ctrnn_derivative's
    p = CTRNNParams(d["tau"], d["weights"], d["bias"], d["input"])
    y = np.array([0.3, -0.2])
    s = 1 / (1 + np.exp(-(y + p.bias)))
    np.testing.assert_allclose(ctrnn_derivative(y, p), (-y + np.array(d["weights"]) @ s) / p.tau)
    pm = load_ctrnn(str(out), 0.5)
    src = make_source("ctrnn", 0.5, ctrnn=pm)
    st = src.init_state(np.array([0.0, 0.5, 0.25, 0.75]))
    assert st.shape == (4, 2)
    assert main(["synthesize-ctrnn", "--frequency", "2", "--out", str(out), "--no-progress"]) == 2   # exists
    assert "already exists" in capsys.readouterr().err


def test_cli_unreachable_target_exits_nonzero_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "x.json"
    rc = main(["synthesize-ctrnn", "--frequency", "500", "--population", "12", "--generations", "2",
               "--out", str(out), "--no-progress"])
    assert rc == 2 and not out.exists()
    assert "best found" in capsys.readouterr().err


def test_non_oscillating_parameters_are_refused_as_a_pacemaker(tmp_path):
    from cpgait.pipeline.build import load_ctrnn

    f = tmp_path / "dead.json"
    f.write_text(json.dumps({"tau": [1, 1], "weights": [[0, 0], [0, 0]], "bias": [0, 0], "input": [0, 0],
                             "frequency_hz": 1.0}))
    with pytest.raises(CpgaitError, match="do not oscillate"):
        load_ctrnn(str(f), 1.0)
    assert BEER_1995_OSCILLATOR.n_neurons == 2
