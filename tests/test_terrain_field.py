"""The uneven ground's height field (cpgait.terrain): deep enough under a soft foot, and as wide as
the walk it carries."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import cpgait
from cpgait.terrain import (FIELD_BASE_M, FIELD_MARGIN_M, MAX_FIELD_SIZE_M, MIN_FIELD_SIZE_M, field_size_m,
                            make_terrain)

CORPUS = Path(__file__).resolve().parent / "models" / "corpus"


def test_the_field_holds_the_planned_walk_with_a_margin():
    assert field_size_m(0.3) == MIN_FIELD_SIZE_M                        # a short walk: the least field
    assert field_size_m(10.0) == pytest.approx(2 * (10.0 + FIELD_MARGIN_M))
    assert make_terrain("uneven", distance_m=10.0).size_m == pytest.approx(22.0)
    assert make_terrain("uneven").size_m == MIN_FIELD_SIZE_M            # no walk given: the default
    with pytest.warns(UserWarning, match="leaves it onto flat ground"):
        assert field_size_m(100.0) == MAX_FIELD_SIZE_M
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        field_size_m(MAX_FIELD_SIZE_M / 2 - FIELD_MARGIN_M)             # just fits: no warning


def test_a_walk_sizes_its_field_from_its_planned_distance():
    mujoco = pytest.importorskip("mujoco")
    from cpgait.backends.mujoco.backend import MujocoBackend
    from cpgait.pipeline.config import WalkConfig, resolve
    cfg = resolve(WalkConfig(gait="trot", backend="mujoco", terrain="uneven", duration_s=30.0))
    assert cfg.planned_distance_m == pytest.approx(cfg.planned_speed_mps * 30.0)
    backend = MujocoBackend.from_config(cfg, cpgait.get_robot("quadruped"))
    m = backend.model
    k = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_HFIELD, "terrain")
    assert m.hfield_size[k][0] >= cfg.planned_distance_m + FIELD_MARGIN_M   # the field's half-side: the walk ahead
    assert m.hfield_size[k][3] == pytest.approx(FIELD_BASE_M)
    backend.close()


def test_a_soft_foot_on_rough_ground_is_held_by_its_surface(tmp_path):
    """Menagerie's Go2 stands with its soft feet ~18 mm deep in the ground; on a 10 mm base the feet went
    through the field's bottom face, which pushed them down: 4.3 kN on one foot (29 x the weight) on
    2 mm of roughness, the trot stalled at 0.3 x plan."""
    pytest.importorskip("mujoco")
    from cpgait.cli import main
    toml = tmp_path / "go2.toml"
    assert main(["robots", "--import", str(CORPUS / "menagerie_go2" / "go2.xml"), "--out", str(toml),
                 "--no-check-walk"]) == 0
    r = cpgait.walk(robot=str(toml), gait="trot", backend="mujoco", duration_s=4.0, terrain="uneven",
                    roughness_mm=2.0)
    weight = cpgait.get_robot(str(toml)).total_mass_kg * 9.81
    assert not r.metrics["fell"]
    assert float(np.max(r.arrays["force"])) < 3.0 * weight              # no foot carries more than 3 x the body
    assert r.metrics["speed_mps"] > 0.8 * r.metrics["expected_speed_mps"]
