"""The compiled code's named tuples are built by keyword from their fields' annotated types and
shapes (:mod:`cpgait.layout`): the placeholders derived, the real ones checked against the same specs."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pytest

from cpgait.layout import allocate, mismatches


class _Demo(NamedTuple):
    a: "f8[N,3]"
    b: "i8[M]"
    c: "b1[N+1]"
    d: "f8[3N]"
    e: "f8"
    f: "i4[2:2]"
    g: "fn"


def test_allocate_builds_every_field_from_its_spec():
    t = allocate(_Demo, {"N": 4, "M": 2}, g=len)
    assert t.a.shape == (4, 3) and t.a.dtype == np.float64
    assert t.b.shape == (2,) and t.b.dtype == np.int64
    assert t.c.shape == (5,) and t.c.dtype == np.bool_
    assert t.d.shape == (12,) and t.e == 0.0 and t.f.strides == (8,) and t.g is len
    assert mismatches(t, {"N": 4, "M": 2}) == []


def test_a_wrong_type_or_shape_or_name_is_caught():
    t = allocate(_Demo, {"N": 4, "M": 2}, g=len)
    bad = t._replace(a=np.zeros((4, 3), dtype=np.int64), b=np.zeros(3, dtype=np.int64), e=1)
    assert mismatches(bad, {"N": 4, "M": 2}) == ["a: int64[2-D], not f8[N,3]", "b: shape (3,), not i8[M] with {'N': 4, 'M': 2}",
                                                 "e: int, not f8"]
    with pytest.raises(TypeError, match="has no field 'z'"):
        allocate(_Demo, {"N": 1, "M": 1}, z=1)
    with pytest.raises(ValueError, match="needs a value"):
        allocate(_Demo, {"N": 1, "M": 1})
    with pytest.raises(ValueError, match="not a number or one of"):
        allocate(_Demo, {"N": 1})


def test_the_step_loop_s_tuples_have_their_declared_types():
    from cpgait.backends.mujoco.kernel import placeholder
    from cpgait.pipeline.build import build
    from cpgait.pipeline.config import WalkConfig, resolve
    from cpgait.pipeline.step import empty_scratch

    assert mismatches(placeholder(6), {"N": 6}) == []
    assert mismatches(empty_scratch(6, 5), {"N": 6, "M": 5}) == []
    b = build(resolve(WalkConfig(robot="hexapod", duration_s=0.5)))
    assert mismatches(b.scratch, {"N": 6}) == []
    for source in ("acpo", "uv", "ramp", "ctrnn"):   # each source's own fields, the others' placeholders
        tp = build(resolve(WalkConfig(robot="hexapod", temporal=source, duration_s=0.5))).params.temporal
        assert mismatches(tp, {"N": 6, "C": 0, "S": 1}) == []


@pytest.mark.physics
def test_the_mujoco_backend_builds_its_plant_as_declared():
    from cpgait.backends.mujoco.backend import MujocoBackend
    from cpgait.robots import get_robot

    be = MujocoBackend(get_robot("quadruped"), 0.02, settle_s=0.0)
    try:
        assert mismatches(be.plant.mujoco, {"N": 4}) == []
    finally:
        be.close()
