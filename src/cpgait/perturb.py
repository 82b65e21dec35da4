"""Seeded start perturbations: what makes the repeats of a deterministic physics run differ.

Flat-ground MuJoCo is deterministic, so repeats of one configuration agree to the last bit and say
nothing about spread. A real run starts a little differently every time: the oscillators are
switched on at some phase, the robot is set down by hand a few millimetres and degrees off. These
functions draw such a start from the run's ``seed`` (each from its own stream, so that adding one
perturbation does not change the draws of another, nor the terrain's height field, which takes
``seed`` itself):

* :func:`phase_offsets`: each oscillator's start phase offset [cycle], uniform in
  ``+-phase_jitter`` (``WalkConfig.phase_jitter``). A coupled ACPO network pulls the offsets back
  to the gait's; free-running sources (UV, ramp) keep them.
* :func:`pose_offset`: the body's start offset ``(dx [m], dy [m], dyaw [rad])``, uniform in
  ``+-pose_jitter_mm`` and ``+-yaw_jitter_deg`` (``WalkConfig.pose_jitter_mm``, ``yaw_jitter_deg``;
  MuJoCo).
"""

from __future__ import annotations

import math

import numpy as np

#: Stream tags under the run's seed (``numpy.random.default_rng((seed, tag))``).
PHASE_STREAM, POSE_STREAM = 1, 2


def phase_offsets(seed: int, n_legs: int, phase_jitter: float) -> np.ndarray:
    """Start phase offsets ``(n_legs,)`` [cycle], uniform in ``+-phase_jitter``; zeros when 0."""
    if phase_jitter <= 0.0:
        return np.zeros(n_legs)
    return np.random.default_rng((int(seed), PHASE_STREAM)).uniform(-phase_jitter, phase_jitter, n_legs)


def pose_offset(seed: int, pose_jitter_mm: float, yaw_jitter_deg: float) -> tuple[float, float, float]:
    """Start body offset ``(dx [m], dy [m], dyaw [rad])``, uniform in ``+-pose_jitter_mm`` (x, y)
    and ``+-yaw_jitter_deg``; zeros when both are 0."""
    if pose_jitter_mm <= 0.0 and yaw_jitter_deg <= 0.0:
        return 0.0, 0.0, 0.0
    u = np.random.default_rng((int(seed), POSE_STREAM)).uniform(-1.0, 1.0, 3)
    return (float(u[0] * pose_jitter_mm * 1e-3), float(u[1] * pose_jitter_mm * 1e-3),
            float(math.radians(u[2] * yaw_jitter_deg)))

