"""The library's front door: ``import cpgait`` is light, and every public name resolves to its module's."""

from __future__ import annotations

import subprocess
import sys

import pytest

import cpgait


def test_import_cpgait_loads_neither_numba_nor_mujoco():
    code = "import sys, cpgait; print(sorted(m for m in ('numba', 'mujoco', 'matplotlib') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


@pytest.mark.parametrize("name", sorted(cpgait._EXPORTS))
def test_every_public_name_is_its_module_s(name):
    import importlib

    assert getattr(cpgait, name) is getattr(importlib.import_module(cpgait._EXPORTS[name]), name)
    assert name in dir(cpgait)


def test_an_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'walkk'"):
        cpgait.walkk   # noqa: B018


def test_a_walk_through_the_front_door():
    r = cpgait.run_walk(cpgait.WalkConfig(robot="hexapod", gait="tripod", duration_s=1.0))
    assert r.metrics["robot"] == "hexapod" and r.arrays["q"].shape == (51, 6, 3)
