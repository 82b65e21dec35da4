"""The defaults a dynamic gait gets (issue 25): the feet's centre under the robot's centre of mass
(measured standing at import) and the stability loop's integral off where the support is a line;
the crawl keeps the chapter's loop."""

from __future__ import annotations

from pathlib import Path

import pytest

import cpgait
from cpgait.pipeline.config import WalkConfig, resolve
from cpgait.robots import get_robot

CORPUS = Path(__file__).resolve().parent / "models" / "corpus"


@pytest.fixture(scope="module")
def dog12(tmp_path_factory) -> Path:
    """The project's dog12 imported (its robot file, with the centre of mass measured standing)."""
    pytest.importorskip("mujoco")
    from cpgait.cli import main
    out = tmp_path_factory.mktemp("dog12") / "dog12.toml"
    assert main(["robots", "--import", str(CORPUS.parent / "dog12.xml"), "--out", str(out), "--no-check-walk"]) == 0
    return out


def _with_com(tmp_path, dog12, com_text) -> Path:
    """dog12's robot file with ``com_offset_m = com_text``."""
    lines = [f"com_offset_m = {com_text}" if line.startswith("com_offset_m") else line
             for line in dog12.read_text().splitlines()]
    path = tmp_path / "offset.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_the_displacement_factor_starts_with_the_feet_under_the_centre_of_mass(tmp_path, dog12):
    assert resolve(WalkConfig()).df_mm == (0.0, 0.0)                                   # the built-ins: centred
    from cpgait.robots import load_robot_toml
    path = _with_com(tmp_path, dog12, "[-0.0141, 0.0019]")
    assert load_robot_toml(path).model.com_offset_m == pytest.approx((-0.0141, 0.0019))   # round trip
    assert resolve(WalkConfig(robot=str(path), gait="trot")).df_mm == pytest.approx((-14.1, 1.9))
    assert resolve(WalkConfig(robot=str(path), df_mm=(3.0, 0.0))).df_mm == (3.0, 0.0)   # given: kept


def test_a_bad_centre_of_mass_offset_in_a_robot_file_is_refused_in_one_line(tmp_path, dog12):
    path = _with_com(tmp_path, dog12, "[0.1]")
    with pytest.raises(cpgait.CpgaitError, match=r"com_offset_m = \[0\.1\] is not allowed; a list of 2 numbers"):
        get_robot(str(path))


def test_the_loop_integral_is_off_for_a_gait_on_a_support_line_only():
    assert resolve(WalkConfig(gait="trot", backend="mujoco")).pi_ki == 0.0
    assert resolve(WalkConfig(gait="bound", backend="mujoco")).pi_ki == 0.0
    assert resolve(WalkConfig(gait="wave")).pi_ki == pytest.approx(0.05)                # the crawl: the chapter's
    assert resolve(WalkConfig(robot="hexapod", gait="tripod")).pi_ki == pytest.approx(0.05)
    assert resolve(WalkConfig(gait="trot", pi_ki=0.05)).pi_ki == 0.05                   # given: kept
    assert resolve(WalkConfig(gait="trot")).pcrg == "bfp"                              # its feedforward stays


def test_an_import_measures_where_the_centre_of_mass_stands(tmp_path):
    """Menagerie's A1 stands with its centre of mass behind the centre of its feet (-15 mm measured),
    a little to the left (its trunk's inertia is 4 mm left in the model)."""
    pytest.importorskip("mujoco")
    from cpgait.cli import main
    out = tmp_path / "a1.toml"
    assert main(["robots", "--import", str(CORPUS / "menagerie_a1" / "a1.xml"), "--out", str(out),
                 "--no-check-walk"]) == 0
    x, y = get_robot(str(out)).model.com_offset_m
    assert -0.025 < x < -0.005 and abs(y) < 0.005


def test_the_load_feedback_is_on_by_default_for_a_dynamic_gait_in_mujoco_only(dog12):
    assert resolve(WalkConfig(gait="trot", backend="mujoco")).load_feedback == 1.5      # the built-ins'
    assert resolve(WalkConfig(gait="bound", backend="mujoco")).load_feedback == 1.5
    assert resolve(WalkConfig(gait="wave", backend="mujoco")).load_feedback == 0.0      # static: off
    assert resolve(WalkConfig(gait="trot")).load_feedback == 0.0                        # no loads sensed
    assert resolve(WalkConfig(gait="trot", backend="mujoco", temporal="ramp")).load_feedback == 0.0  # no oscillator
    assert resolve(WalkConfig(gait="trot", backend="mujoco", load_feedback=0.0)).load_feedback == 0.0  # given
    # an imported robot's: the built-ins' scaled as a rate by its size (Froude), 1.5 / sqrt(s)
    from cpgait.robots.similarity import size_factor
    s = size_factor(get_robot(str(dog12)))
    got = resolve(WalkConfig(robot=str(dog12), gait="trot", backend="mujoco")).load_feedback
    assert got == pytest.approx(1.5 / s ** 0.5, rel=1e-3) and got < 1.5
