"""Training the FFNN on inverse-kinematics targets (chapter sections 3.1 and 4.1, Fig. 4).

Targets: a foot path (:mod:`.trajectories`) through the leg's IK gives joint angles as a function
of the phase; :func:`training_set` samples them over the temporal reference. Methods
(:data:`METHODS`):

==========  ==================================================================================
``batch``   Model 1: batch back-propagation on the whole set (default 1000 points, evenly spread
            over the cycle), gradient descent with momentum 0.9 and an adaptive learning rate
            (MATLAB NNTOOLS ``traingdx`` rules: x1.05 after an epoch that lowers the loss, x0.7 and
            the step undone when it rises by more than 4 %); ``iterations`` = epochs (500), stops
            early once the LMS error is below ``target_lms_pct`` (2 %).
``online``  Model 2: point-by-point back-propagation without momentum, constant learning rate,
            on ``n_points`` (100) target points drawn at random on the reference trajectory, one
            random point per iteration (0.5 to 8 million iterations). Compiled with numba.
``adam``    A modern option: full-batch Adam (Kingma & Ba 2015; beta1 0.9, beta2 0.999), ``iterations``
            = steps, stops early at ``target_lms_pct``.
==========  ==================================================================================

**LMS error in %** (:func:`lms_error_pct`): the root-mean-square joint error over the points and
the three joints, each joint's error divided by that joint's range (max - min) over the target
trajectory, times 100. 2 % means the network is off by 2 % of each joint's swing, on average in the
RMS sense. **Ripple** (:func:`ripple_pct`) is the same measure on a dense, even phase grid
(2000 points) rather than on the training points: it includes the oscillations *between* the
training points that the chapter's Fig. 8 shows.

Everything random comes from ``numpy.random.default_rng(seed)``; the loss curve (LMS % against
iteration) is recorded in the network's ``training`` record.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from typing import Callable, Sequence

import numpy as np

from ..errors import CpgaitError, check_choice, check_finite, check_positive, check_range
from . import ffnn as F
from ._ffnn_kernel import sgd_points

METHODS: tuple[str, ...] = ("batch", "online", "adam")
"""Training methods (module docstring)."""

DEFAULT_OUTPUT = {"batch": "sigmoid", "online": "linear", "adam": "linear"}
"""The output layer each method uses by default: Model 1 trains by batch, Model 2 point by point."""

DEFAULT_POINTS = {"batch": 1000, "online": 100, "adam": 1000}
DEFAULT_LR = {"batch": 0.05, "online": 0.2, "adam": 0.01}

JointTargets = Callable[[np.ndarray], np.ndarray]
"""``joint_targets(phase (n,)) -> q (n, 3)`` [rad]: the target joint angles along the cycle."""


# --------------------------------------------------------------------------- metrics
def lms_error_pct(q, q_target, q_range=None) -> float:
    """LMS error in % (module docstring): ``100 * sqrt(mean(((q - q_target) / range_j)^2))``.

    q, q_target: (P, N) [rad]; q_range: (N,) [rad] per-joint range, default ``ptp(q_target)``.
    """
    q = np.asarray(q, dtype=float)
    t = np.asarray(q_target, dtype=float)
    rng = np.ptp(t.reshape(-1, t.shape[-1]), axis=0) if q_range is None else np.asarray(q_range, dtype=float)
    rng = np.maximum(rng, 1e-9)
    return 100.0 * float(np.sqrt(np.mean(((q - t) / rng) ** 2)))


def ripple_pct(net: F.FFNN, joint_targets: JointTargets, *, mode=None, n: int = 2000, pacemaker=None,
               q_range=None) -> float:
    """The LMS error in % of ``net`` on an even grid of ``n`` phases over one cycle (module docstring)."""
    c = np.arange(n) / n
    q_t = np.asarray(joint_targets(c), dtype=float)
    ref = reference_input(net.input_kind, c, pacemaker=pacemaker)
    return lms_error_pct(net.joint_angles(ref, mode), q_t, q_range)


# --------------------------------------------------------------------------- inputs and targets
def reference_input(kind: str, cphase, *, radius: float = 1.0, pacemaker=None) -> np.ndarray:
    """The temporal reference at companded phase ``cphase`` ``(...)`` -> ``(..., d)``.

    ramp: ``c`` (d = 1); uv: ``(sin 2 pi c, cos 2 pi c)`` (Eq. 3.1, as
    :func:`cpgait.temporal.references.uv_circle`); acpo: ``radius (cos 2 pi c, sin 2 pi c)`` (as
    :func:`cpgait.temporal.acpo.state_from_phases`; the locked ACPO state); ctrnn: the state of
    ``pacemaker`` (a :class:`cpgait.temporal.ctrnn.CTRNNPacemaker`, default the Beer 1995 oscillator
    at 1 Hz) at that phase.
    """
    check_choice("input", kind, F.INPUT_KINDS)
    c = np.mod(np.asarray(cphase, dtype=float), 1.0)
    ang = 2.0 * np.pi * c
    if kind == "ramp":
        return c[..., None]
    if kind == "uv":
        return np.stack([np.sin(ang), np.cos(ang)], axis=-1)
    if kind == "acpo":
        r = check_positive("radius", radius)
        return np.stack([r * np.cos(ang), r * np.sin(ang)], axis=-1)
    return (pacemaker or default_pacemaker()).state_at_phase(c)


_PACEMAKER = None


def default_pacemaker():
    """The CTRNN pacemaker used for ``ctrnn`` inputs: Beer's 2-neuron oscillator, 1 Hz, 2000 samples."""
    global _PACEMAKER
    if _PACEMAKER is None:
        from ..temporal.ctrnn import BEER_1995_OSCILLATOR, CTRNNPacemaker
        _PACEMAKER = CTRNNPacemaker.from_params(BEER_1995_OSCILLATOR, 1.0, samples=2000)
    return _PACEMAKER


@dataclass(frozen=True, eq=False)
class TrainingSet:
    """Training points. phase (P,); ref (P, d) the temporal reference; mode (P,) or None; q (P, 3) [rad]."""

    phase: np.ndarray
    ref: np.ndarray
    mode: np.ndarray | None
    q: np.ndarray

    def __post_init__(self):
        p = len(self.phase)
        if self.ref.shape[0] != p or self.q.shape[0] != p or (self.mode is not None and self.mode.shape != (p,)):
            raise CpgaitError(f"training set shapes phase {self.phase.shape}, ref {self.ref.shape}, q {self.q.shape} "
                              "do not agree on the number of points")
        check_finite("training targets q", self.q)


def training_set(joint_targets: JointTargets | Sequence[JointTargets], input_kind: str, *, n_points: int,
                 sampling: str = "even", rng: np.random.Generator | None = None,
                 mode_values: Sequence[float] | None = None, radius: float = 1.0, pacemaker=None) -> TrainingSet:
    """Sample targets over the temporal reference.

    joint_targets: one :data:`JointTargets`, or one per shape when ``mode_values`` (same length) gives
    each shape's ``mode`` input value. n_points: points per shape. sampling: ``even`` (an even phase
    grid, batch training) or ``random`` (uniform random phases from ``rng``, point-by-point training).
    """
    check_choice("input", input_kind, F.INPUT_KINDS)
    check_choice("sampling", sampling, ("even", "random"))
    n = int(check_range("n_points", n_points, 2))
    if callable(joint_targets):
        joint_targets = [joint_targets]
    targets = list(joint_targets)
    if mode_values is not None and len(mode_values) != len(targets):
        raise CpgaitError(f"mode_values has {len(mode_values)} values for {len(targets)} shapes; one per shape is required")
    if mode_values is None and len(targets) != 1:
        raise CpgaitError(f"{len(targets)} shapes need mode_values (one mode input value per shape)")
    if sampling == "random" and rng is None:
        raise CpgaitError("sampling = 'random' needs an rng (numpy Generator)")
    phases, modes, qs = [], [], []
    for i, fn in enumerate(targets):
        c = np.arange(n) / n if sampling == "even" else rng.random(n)
        q = np.asarray(fn(c), dtype=float)
        if q.shape != (n, 3):
            raise CpgaitError(f"joint_targets returned shape {q.shape}; ({n}, 3) is required")
        phases.append(c)
        qs.append(q)
        if mode_values is not None:
            modes.append(np.full(n, float(mode_values[i])))
    phase = np.concatenate(phases)
    ref = reference_input(input_kind, phase, radius=radius, pacemaker=pacemaker)
    return TrainingSet(phase, ref, None if mode_values is None else np.concatenate(modes), np.concatenate(qs))


def ik_joint_targets(spec, path, leg: int | str = 0, *, beta: float = 0.5, knee: str | None = None) -> JointTargets:
    """Targets from a foot path through a robot's IK: ``phase (n,) -> q (n, 3)`` of one leg [rad].

    spec: a :class:`cpgait.robots.spec.RobotSpec`; path: a :class:`~cpgait.spatial.trajectories.FootPath`
    placed at the leg's neutral foot position, stroke along body x. Raises the kinematics'
    :class:`~cpgait.kinematics.WorkspaceError` when the path leaves the workspace.
    """
    from .. import kinematics
    from .trajectories import foot_targets_body

    idx = spec.leg_index(leg) if isinstance(leg, str) else int(leg)
    neutral = spec.neutral_feet_body()

    def targets(phase):
        c = np.asarray(phase, dtype=float)[:, None] * np.ones((1, spec.n_legs))
        p = foot_targets_body(path, c, neutral, beta=beta)
        return kinematics.q_from_foot_body(spec, p, knee=knee)[:, idx, :]

    return targets


# --------------------------------------------------------------------------- configuration
@dataclass(frozen=True)
class TrainConfig:
    """How to train. ``None`` fields take the method's default (module docstring).

    method: one of :data:`METHODS`; hidden: K >= 1; iterations: epochs (batch), point updates
    (online) or steps (adam); learning_rate > 0; n_points per shape; target_lms_pct: early stop
    (batch, adam); output: ``sigmoid`` | ``linear``; output_margin: the output scaling covers the
    targets' range widened by this fraction on each side (unless an explicit range is given to
    :func:`train`); record_points: loss-curve samples; seed: all randomness.
    """

    method: str = "online"
    hidden: int = 18
    iterations: int = 2_000_000
    learning_rate: float | None = None
    n_points: int | None = None
    target_lms_pct: float = 2.0
    output: str | None = None
    output_margin: float = 0.25
    record_points: int = 200
    seed: int = 0

    def __post_init__(self):
        check_choice("method", self.method, METHODS)
        for name in ("hidden", "iterations", "record_points"):
            v = getattr(self, name)
            if isinstance(v, bool) or not float(v).is_integer() or v < 1:
                raise CpgaitError(f"{name} = {v!r} is not allowed; an integer >= 1 is required")
            object.__setattr__(self, name, int(v))
        if self.learning_rate is not None:
            object.__setattr__(self, "learning_rate", check_positive("learning_rate", self.learning_rate))
        if self.n_points is not None:
            object.__setattr__(self, "n_points", int(check_range("n_points", self.n_points, 2)))
        object.__setattr__(self, "target_lms_pct", check_range("target_lms_pct", self.target_lms_pct, 0.0))
        if self.output is not None:
            check_choice("output", self.output, F.OUTPUTS)
        object.__setattr__(self, "output_margin", check_range("output_margin", self.output_margin, 0.0, 10.0))
        if isinstance(self.seed, bool) or not float(self.seed).is_integer() or self.seed < 0:
            raise CpgaitError(f"seed = {self.seed!r} is not allowed; an integer >= 0 is required")
        object.__setattr__(self, "seed", int(self.seed))

    @property
    def lr(self) -> float:
        return DEFAULT_LR[self.method] if self.learning_rate is None else self.learning_rate

    @property
    def points(self) -> int:
        return DEFAULT_POINTS[self.method] if self.n_points is None else self.n_points

    @property
    def output_layer(self) -> str:
        return DEFAULT_OUTPUT[self.method] if self.output is None else self.output

    @property
    def sampling(self) -> str:
        return "random" if self.method == "online" else "even"


# --------------------------------------------------------------------------- training
def initial_network(ts: TrainingSet, config: TrainConfig, *, input_kind: str, input_norm: str = "raw",
                    output_range=None, robot: str | None = None, leg: str | None = None) -> F.FFNN:
    """An untrained network for ``ts``: input normalisation from the set, output scaling, seeded weights.

    Inputs are mapped to [-1, 1] per column (the reference's extent over the set; a unit-normalised
    2-D reference is taken as the unit circle). output_range: ``(lo (3,), hi (3,))`` [rad], e.g. the
    joint limits; default the targets' range widened by ``config.output_margin`` on each side.
    """
    check_choice("input_norm", input_norm, F.INPUT_NORMS)
    ref = ts.ref
    if input_norm == "unit":
        ref = ref / np.maximum(np.linalg.norm(ref, axis=-1, keepdims=True), 1e-12)
    cols = [ref] + ([ts.mode[:, None]] if ts.mode is not None else [])
    x = np.concatenate(cols, axis=-1)
    lo, hi = x.min(axis=0), x.max(axis=0)
    span = np.where(hi - lo > 1e-12, hi - lo, 2.0)
    in_offset, in_scale = 0.5 * (lo + hi), 2.0 / span
    if output_range is None:
        t_lo, t_hi = ts.q.min(axis=0), ts.q.max(axis=0)
        pad = config.output_margin * np.maximum(t_hi - t_lo, 1e-6)
        out_lo, out_hi = t_lo - pad, t_hi + pad
    else:
        out_lo, out_hi = (np.asarray(v, dtype=float) for v in output_range)
        if np.any(ts.q < out_lo) or np.any(ts.q > out_hi):
            raise CpgaitError("output_range does not contain every training target; widen it")
    output = config.output_layer
    out_offset, out_scale = F.output_scaling(output, out_lo, out_hi)
    rng = np.random.default_rng(config.seed)
    w = F.init_weights(rng, x.shape[1], config.hidden, ts.q.shape[1])
    mode_range = None if ts.mode is None else (float(ts.mode.min()), float(ts.mode.max()))
    return F.FFNN(*w, output, in_offset, in_scale, out_offset, out_scale, input_kind, input_norm,
                  mode_range, robot, leg)


def _record_steps(total: int, n: int) -> np.ndarray:
    return np.unique(np.linspace(0, total, min(n, total) + 1).round().astype(np.int64))


def train(ts: TrainingSet, config: TrainConfig, *, input_kind: str, input_norm: str = "raw",
          output_range=None, robot: str | None = None, leg: str | None = None,
          progress: Callable[[int], None] | None = None, extra_record: dict | None = None,
          init: F.FFNN | None = None) -> F.FFNN:
    """Train a network on ``ts``; returns it with its ``training`` record.

    init: continue from this network (its weights and scalings) instead of a fresh seeded one; it must
    match the configuration, input kind and normalisation, robot and leg (else :class:`CpgaitError`).

    progress: called with the number of iterations done since the last call (a tqdm ``update``).
    The record holds the configuration, ``lms_pct`` (final, on the training points), ``iterations_run``,
    ``seconds``, ``loss_curve = {"iteration": [...], "lms_pct": [...]}`` and ``extra_record``.
    """
    if init is None:
        net = initial_network(ts, config, input_kind=input_kind, input_norm=input_norm,
                              output_range=output_range, robot=robot, leg=leg)
    else:
        F.check_compatible(init, what="initial network", n_hidden=config.hidden, output=config.output_layer,
                           input_kind=input_kind, input_norm=input_norm, has_mode=ts.mode is not None,
                           robot=robot, leg=leg)
        if ts.mode is not None and (ts.mode.min() < init.mode_range[0] or ts.mode.max() > init.mode_range[1]):
            raise CpgaitError(f"initial network: mode range {init.mode_range} does not cover the training "
                              f"modes [{ts.mode.min():g}, {ts.mode.max():g}]")
        net = init
    x = net.network_input(ts.ref, ts.mode)
    x = np.ascontiguousarray(x.reshape(-1, net.n_inputs))
    t = np.ascontiguousarray((ts.q - net.out_offset) / net.out_scale)
    q_range = np.ptp(ts.q, axis=0)
    sig = net.output == "sigmoid"
    w = list(net.weights())
    curve_it, curve_lms = [], []

    def lms(ws):
        _, y = F.forward(*ws, x, sig)
        return lms_error_pct(net.out_offset + net.out_scale * y, ts.q, q_range)

    start = time.perf_counter()
    curve_it.append(0)
    curve_lms.append(lms(w))
    steps = _record_steps(config.iterations, config.record_points)
    done = 0
    if config.method == "online":
        rng = np.random.default_rng(config.seed + 1)
        for stop in steps[1:]:
            order = rng.integers(0, len(x), int(stop - done)).astype(np.int64)
            sgd_points(w[0], w[1], w[2], w[3], x, t, order, config.lr, sig)
            if progress:
                progress(int(stop - done))
            done = int(stop)
            curve_it.append(done)
            curve_lms.append(lms(w))
            if not np.isfinite(curve_lms[-1]):
                raise CpgaitError(f"training diverged at iteration {done}; lower the learning rate "
                                  f"(learning_rate = {config.lr:g})")
    else:
        step_fn = _batch_stepper(config) if config.method == "batch" else _adam_stepper(config)
        record = set(steps.tolist())
        for epoch in range(1, config.iterations + 1):
            w = step_fn(w, x, t, sig)
            if progress:
                progress(1)
            done = epoch
            value = lms(w) if (epoch in record or config.target_lms_pct > 0) else None
            if epoch in record:
                curve_it.append(epoch)
                curve_lms.append(value)
            if value is not None and value < config.target_lms_pct:
                if curve_it[-1] != epoch:
                    curve_it.append(epoch)
                    curve_lms.append(value)
                if progress:
                    progress(config.iterations - epoch)
                break
    seconds = time.perf_counter() - start
    final = lms(w)
    if not np.isfinite(final):
        raise CpgaitError(f"training diverged; lower the learning rate (learning_rate = {config.lr:g})")
    record = {"config": asdict(config), "method": config.method, "learning_rate": config.lr,
              "n_points": len(x), "lms_pct": final, "iterations_run": done, "seconds": seconds,
              "loss_curve": {"iteration": curve_it, "lms_pct": curve_lms}}
    record |= dict(extra_record or {})
    return net.with_weights(*w, training=record)


def _batch_stepper(config: TrainConfig):
    """Batch gradient descent with momentum and adaptive learning rate (``traingdx`` rules)."""
    state = {"lr": config.lr, "v": None, "loss": None}
    mc, inc, dec, max_inc = 0.9, 1.05, 0.7, 1.04

    def step(w, x, t, sig):
        if state["loss"] is None:
            state["loss"], _ = F.gradient(*w, x, t, sig)
        _, g = F.gradient(*w, x, t, sig)
        if state["v"] is None:
            state["v"] = [np.zeros_like(a) for a in w]
        v = [mc * vi - (1 - mc) * state["lr"] * gi for vi, gi in zip(state["v"], g)]
        new = [a + vi for a, vi in zip(w, v)]
        new_loss = F.loss(*new, x, t, sig)
        if new_loss > max_inc * state["loss"]:
            state["lr"] *= dec
            state["v"] = [np.zeros_like(a) for a in w]
            return w
        if new_loss < state["loss"]:
            state["lr"] *= inc
        state["v"], state["loss"] = v, new_loss
        return new

    return step


def _adam_stepper(config: TrainConfig):
    """Full-batch Adam."""
    b1, b2, eps = 0.9, 0.999, 1e-8
    state = {"m": None, "v": None, "k": 0}

    def step(w, x, t, sig):
        _, g = F.gradient(*w, x, t, sig)
        if state["m"] is None:
            state["m"] = [np.zeros_like(a) for a in w]
            state["v"] = [np.zeros_like(a) for a in w]
        state["k"] += 1
        k = state["k"]
        out = []
        for i, (a, gi) in enumerate(zip(w, g)):
            state["m"][i] = b1 * state["m"][i] + (1 - b1) * gi
            state["v"][i] = b2 * state["v"][i] + (1 - b2) * gi * gi
            mh = state["m"][i] / (1 - b1 ** k)
            vh = state["v"][i] / (1 - b2 ** k)
            out.append(a - config.lr * mh / (np.sqrt(vh) + eps))
        return out

    return step


__all__ = ["METHODS", "TrainConfig", "TrainingSet", "default_pacemaker", "ik_joint_targets", "initial_network",
           "lms_error_pct", "reference_input", "ripple_pct", "train", "training_set"]
