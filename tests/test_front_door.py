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


def test_the_numba_cache_is_cleared_when_a_source_changes(tmp_path):
    from cpgait._numba_cache import refresh

    pkg = tmp_path / "pkg"
    (pkg / "__pycache__").mkdir(parents=True)
    (pkg / "kernel.py").write_text("x = 1\n")
    (pkg / "loop.py").write_text("y = 2\n")
    cached = [pkg / "__pycache__" / "loop.run-10.py311.nbi", pkg / "__pycache__" / "loop.run-10.py311.1.nbc"]
    for f in cached:
        f.write_bytes(b"old")
    assert refresh(pkg) and not any(f.exists() for f in cached)   # no record yet: start clean
    for f in cached:
        f.write_bytes(b"new")
    assert not refresh(pkg) and all(f.exists() for f in cached)   # nothing changed: kept
    import os
    st = (pkg / "kernel.py").stat()
    (pkg / "kernel.py").write_text("x = 3\n")                     # a callee edited (same size)
    os.utime(pkg / "kernel.py", ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000))
    assert refresh(pkg) and not any(f.exists() for f in cached)   # the caller's cache goes too


def test_walk_and_robot_from_the_front_door(tmp_path):
    r = cpgait.walk(robot="hexapod", gait="tripod", duration_s=1.0)
    assert r.metrics["robot"] == "hexapod" and r.arrays["q"].shape == (51, 6, 3)
    base = cpgait.WalkConfig(robot="quadruped", duration_s=1.0)
    assert cpgait.walk(base, beta=0.8).metrics["beta"] == 0.8
    toml = tmp_path / "c.toml"
    toml.write_text('[gait]\nbeta = 0.9\n\n[run]\nduration_s = 1.0\n')
    assert cpgait.walk(toml).metrics["beta"] == 0.9
    assert cpgait.robot("quadruped").leg_names == ("LF", "RF", "LH", "RH")
    with pytest.raises(cpgait.CpgaitError):
        cpgait.walk(duration_s=-1)
