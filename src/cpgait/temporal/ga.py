"""A genetic algorithm that synthesises 2-neuron CTRNN pacemakers (the chapter's section 3.1).

The chapter (after Gallagher et al.) uses a GA to find CTRNN parameters; since the network only
serves as a pacemaker, "it is enough condition that the neural network output oscillates at a
given frequency omega". This module does exactly that, with numpy only.

**Why our own GA.** The search is 8-dimensional, box-bounded and its fitness is a whole-population
simulation; a real-coded GA of ~100 lines (tournament selection, blend crossover, Gaussian
mutation, elitism) is enough, keeps the dependency list short (DEAP / pygad would add a package
for a few lines of logic and evaluate individuals one at a time), and lets the fitness be one
vectorised batch: the whole population is integrated at once by the batched RK4 of
:func:`~cpgait.temporal.ctrnn.ctrnn_derivative` (:class:`CTRNNParams` with a leading batch axis).

**Genome** (8 genes in [0, 1], mapped onto :class:`GABounds`): ``tau_1, tau_2`` (log-uniform in
``tau_s``), ``w_11, w_12, w_21, w_22`` (``weight``; ``weights[i][j]`` from neuron j into neuron i,
the errata form of docs/conventions.md of Eq. 1.1), ``theta_1, theta_2`` (``bias``). External inputs are 0.
Half of the initial population is *centre-crossing* (Mathayomchan & Beer 2002:
``theta_i = -sum_j w_ij / 2``, where the richest dynamics, oscillations included, lie); the other
half is uniform. Randomness only from ``numpy.random.default_rng(seed)``.

**Fitness** (maximised, <= 0; :func:`evaluate`). Each network is integrated from ``y = 0`` with
RK4 at ``dt = min(T / 100, tau_lo / 4)`` (``T = 1 / f_target``) for ``settle_periods`` target
periods (dropped) and ``measure_periods`` more. On the measured window the output
``o_0 = sigma(y_0 + theta_0)`` of neuron 0 gives the frequency ``f`` (mean interval between
upward crossings of its mid-level, interpolated) and both outputs give the amplitude ``a``
(the smaller peak-to-peak of ``sigma(y_i + theta_i)``, in [0, 1]; both neurons must swing for the
state to circle, which the pacemaker's phase read-out needs)::

    oscillating (>= 3 crossings, a > 1e-3):  F = -|ln(f / f_target)| - 2 max(0, a_min - a)
    otherwise:                               F = -5 + a

so the frequency error is scale-free (a factor 2 too fast or too slow costs the same) and a
"usable amplitude" (``a >= a_min``, default 0.3) is required without rewarding more.
The run stops once the best individual is within ``tolerance`` (1 %) with a usable amplitude, or
after ``generations``. The winner is then re-measured with half the step over 20 periods (the
figure reported as ``frequency_hz``); :func:`synthesize_ctrnn` raises :class:`CpgaitError` with
the best found when that is not within ``max_error`` (5 %) of the target, e.g. a frequency the
tau bounds cannot reach.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import CpgaitError, check_positive, check_range
from .ctrnn import CTRNNParams, ctrnn_derivative, sigmoid
from .integrate import rk4_step

N_GENES = 8


@dataclass(frozen=True)
class GABounds:
    """Search box. ``tau_s`` [s] (searched log-uniformly), ``weight`` and ``bias`` (dimensionless)."""

    tau_s: tuple[float, float] = (0.02, 2.0)
    weight: tuple[float, float] = (-16.0, 16.0)
    bias: tuple[float, float] = (-16.0, 16.0)

    def __post_init__(self):
        for name in ("tau_s", "weight", "bias"):
            v = getattr(self, name)
            if len(v) != 2:
                raise CpgaitError(f"GA bound {name} = {v!r} must be a pair (lo, hi)")
            lo, hi = float(v[0]), float(v[1])
            check_range(f"GA bound {name} lo", lo)
            check_range(f"GA bound {name} hi", hi, lo=lo, lo_open=True)
            object.__setattr__(self, name, (lo, hi))
        check_positive("GA bound tau_s lo", self.tau_s[0])


@dataclass(frozen=True)
class GAConfig:
    """GA settings (module docstring). ``mutation_sigma`` is a fraction of each gene's range."""

    population: int = 200
    generations: int = 80
    elite: int = 2
    tournament: int = 3
    crossover_rate: float = 0.9
    mutation_rate: float = 0.25
    mutation_sigma: float = 0.08
    tolerance: float = 0.01
    max_error: float = 0.05
    min_amplitude: float = 0.3
    settle_periods: float = 4.0
    measure_periods: float = 5.0
    seed: int = 0

    def __post_init__(self):
        for name, lo in (("population", 4), ("generations", 1), ("elite", 0), ("tournament", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not float(v).is_integer() or v < lo:
                raise CpgaitError(f"GA {name} = {v!r} is not allowed; an integer >= {lo} is required")
            object.__setattr__(self, name, int(v))
        if self.elite >= self.population:
            raise CpgaitError(f"GA elite = {self.elite} must be smaller than the population {self.population}")
        for name in ("crossover_rate", "mutation_rate"):
            check_range(f"GA {name}", getattr(self, name), 0.0, 1.0)
        check_range("GA mutation_sigma", self.mutation_sigma, 0.0, 1.0, lo_open=True)
        check_range("GA tolerance", self.tolerance, 0.0, 1.0, lo_open=True)
        check_range("GA max_error", self.max_error, 0.0, 1.0, lo_open=True)
        check_range("GA min_amplitude", self.min_amplitude, 0.0, 1.0)
        check_range("GA settle_periods", self.settle_periods, 0.0)
        check_range("GA measure_periods", self.measure_periods, 2.0)
        if isinstance(self.seed, bool) or not float(self.seed).is_integer() or self.seed < 0:
            raise CpgaitError(f"seed = {self.seed!r} is not allowed; an integer >= 0 is required")
        object.__setattr__(self, "seed", int(self.seed))


@dataclass(frozen=True)
class GAResult:
    """Outcome of :func:`run_ga`.

    Attributes:
        params: the best network (one 2-neuron :class:`CTRNNParams`, no batch axis).
        target_hz, frequency_hz: the target and the winner's re-measured frequency [Hz] (NaN if it
            does not oscillate).
        amplitude: the winner's smaller output peak-to-peak, in [0, 1].
        error: ``|frequency_hz / target_hz - 1|`` (inf if no oscillation).
        fitness: its fitness in the GA.
        generations: generations run; reached: within ``max_error`` with a usable amplitude.
        history: ``{"best": [...], "mean": [...]}`` fitness per generation (initial population first).
        seconds: wall time.
    """

    params: CTRNNParams
    target_hz: float
    frequency_hz: float
    amplitude: float
    error: float
    fitness: float
    generations: int
    reached: bool
    history: dict = field(default_factory=dict)
    seconds: float = 0.0

    def to_json(self) -> dict:
        """The ``synthesize-ctrnn`` file: ``tau, weights, bias, input, frequency_hz`` (+ a synthesis record)."""
        p = self.params
        return {"tau": p.tau.tolist(), "weights": p.weights.tolist(), "bias": p.bias.tolist(),
                "input": p.inputs.tolist(), "frequency_hz": self.frequency_hz,
                "synthesis": {"method": "genetic algorithm (cpgait.temporal.ga)", "target_hz": self.target_hz,
                              "amplitude": self.amplitude, "error": self.error, "fitness": self.fitness,
                              "generations": self.generations, "seconds": self.seconds}}


# --------------------------------------------------------------------------- genome
def decode(genes: np.ndarray, bounds: GABounds) -> CTRNNParams:
    """Genes ``(P, 8)`` in [0, 1] -> a batch of P networks (module docstring for the layout)."""
    g = np.clip(np.asarray(genes, dtype=float), 0.0, 1.0)
    lt0, lt1 = np.log(bounds.tau_s[0]), np.log(bounds.tau_s[1])
    tau = np.exp(lt0 + g[:, 0:2] * (lt1 - lt0))
    w = bounds.weight[0] + g[:, 2:6] * (bounds.weight[1] - bounds.weight[0])
    th = bounds.bias[0] + g[:, 6:8] * (bounds.bias[1] - bounds.bias[0])
    return CTRNNParams(tau, w.reshape(-1, 2, 2), th)


def _bias_gene(theta: np.ndarray, bounds: GABounds) -> np.ndarray:
    return np.clip((theta - bounds.bias[0]) / (bounds.bias[1] - bounds.bias[0]), 0.0, 1.0)


def initial_population(rng: np.random.Generator, size: int, bounds: GABounds) -> np.ndarray:
    """``(size, 8)`` genes: half centre-crossing (theta_i = -sum_j w_ij / 2), half uniform."""
    genes = rng.random((size, N_GENES))
    half = size // 2
    w = decode(genes[:half], bounds).weights
    genes[:half, 6:8] = _bias_gene(-0.5 * w.sum(axis=-1), bounds)
    return genes


# --------------------------------------------------------------------------- fitness
def _crossing_periods(out: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Mean period [s] and crossing count per column of ``out`` ``(T, P)`` (upward mid-level crossings)."""
    mid = 0.5 * (out.max(axis=0) + out.min(axis=0))
    s = out - mid
    up = (s[:-1] < 0) & (s[1:] >= 0)
    count = up.sum(axis=0)
    frac = np.where(up, -s[:-1] / np.where(up, s[1:] - s[:-1], 1.0), 0.0)
    times = (np.arange(len(s) - 1)[:, None] + frac) * dt
    first = np.where(up, times, np.inf).min(axis=0)
    last = np.where(up, times, -np.inf).max(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        period = np.where(count >= 3, (last - first) / np.maximum(count - 1, 1), np.nan)
    return period, count


def measure(params: CTRNNParams, target_hz: float, *, settle_periods: float = 4.0, measure_periods: float = 5.0,
            dt: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Frequency [Hz] (NaN when not oscillating) and amplitude of every network of a batch ``(P,)``.

    Batched RK4 of Eq. 1.1 from ``y = 0``; see the module docstring for the measured quantities.
    """
    period_t = 1.0 / check_positive("target frequency", target_hz)
    if dt is None:
        dt = min(period_t / 100.0, float(np.min(params.tau)) / 4.0)
    y = np.zeros(params.tau.shape)
    for _ in range(int(round(settle_periods * period_t / dt))):
        y = rk4_step(ctrnn_derivative, y, dt, params)
    n = int(round(measure_periods * period_t / dt))
    outs = np.empty((n + 1,) + y.shape)
    outs[0] = y
    for k in range(n):
        y = rk4_step(ctrnn_derivative, y, dt, params)
        outs[k + 1] = y
    o = sigmoid(outs + params.bias)                                   # (T, P, 2)
    amp = (o.max(axis=0) - o.min(axis=0)).min(axis=-1)               # (P,)
    period, _ = _crossing_periods(o[..., 0].reshape(n + 1, -1), dt)
    period = period.reshape(amp.shape)
    freq = np.where((amp > 1e-3) & np.isfinite(period) & (period > 0), 1.0 / period, np.nan)
    return freq, amp


def fitness(freq: np.ndarray, amp: np.ndarray, target_hz: float, min_amplitude: float) -> np.ndarray:
    """The GA fitness (module docstring) of measured frequencies and amplitudes ``(P,)``."""
    ok = np.isfinite(freq)
    with np.errstate(invalid="ignore", divide="ignore"):
        err = np.abs(np.log(np.where(ok, freq, 1.0) / target_hz))
    osc = -err - 2.0 * np.maximum(0.0, min_amplitude - amp)
    return np.where(ok, osc, -5.0 + amp)


def evaluate(genes: np.ndarray, target_hz: float, bounds: GABounds, config: GAConfig):
    """``(fitness, freq, amp)``, each ``(P,)``, of a population of genes ``(P, 8)`` in one batch."""
    params = decode(genes, bounds)
    dt = min(1.0 / target_hz / 100.0, bounds.tau_s[0] / 4.0)
    freq, amp = measure(params, target_hz, settle_periods=config.settle_periods,
                        measure_periods=config.measure_periods, dt=dt)
    return fitness(freq, amp, target_hz, config.min_amplitude), freq, amp


# --------------------------------------------------------------------------- operators
def _tournament(rng, fit: np.ndarray, n: int, k: int) -> np.ndarray:
    cand = rng.integers(0, len(fit), (n, k))
    return cand[np.arange(n), np.argmax(fit[cand], axis=1)]


def _offspring(rng, genes: np.ndarray, fit: np.ndarray, n: int, config: GAConfig, sigma: float) -> np.ndarray:
    """n children: tournament parents, BLX-0.5 blend crossover, Gaussian mutation, clipped to [0, 1]."""
    a = genes[_tournament(rng, fit, n, config.tournament)]
    b = genes[_tournament(rng, fit, n, config.tournament)]
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    span = hi - lo
    blend = rng.uniform(lo - 0.5 * span, hi + 0.5 * span)
    cross = rng.random((n, 1)) < config.crossover_rate
    child = np.where(cross, blend, a)
    mut = rng.random(child.shape) < config.mutation_rate
    child = child + mut * rng.normal(0.0, sigma, child.shape)
    return np.clip(child, 0.0, 1.0)


def run_ga(target_hz: float, config: GAConfig = GAConfig(), bounds: GABounds = GABounds(),
           progress=None) -> GAResult:
    """Evolve 2-neuron CTRNNs towards ``target_hz`` (module docstring); never raises for a miss.

    progress: optional ``progress(generation, best_fitness)`` callback.
    """
    target_hz = check_positive("target frequency", target_hz)
    start = time.perf_counter()
    rng = np.random.default_rng(config.seed)
    genes = initial_population(rng, config.population, bounds)
    fit, freq, amp = evaluate(genes, target_hz, bounds, config)
    hist_best, hist_mean = [float(fit.max())], [float(fit.mean())]
    gen = 0

    def done(f, fr, am):
        i = int(np.argmax(f))
        return np.isfinite(fr[i]) and abs(fr[i] / target_hz - 1.0) <= config.tolerance and am[i] >= config.min_amplitude

    while gen < config.generations and not done(fit, freq, amp):
        gen += 1
        sigma = config.mutation_sigma * (1.0 - 0.7 * gen / config.generations)
        order = np.argsort(-fit)
        elite = genes[order[:config.elite]]
        children = _offspring(rng, genes, fit, config.population - config.elite, config, sigma)
        c_fit, c_freq, c_amp = evaluate(children, target_hz, bounds, config)
        genes = np.concatenate([elite, children])
        fit = np.concatenate([fit[order[:config.elite]], c_fit])
        freq = np.concatenate([freq[order[:config.elite]], c_freq])
        amp = np.concatenate([amp[order[:config.elite]], c_amp])
        hist_best.append(float(fit.max()))
        hist_mean.append(float(fit.mean()))
        if progress is not None:
            progress(gen, hist_best[-1])
    best = int(np.argmax(fit))
    p = decode(genes[best:best + 1], bounds)
    params = CTRNNParams(p.tau[0], p.weights[0], p.bias[0])
    f_final, a_final = measure(p, target_hz, settle_periods=config.settle_periods + 4.0, measure_periods=20.0,
                               dt=min(1.0 / target_hz / 200.0, bounds.tau_s[0] / 8.0))
    f_final, a_final = float(f_final[0]), float(a_final[0])
    err = abs(f_final / target_hz - 1.0) if np.isfinite(f_final) else float("inf")
    reached = bool(err <= config.max_error and a_final >= config.min_amplitude)
    return GAResult(params, target_hz, f_final, a_final, err, float(fit[best]), gen, reached,
                    {"best": hist_best, "mean": hist_mean}, time.perf_counter() - start)


def synthesize_ctrnn(target_hz: float, config: GAConfig = GAConfig(), bounds: GABounds = GABounds(),
                     progress=None) -> GAResult:
    """:func:`run_ga`, refusing a miss: raises :class:`CpgaitError` naming the best network found
    when it is not within ``config.max_error`` of ``target_hz`` with a usable amplitude."""
    res = run_ga(target_hz, config, bounds, progress)
    if not res.reached:
        p = res.params
        found = (f"{res.frequency_hz:.4g} Hz" if np.isfinite(res.frequency_hz) else "no oscillation")
        raise CpgaitError(
            f"the GA found no 2-neuron CTRNN within {100 * config.max_error:g} % of {target_hz:g} Hz with "
            f"amplitude >= {config.min_amplitude:g} inside the bounds tau {bounds.tau_s} s, weights {bounds.weight}, "
            f"bias {bounds.bias} after {res.generations} generations; best found: {found}, amplitude "
            f"{res.amplitude:.3f} (tau {np.round(p.tau, 4).tolist()}, weights {np.round(p.weights, 3).tolist()}, "
            f"bias {np.round(p.bias, 3).tolist()})")
    return res


__all__ = ["GABounds", "GAConfig", "GAResult", "decode", "evaluate", "fitness", "initial_population", "measure",
           "run_ga", "synthesize_ctrnn"]
