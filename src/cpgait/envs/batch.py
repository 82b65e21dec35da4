"""Kinematic robots' policy steps in one compiled call: the batched controller of the environments.

A :class:`RobotBatch` holds some :class:`~cpgait.envs.walker.CpgaitEnv` on the kinematic walker
(one for a single environment, a share of a vector's robots on each of its threads). Its
:meth:`RobotBatch.run` makes one call of :func:`cpgait.envs._kernel.policy_steps`, which runs each
robot's control steps and writes its observation, so what a robot costs over its step loop is its
action's Python (``CpgaitEnv._begin``) and its result's (``CpgaitEnv._finish``). The robots'
arguments stay on the compiled side between calls; a robot whose objects changed since the last
call (by identity: a new ``Params`` after an action, a grown trace, a reset) is put in again first.
MuJoCo robots take the walk's own path (:meth:`cpgait.pipeline.walk.Walk.run_to`: video frames,
falls and the simulator's bookkeeping are its Python's).
"""

from __future__ import annotations

import numpy as np

from . import _kernel
from ..pipeline.fastcall import entry_point
from ..pipeline.notice import compile_notice
from ..pipeline.step import OK


#: What the first batched call of a process says when it waits for numba.
BATCH_NOTICE = ("compiling the environments' batched controller (once after an install: about a minute; later "
                "runs load it in a second)")


class RobotBatch:
    """The environments ``envs`` (each reset, on the kinematic walker, with the same decimation)
    stepped by one compiled call."""

    def __init__(self, envs):
        self.envs = list(envs)
        self.decimation = self.envs[0].decimation
        self._robots = None   # the typed List, made at the first run
        self._known: list[tuple] = [()] * len(self.envs)
        self._all = np.ones(len(self.envs), dtype=np.bool_)

    @staticmethod
    def _arguments(env) -> tuple:
        w = env._walk
        b = w.built
        return b.params, b.state, b.sense, b.scratch, w.tr, w.progress, env._work

    def _put(self, active: np.ndarray) -> None:
        for i, env in enumerate(self.envs):
            if not active[i]:
                continue
            args = self._arguments(env)
            known = self._known[i]
            if len(known) == len(args) and all(a is b for a, b in zip(args, known)):
                continue
            if self._robots is None:   # the list is made with every robot in order
                self._robots = entry_point(_kernel.new_batch, (args,))(args)
                for j in range(len(self.envs)):   # a place held until robot j runs (and the put
                    self._put_one(j, args)        # compiled now, under the first call's notice)
            else:
                self._put_one(i, args)
            self._known[i] = args

    def _put_one(self, i: int, args: tuple) -> None:
        # through the compiled entry point (pipeline.fastcall): numba's dispatcher would type the
        # robot's named tuples of arrays again at every put
        entry_point(_kernel.put_robot, (self._robots, i, args))(self._robots, i, args)

    def run(self, active: np.ndarray | None = None) -> None:
        """One policy step (``decimation`` control steps and the observation) of every robot with
        ``active[i]`` (default: all), each after its ``_begin``; their walks' ``k`` follow."""
        active = self._all if active is None else active
        with compile_notice(BATCH_NOTICE):
            self._put(active)
            _kernel.policy_steps(self._robots, self.decimation, active)
        for i, env in enumerate(self.envs):
            if active[i]:
                w = env._walk
                w.k = int(w.progress[0])
                if w.progress[1] != OK:   # the kinematic walker has no stop: a broken invariant
                    raise RuntimeError(f"robot {i}: the step loop stopped with status {int(w.progress[1])}")
