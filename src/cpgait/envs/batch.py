"""Kinematic robots' policy steps, one after another in one thread: the batched controller of the environments.

A :class:`RobotBatch` holds some :class:`~cpgait.envs.walker.CpgaitEnv` on the kinematic walker
(one for a single environment, a share of a vector's robots on each of its threads). Its
:meth:`RobotBatch.run` runs each robot's control steps (the compiled step loop,
:func:`cpgait.pipeline.step.run_chunk`) and writes its observation
(:func:`cpgait.envs._kernel.observe_robot`), two compiled calls a robot that each pass one object,
the robot's :class:`~cpgait.pipeline.robot.Robot` (made anew only when a robot's objects changed: a
new ``Params`` after an action, a grown trace, a reset). Both release the GIL, so the threads of a
vector step their robots in parallel. The step loop is the walk's own compiled function: an
environment compiles nothing of its own but the observation. MuJoCo robots take the walk's own
path (:meth:`cpgait.pipeline.walk.Walk.run_to`: video frames, falls and the simulator's
bookkeeping are its Python's).
"""

from __future__ import annotations

import numpy as np

from . import _kernel
from ..pipeline.notice import compile_notice
from ..pipeline.step import OK, run_chunk


#: What the first batched call of a process says when it waits for numba.
BATCH_NOTICE = ("compiling the environments' observation (once after an install: seconds; later "
                "runs load it at once)")


class RobotBatch:
    """The environments ``envs`` (each reset, on the kinematic walker, with the same decimation)
    stepped in turn by the compiled step loop."""

    def __init__(self, envs):
        self.envs = list(envs)
        self.decimation = self.envs[0].decimation
        self._all = np.ones(len(self.envs), dtype=np.bool_)

    def run(self, active: np.ndarray | None = None) -> None:
        """One policy step (``decimation`` control steps and the observation) of every robot with
        ``active[i]`` (default: all), each after its ``_begin``; their walks' ``k`` follow."""
        active = self._all if active is None else active
        steps = self.decimation
        with compile_notice(BATCH_NOTICE):
            for i, env in enumerate(self.envs):
                if not active[i]:
                    continue
                w = env._walk
                robot = w.robot()
                k0 = w.k
                run_chunk(k0, k0 + steps, robot, -1.0)
                w.k = int(w.progress[0])
                if w.progress[1] != OK:   # the kinematic walker has no stop: a broken invariant
                    raise RuntimeError(f"robot {i}: the step loop stopped with status {int(w.progress[1])}")
                _kernel.observe_robot(k0, w.k, robot, env._work)
