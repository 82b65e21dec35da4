"""A built walk run through the step loop on its own kinematic plant, start to end, in one call: the
nominal trajectory the ``sway`` reference is planned from (:func:`cpgait.pipeline.build.sway_table`).

It needs only the step loop and the trace (not :mod:`cpgait.pipeline.walk`, which builds), so the
build can plan from it without an import cycle; :func:`trace_spec` is the one rule of which optional
arrays a run records, for it and for :class:`cpgait.pipeline.walk.Walk`.
"""

from __future__ import annotations

import numpy as np

from ..backends.kinematic import kinematic_start
from . import step, trace
from .robot import StepLoop


def trace_spec(params, physics: bool = False, servos: bool = False) -> trace.TraceSpec:
    """Which optional arrays a run of the stages ``params`` (a :class:`~cpgait.pipeline.step.Params`)
    records: the physics arrays with a plant that senses forces, the loop's and the admittance's with
    those stages on, each feedback kind's when it is on, the servo pulses on a real-time device."""
    loop = params.loop.kind > 0
    fb = params.feedback
    return trace.TraceSpec(physics=physics, loop=loop, admittance=loop and physics and params.admittance.active,
                           load_feedback=fb.load_sigma > 0.0, attitude=fb.attitude_gain > 0.0,
                           placement=fb.placement_gain_s > 0.0, servos=servos)


def kinematic_rollout(built, n_steps: int) -> dict:
    """The recorded arrays (:func:`cpgait.pipeline.trace.arrays_of`) of ``n_steps`` steps of the
    :class:`~cpgait.pipeline.build.Built` ``built`` on its kinematic plant, from its start pose (as
    :meth:`cpgait.pipeline.walk.Walk.start` and one ``run_to``: the same calls, the same numbers)."""
    b = built
    tr = trace.allocate(n_steps, b.robot.n_legs, trace_spec(b.params))
    progress = np.zeros(2, dtype=np.int64)
    robot = StepLoop().robot(b.params, b.state, b.sense, b.scratch, tr, progress)
    step.run_chunk(step.START_STEP, 0, robot, -1.0)
    q0 = b.state.q_ref.reshape(b.robot.n_legs, 3).copy()
    kinematic_start(q0, b.params.plant.kin_state, b.params.plant.kin_consts)
    step.run_chunk(0, n_steps, robot, -1.0)
    return trace.arrays_of(tr, int(progress[0]))
