"""Robot specs: the built-ins, the N-leg generator, TOML files and their error messages, the CLI."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from cpgait import kinematics as K
from cpgait.cli import main
from cpgait.errors import CpgaitError
from cpgait.legs import leg_names, leg_side
from cpgait.robots import (LegSpec, RobotSpec, example_robot_path, example_robots, get_robot, list_robots,
                           load_robot_toml, make_robot, robot_from_dict, robot_to_toml, save_robot_toml)

STROKE_M = 0.06
STEP_HEIGHT_M = 0.03


def spec_arrays(spec: RobotSpec) -> np.ndarray:
    """Every number of a spec, flattened (for round-trip comparisons)."""
    leg = spec.leg
    return np.concatenate([
        np.ravel(spec.mount_xyz_m), spec.mount_yaw_rad, leg.lower_rad, leg.upper_rad,
        [leg.coxa_m, leg.femur_m, leg.tibia_m, spec.body_length_m, spec.body_width_m, spec.body_thickness_m,
         spec.stance_height_m, spec.foot_reach_m, spec.body_mass_kg, spec.coxa_mass_kg, spec.femur_mass_kg,
         spec.tibia_mass_kg, spec.servo.stall_torque_nm, spec.servo.speed_rad_s, spec.servo.mass_kg]])


def assert_same_robot(a: RobotSpec, b: RobotSpec):
    assert (a.name, a.description, a.n_legs, a.leg.knee, a.servo.model) == \
           (b.name, b.description, b.n_legs, b.leg.knee, b.servo.model)
    assert np.allclose(spec_arrays(a), spec_arrays(b), rtol=1e-11, atol=1e-13)


ALL = ["quadruped", "hexapod", "octopod"]


@pytest.mark.parametrize("name", ALL)
def test_leg_order_sides_and_front_to_back(name):
    spec = get_robot(name)
    assert spec.leg_names == leg_names(spec.n_legs)
    xyz, yaw = spec.mounts()
    for i in range(spec.n_legs):
        assert leg_side(i) * xyz[i, 1] > 0                       # left legs at y > 0
        assert leg_side(i) * math.sin(yaw[i]) > 0                # and pointing outwards
    assert np.all(np.diff(xyz[0::2, 0]) < 0) and np.all(np.diff(xyz[1::2, 0]) < 0)
    # mirror symmetric about the x-z plane
    assert np.allclose(xyz[0::2] * [1, -1, 1], xyz[1::2])
    assert np.allclose(yaw[0::2], -yaw[1::2])


def test_builtins_follow_the_chapter():
    quad, hexa = get_robot("quadruped"), get_robot("hexapod")
    assert list_robots() == ("quadruped", "hexapod")
    for spec in (quad, hexa):
        assert (spec.leg.coxa_m, spec.leg.femur_m, spec.leg.tibia_m) == (0.033, 0.070, 0.113)
        assert spec.leg.knee == "up"
    assert (quad.n_legs, quad.body_length_m, quad.body_width_m) == (4, 0.240, 0.190)
    assert (hexa.n_legs, hexa.body_length_m, hexa.body_width_m) == (6, 0.335, 0.150)
    assert hexa.leg == quad.leg
    # legs at the corners, the hexapod's middle pair at the side centres
    for spec in (quad, hexa):
        xyz, _ = spec.mounts()
        corners = xyz[[0, 1, -2, -1]]
        assert np.allclose(np.abs(corners[:, :2]), [spec.body_length_m / 2, spec.body_width_m / 2])
    assert np.allclose(hexa.mounts()[0][2:4, :2], [[0.0, 0.075], [0.0, -0.075]])
    # a real kit's mass (the chapter's quadruped: about 1.5-2 kg), consistent with its parts
    assert 1.5 <= quad.total_mass_kg <= 2.0
    for spec in (quad, hexa):
        assert math.isclose(spec.total_mass_kg, spec.body_mass_kg + spec.n_legs * (
            spec.coxa_mass_kg + spec.femur_mass_kg + spec.tibia_mass_kg))
        assert spec.servo.mass_kg * spec.n_legs < spec.body_mass_kg   # the coxa servos are in the body


@pytest.mark.parametrize("name", ALL)
def test_neutral_stance_geometry(name):
    spec = get_robot(name)
    feet = spec.neutral_feet_body()
    assert feet.shape == (spec.n_legs, 3)
    assert np.allclose(feet[:, 2], -spec.stance_height_m)
    xyz, yaw = spec.mounts()
    out = feet[:, :2] - xyz[:, :2]
    assert np.allclose(np.hypot(out[:, 0], out[:, 1]), spec.foot_reach_m)
    assert np.allclose(np.arctan2(out[:, 1], out[:, 0]), yaw)
    # neutral joint angles reproduce the feet, and the mount transforms agree with the kinematics
    assert np.allclose(K.foot_body_from_q(spec, spec.neutral_q()), feet, atol=1e-12)
    t = spec.mount_transforms()
    hip = spec.neutral_feet_hip()
    assert np.allclose(np.einsum("nij,nj->ni", t[:, :3, :3], hip) + t[:, :3, 3], feet)
    # the body clears the ground by more than a step height
    assert spec.stance_height_m - spec.body_thickness_m / 2 > STEP_HEIGHT_M


@pytest.mark.parametrize("name", ALL)
def test_adjacent_feet_do_not_collide_during_a_stroke(name):
    """Ipsilateral neighbours, in antiphase over a 60 mm x 30 mm step (the worst case)."""
    spec = get_robot(name)
    feet = spec.neutral_feet_body()
    s = np.linspace(-STROKE_M / 2, STROKE_M / 2, 21)
    for i in range(spec.n_legs - 2):
        j = i + 2
        a = feet[i] + np.stack([s, 0 * s, 0 * s], axis=-1)
        b = feet[j] + np.stack([-s, 0 * s, 0 * s], axis=-1)
        gap = np.min(np.linalg.norm(a[:, None, :] - b[None, :, :], axis=-1))
        assert gap > 0.05, (spec.leg_names[i], spec.leg_names[j], gap)
        # and their neutral positions are apart by more than a stroke along x
        assert abs(feet[i, 0] - feet[j, 0]) > STROKE_M


def test_generator_for_eight_legs_from_a_minimal_toml(tmp_path):
    path = tmp_path / "eight.toml"
    path.write_text("n_legs = 8\n[body]\nlength_m = 0.5\nwidth_m = 0.16\n")
    spec = load_robot_toml(path)
    assert spec.n_legs == 8 and spec.name == "eight"
    assert spec.leg_names == leg_names(8)
    xyz, yaw = spec.mounts()
    assert np.all(xyz[0::2, 1] > 0) and np.all(xyz[1::2, 1] < 0)
    assert np.allclose(np.diff(xyz[0::2, 0]), -0.5 / 3)                # evenly spaced along the side
    assert np.allclose(np.abs(yaw[2:6]), math.pi / 2)                  # middle legs straight out
    K.check_reachable(spec, spec.neutral_feet_body())
    assert_same_robot(spec, make_robot(8, 0.5, 0.16, name="eight", description=spec.description))


@pytest.mark.parametrize("n", [4, 6, 8, 10])
def test_generator_any_even_leg_count(n):
    spec = make_robot(n, 0.12 * n, 0.15)
    assert spec.leg_names == leg_names(n)
    assert spec.total_mass_kg > spec.body_mass_kg


@pytest.mark.parametrize("name", ALL)
def test_toml_round_trip(name, tmp_path):
    spec = get_robot(name)
    text = robot_to_toml(spec)
    again = robot_from_dict(tomllib.loads(text), source="mem")
    assert_same_robot(spec, again)
    assert robot_to_toml(again) == text                             # printing is stable
    path = save_robot_toml(spec, tmp_path / f"{name}.toml")
    assert_same_robot(spec, load_robot_toml(path))


@pytest.mark.parametrize("name", ["quadruped", "hexapod"])
def test_shipped_examples_match_the_builtins(name):
    assert {"quadruped", "hexapod", "octopod"} <= set(example_robots())
    assert_same_robot(load_robot_toml(example_robot_path(name)), get_robot(name))


def test_get_robot_by_name_path_and_unknown(tmp_path):
    assert get_robot("quadruped") is get_robot("quadruped")
    path = save_robot_toml(get_robot("hexapod").replace(name="mine"), tmp_path / "mine.toml")
    assert get_robot(str(path)).name == "mine"
    with pytest.raises(CpgaitError, match=r"unknown robot 'spider'; known: quadruped, hexapod"):
        get_robot("spider")
    with pytest.raises(CpgaitError, match="does not exist"):
        get_robot(str(tmp_path / "nope.toml"))


GOOD = """
n_legs = 4
[body]
length_m = 0.24
width_m = 0.19
"""


@pytest.mark.parametrize("text, pattern", [
    ("[body]\nlength_m = 0.24\nwidth_m = 0.19\n", r"missing field n_legs"),
    ("n_legs = 4\n[body]\nwidth_m = 0.19\n", r"missing field \[body\] length_m"),
    (GOOD.replace("n_legs = 4", "n_legs = 5"), r"n_legs = 5: not even; an even number in \[4, 64\]"),
    (GOOD.replace("n_legs = 4", "n_legs = 2"), r"n_legs = 2: out of range"),
    (GOOD.replace("n_legs = 4", 'n_legs = "four"'), r"n_legs = 'four' is a str; an integer is required"),
    (GOOD.replace("length_m = 0.24", "length_m = -0.24"), r"\[body\] length_m = -0.24 is not allowed; a positive"),
    (GOOD + "[leg]\ntibia_m = 0\n", r"\[leg\] tibia_m = 0 is not allowed; a positive"),
    (GOOD + "[leg]\nfemur_m = \"long\"\n", r"\[leg\] femur_m = 'long' is a str; a number is required"),
    (GOOD + "[leg]\nlower_deg = [-90, 30, -170]\nupper_deg = [90, 10, -10]\n",
     r"\[leg\] lower_deg\[femur\] = 30 is not below upper_deg\[femur\] = 10"),
    (GOOD + "[leg]\nlower_deg = [-90, -90]\n", r"\[leg\] lower_deg = .* a list of 3 numbers"),
    (GOOD + "[leg]\nknee = \"sideways\"\n", r"\[leg\] knee = 'sideways' is not allowed"),
    (GOOD.replace("width_m", "widht_m"), r"unknown key \[body\] widht_m; known:"),
    (GOOD + "[stance]\nheight_m = 0.5\n", r"the neutral stance \(stance height / foot reach\).*leg LF.*outside the workspace by"),
    (GOOD + "[[mount]]\nleg = \"LF\"\nxyz_m = [0.1, 0.1, 0]\nyaw_deg = 45\n", r"1 \[\[mount\]\] tables for n_legs = 4"),
    ("n_legs = 4\n[body\n", r"not valid TOML"),
])
def test_malformed_toml_names_the_file_and_field(tmp_path, text, pattern):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(CpgaitError, match=pattern) as info:
        load_robot_toml(path)
    assert str(info.value).startswith(str(path))


def test_explicit_mounts_in_the_wrong_order_or_side_are_refused(tmp_path):
    spec = get_robot("quadruped")
    text = robot_to_toml(spec)
    swapped = text.replace('leg = "LF"', 'leg = "XX"')
    path = tmp_path / "order.toml"
    path.write_text(swapped)
    with pytest.raises(CpgaitError, match=r"is for leg 'XX'; legs go in the order LF, RF, LH, RH"):
        load_robot_toml(path)
    xyz = np.array(spec.mount_xyz_m)
    with pytest.raises(CpgaitError, match=r"leg LF has y = -0.095 m; a left leg needs y > 0"):
        spec.replace(mount_xyz_m=xyz * [1, -1, 1])
    with pytest.raises(CpgaitError, match=r"leg LH .* is in front of leg LF"):
        spec.replace(mount_xyz_m=xyz * [-1, 1, 1])


def test_spec_validation_messages():
    spec = get_robot("quadruped")
    with pytest.raises(CpgaitError, match=r"leg.femur_m = -0.07: out of range"):
        LegSpec(femur_m=-0.07)
    with pytest.raises(CpgaitError, match=r"leg femur limits: lower = 10 deg is not below upper = 10 deg"):
        LegSpec(lower_rad=(-1, math.radians(10), -2), upper_rad=(1, math.radians(10), -0.5))
    with pytest.raises(CpgaitError, match=r"mount_yaw_rad has shape \(3,\); \(4,\)"):
        spec.replace(mount_yaw_rad=(0.0, 0.0, 0.0))
    with pytest.raises(CpgaitError, match=r"legs = 5: not even"):
        spec.replace(n_legs=5)
    with pytest.raises(CpgaitError, match=r"body_mass_kg = 0: out of range"):
        spec.replace(body_mass_kg=0.0)
    with pytest.raises(CpgaitError, match=r"leaves the body on the ground"):
        spec.replace(body_thickness_m=0.2)


def test_cli_lists_shows_and_exports(capsys, tmp_path):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out.splitlines()
    for name in list_robots():
        line = next(l for l in out if l.startswith(name))
        assert get_robot(name).description in line
    assert main(["robots", "--show", "hexapod"]) == 0
    shown = capsys.readouterr().out
    for name in leg_names(6):
        assert f"\n  {name} " in shown
    assert main(["robots", "--toml", "quadruped"]) == 0
    path = tmp_path / "q.toml"
    path.write_text(capsys.readouterr().out)
    assert_same_robot(load_robot_toml(path), get_robot("quadruped"))
    assert main(["robots", "--show", "spider"]) == 2
    assert "unknown robot 'spider'" in capsys.readouterr().err
