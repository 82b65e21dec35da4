"""One robot's step-loop arguments as one compiled object: what Python passes to the step loop.

The step loop (:func:`cpgait.pipeline.step.run_chunk`) works on a robot's named tuples of arrays:
:class:`~cpgait.pipeline.step.Params`, :class:`~cpgait.pipeline.step.State`, the plant's sensing,
:class:`~cpgait.pipeline.step.Scratch`, the trace and ``progress``, some 190 arrays. Passed from
Python one by one, every call would unbox each of them, and each compiled caller would need code
for all of them. A :class:`Robot` holds them once, on the compiled side (numba's ``structref``: a
reference-counted struct whose fields are the tuples), so a call passes one pointer. The walk
(:class:`cpgait.pipeline.walk.Walk`), the kinematic rollout and the environments' batched
controller (:mod:`cpgait.envs.batch`) call the same compiled step loop with it: one compile serves
them all.

A :class:`StepLoop` keeps a robot's :class:`Robot` and makes a new one when one of its objects is
replaced (a stage rebuilt by a run-time change, a grown trace): by identity, in a few
microseconds. With ``NUMBA_DISABLE_JIT=1`` a :class:`Robot` is a plain named tuple and the step
loop plain Python.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import config, njit, types
from numba.experimental import structref

from .ahead import CompileAhead
from .fastcall import entry_point, types_key
from .step import run_chunk, stage_calls

#: The fields of a :class:`Robot`, in the order of :func:`new_robot`'s arguments.
FIELDS = ("params", "state", "sense", "scratch", "trace", "progress")


@structref.register
class RobotType(types.StructRef):
    """numba's type of a :class:`Robot`: a struct of the robot's step-loop tuples (their types are
    its fields' types)."""

    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(t)) for name, t in fields)


class _RobotTuple(NamedTuple):
    """A :class:`Robot` without numba's JIT (``NUMBA_DISABLE_JIT=1``)."""

    params: object
    state: object
    sense: object
    scratch: object
    trace: object
    progress: np.ndarray


if config.DISABLE_JIT:
    Robot = _RobotTuple

    def new_robot(params, state, sense, scratch, trace, progress):
        """The :class:`Robot` of these objects (plain Python)."""
        return _RobotTuple(params, state, sense, scratch, trace, progress)
else:
    class Robot(structref.StructRefProxy):
        """One robot's step-loop arguments on the compiled side (:data:`FIELDS`). Made by
        :func:`new_robot`; compiled code reads ``robot.params``, ``robot.state``, ... ."""

    structref.define_constructor(Robot, RobotType, list(FIELDS))
    structref.define_boxing(RobotType, Robot)

    @njit(cache=True, no_cfunc_wrapper=True)
    def new_robot(params, state, sense, scratch, trace, progress):
        """The :class:`Robot` holding these objects (references to the same arrays: the step loop
        writes into them). ``progress``: (2,) int64."""
        return Robot(params, state, sense, scratch, trace, progress)


#: The argument types (:func:`cpgait.pipeline.fastcall.types_key`) the step loop was compiled, or
#: loaded, for in this process (:func:`compile_step_loop`).
_COMPILED: set = set()

#: The stage kernels compiled on another core while this process compiles the others
#: (:func:`cpgait.pipeline.step.stage_calls`' names; about half the step loop's compile each).
AHEAD = ("_controller",)


def compile_step_loop(objects: tuple) -> None:
    """Compile (or load from the cache) the step loop for a :class:`Robot` of ``objects``' types
    (:data:`FIELDS`' order) on two cores: :func:`new_robot` and the stages of :data:`AHEAD` in a
    helper process (:class:`cpgait.pipeline.ahead.CompileAhead`), the other stages here, then the
    loop itself, which finds every stage compiled. On a warm cache everything loads."""
    ty = new_robot.typeof_pyval
    sig = tuple(ty(o) for o in objects)
    stages = stage_calls(*objects[:5], typeof=ty)
    with CompileAhead([(new_robot, sig)] + [stages[name] for name in AHEAD]) as ahead:
        for name, (kernel, args) in stages.items():
            if name not in AHEAD:
                kernel.compile(args)
    ahead.wait()
    run_chunk.compile((types.int64, types.int64, RobotType(list(zip(FIELDS, sig))), types.float64))


class StepLoop:
    """The step-loop argument of one robot whose objects may be replaced between calls:
    :meth:`robot` gives the :class:`Robot` of the objects it is given, made anew only when one of
    them is another object than at the last call (and the step loop compiled, or loaded, for their
    types once per process), for :func:`cpgait.pipeline.step.run_chunk`."""

    def __init__(self):
        self._objects: tuple = ()
        self._robot = None

    def robot(self, params, state, sense, scratch, trace, progress):
        """The :class:`Robot` of these objects (the last one when they are the same objects)."""
        objects = (params, state, sense, scratch, trace, progress)
        known = self._objects
        if len(known) != len(objects) or any(a is not b for a, b in zip(objects, known)):
            key = False if config.DISABLE_JIT else types_key(objects)
            if key is not False and (key is None or key not in _COMPILED):
                compile_step_loop(objects)
                _COMPILED.add(key)
            # through the compiled entry point (pipeline.fastcall): numba's dispatcher would type
            # the named tuples of arrays on every new robot
            self._robot = entry_point(new_robot, objects, key)(*objects)
            self._objects = objects
        return self._robot
