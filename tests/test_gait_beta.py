"""A robot's own default beta of a gait (the robot file's ``[gait_beta]``), and the import's
measurement of the trot's (issue 25: the gaits' defaults for each robot from its actuators)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

import cpgait
from cpgait.experiments.gait_beta import candidates, walk_score
from cpgait.pipeline.config import WalkConfig, resolve
from cpgait.robots import get_robot, load_robot_toml, robot_to_toml

CORPUS = Path(__file__).resolve().parent / "models" / "corpus"


def _quadruped_with(tmp_path, table: str) -> Path:
    """The built-in quadruped's robot file with ``table`` appended."""
    path = tmp_path / "own.toml"
    path.write_text(robot_to_toml(get_robot("quadruped")) + "\n" + table + "\n")
    return path


def test_a_robot_files_own_beta_is_the_default_of_its_gait_only(tmp_path):
    path = _quadruped_with(tmp_path, "[gait_beta]\ntrot = 0.6")
    robot = load_robot_toml(path)
    assert robot.own_beta("trot") == 0.6 and robot.own_beta("pace") is None
    assert get_robot("quadruped").gait_beta == ()                                      # the built-in: none
    again = tmp_path / "again.toml"
    again.write_text(robot_to_toml(robot))
    assert load_robot_toml(again).gait_beta == (("trot", 0.6),)                     # round trip
    assert resolve(WalkConfig(robot=str(path), gait="trot")).beta == 0.6
    assert resolve(WalkConfig(robot=str(path), gait="trot", beta=0.5)).beta == 0.5     # given: kept
    assert resolve(WalkConfig(robot=str(path), gait="pace")).beta == 0.5               # the registry's
    assert resolve(WalkConfig(gait="trot")).beta == 0.5                                # the built-in
    # a switch to the trot from a gait whose beta the trot does not allow takes the robot's own
    cfg = resolve(WalkConfig(robot=str(path), gait="wave", beta=0.9, switch_to="trot", switch_at_s=1.0))
    assert cfg.switch_beta == 0.6


@pytest.mark.parametrize("table, message", [
    ("[gait_beta]\ntrot = 0.95", r"gait_beta\.trot = 0\.95 is outside the range \[0\.4, 0\.8\] of gait 'trot'"),
    ("[gait_beta]\ntrott = 0.6", r"gait_beta\.trott: unknown gait; known: .*trot"),
    ("[gait_beta]\ntripod = 0.6", r"gait_beta\.tripod: gait 'tripod' is for 6 legs, not this robot's 4"),
    ("gait_beta = 0.6", r"gait_beta = 0\.6: a table \[gait_beta\] of gait = beta is required"),
])
def test_a_bad_own_beta_is_refused_in_one_line(tmp_path, table, message):
    text = robot_to_toml(get_robot("quadruped"))
    if not table.startswith("["):   # a plain key goes before the first table
        text = text.replace("\n[body]", f"\n{table}\n\n[body]", 1)
    else:
        text += "\n" + table + "\n"
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(cpgait.CpgaitError, match=message) as exc:
        get_robot(str(path))
    assert "\n" not in str(exc.value)


def test_the_search_tries_the_trot_from_its_default_in_steps_and_scores_a_walk_by_its_worst_target():
    assert candidates("trot") == [0.5, 0.55, 0.6, 0.65, 0.7]
    ok = {"fell": False, "speed_mps": 0.9, "expected_speed_mps": 1.0, "swing_contact_fraction": 0.01,
          "roll_abs_max_deg": 4.0, "pitch_abs_max_deg": 2.0}
    assert walk_score(ok) == pytest.approx(0.8)                           # roll 4 of 5 deg
    assert walk_score({**ok, "speed_mps": 0.8}) == pytest.approx(0.2 / 0.15)  # the speed 20 % short of 15 %
    assert walk_score({**ok, "swing_contact_fraction": 0.1}) == pytest.approx(2.0)
    assert walk_score({**ok, "fell": True}) == math.inf


@pytest.mark.physics
def test_an_import_measures_a_longer_support_for_a_torque_bound_trot(tmp_path):
    """MuJoCo Menagerie's ANYmal B: at beta 0.5 its joints sit at their 40 N m limit and it drags its
    feet; the import's search takes a longer support, at which every walk of the search meets the
    targets, and a walk at the robot's defaults is a trot at that beta."""
    pytest.importorskip("mujoco")
    from cpgait.cli import main
    out = tmp_path / "anymal.toml"
    assert main(["robots", "--import", str(CORPUS / "menagerie_anymal_b" / "anymal_b.xml"), "--out", str(out)]) == 0
    beta = get_robot(str(out)).own_beta("trot")
    assert beta is not None and 0.5 < beta <= 0.7
    report = (tmp_path / "anymal.report.md").read_text()
    assert f"trot beta {beta:g}: meets every target" in report
    first = next(line for line in report.splitlines() if line.startswith("| 0.5 |"))
    assert float(first.split("|")[-2]) > 1.0                                # 0.5 itself misses
    r = cpgait.walk(robot=str(out), gait="trot", backend="mujoco", duration_s=10.0)
    assert r.config.beta == beta and r.config.load_feedback > 0.0   # its own beta, the feedback on
    m = r.metrics
    assert not m["fell"] and m["swing_contact_fraction"] <= 0.05
    assert m["speed_mps"] == pytest.approx(m["expected_speed_mps"], rel=0.15)
