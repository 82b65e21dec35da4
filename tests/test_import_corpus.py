"""Published robot models import without edits (issue 24): the corpus of ``tests/models/corpus``
(MuJoCo Menagerie MJCF, unitree_ros and PhantomX URDF, unchanged, without their meshes), the URDF
root conventions, feet without names, absent and ``package://`` meshes, the knee from the joint
limits, a stance solved without a keyframe, refusals that say which flags to pass (with values that
work), the gait defaults by dynamic similarity, the compliance law, the import report and the
round trip through cpgait's URDF.
"""

from __future__ import annotations

import json
import math
import struct
from pathlib import Path

import numpy as np
import pytest

from cpgait import kinematics
from cpgait.cli import main
from cpgait.robots import get_robot, load_robot_toml

import cpgait.backends.mujoco  # noqa: E402,F401  (picks the offscreen GL before mujoco loads)
mujoco = pytest.importorskip("mujoco")

MODELS = Path(__file__).resolve().parent / "models"
CORPUS = MODELS / "corpus"
#: The corpus models that import (their collision geometry is primitives) ...
IMPORTS = {"menagerie_a1": "menagerie_a1/a1.xml", "menagerie_go2": "menagerie_go2/go2.xml",
           "menagerie_anymal_b": "menagerie_anymal_b/anymal_b.xml", "unitree_a1_urdf": "unitree_a1_urdf/a1.urdf",
           "unitree_aliengo_urdf": "unitree_aliengo_urdf/aliengo.urdf",
           "unitree_laikago_urdf": "unitree_laikago_urdf/laikago.urdf"}
#: ... and those refused: every collision geom a mesh that is not stored (name -> (file, the mesh named)).
REFUSED = {"menagerie_barkour_vb": ("menagerie_barkour_vb/barkour_vb.xml", "assets/"),
           "phantomx_urdf": ("phantomx_urdf/phantomx.urdf", "package://phantomx_description/meshes/")}


def _import(model, out, *flags) -> int:
    return main(["robots", "--import", str(model), "--out", str(out), "--no-check-walk", *flags])


# ---- the corpus ------------------------------------------------------------------------------------

#: The project's own test models, for the properties every import must have.
OWN = {"own_dog12": "../dog12.xml", "own_bug6": "../bug6.urdf", "own_tilt6": "../tilt6.xml"}


@pytest.mark.parametrize("name", sorted(IMPORTS) + sorted(OWN))
def test_every_model_imports_with_no_options_into_a_robot_the_walk_takes(name, tmp_path, capsys):
    """Imported with no options, the robot file is one the walk accepts on every backend it can run
    (the property: an import never writes a robot file that ``cpgait walk`` refuses), its feet are
    the feet (the lowest points of the legs at the neutral stance) and the stance is in the limits."""
    from cpgait.pipeline.build import build
    from cpgait.pipeline.config import WalkConfig, resolve
    out = tmp_path / f"{name}.toml"
    assert _import(CORPUS / {**IMPORTS, **OWN}[name], out) == 0
    robot = load_robot_toml(out)
    assert robot.n_legs in (4, 6) and robot.total_mass_kg > 1.0
    for backend in ("kinematic", "mujoco"):
        built = build(resolve(WalkConfig(robot=str(out), backend=backend, duration_s=1.0)))
        assert built.robot.name == name
    q = robot.neutral_q()
    assert kinematics.joint_margin_rad(robot.leg, q).min() > 0.0
    feet = robot.neutral_feet_body()
    assert np.allclose(feet[:, 2], -robot.stance_height_m)
    if name in IMPORTS:   # go2 names its foot geoms; the other published models do not
        assert ("foot_xyz_m" in out.read_text()) == (name != "menagerie_go2")


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_a_model_whose_collision_meshes_are_absent_is_refused_naming_the_file(name, tmp_path, capsys):
    file, mesh = REFUSED[name]
    out = tmp_path / "r.toml"
    assert _import(CORPUS / file, out) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "collision mesh" in err and mesh in err and "is absent" in err, err
    assert not out.exists()


def test_absent_visual_meshes_and_textures_are_dropped_with_one_note_each(tmp_path, capsys):
    assert _import(CORPUS / IMPORTS["menagerie_a1"], tmp_path / "a1.toml") == 0
    notes = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("note: ")]
    assert len(notes) == 2
    assert "5 visual mesh(es) absent, not drawn (calf.obj, hip.obj, thigh.obj, ...)" in notes[0]
    assert "1 texture(s) absent, drawn plain (trunk_A1.png)" in notes[1]


def test_unitree_urdfs_base_link_fixed_to_trunk_is_the_base_and_the_knees_follow_the_limits(tmp_path):
    """The ROS layout (an empty ``base`` link fixed to ``trunk``): the base is the root link, the
    legs hang from the trunk; no keyframe: the stance is solved inside the joint limits (the knee's
    [-154.5, -52.5] deg)."""
    out = tmp_path / "a1.toml"
    assert _import(CORPUS / IMPORTS["unitree_a1_urdf"], out) == 0
    robot = load_robot_toml(out)
    assert robot.model.base == "base" and "solved inside the joint limits" in robot.description
    assert [leg.joints[0] for leg in robot.model.legs] == ["FL_hip_joint", "FR_hip_joint", "RL_hip_joint",
                                                            "RR_hip_joint"]
    assert [leg.foot for leg in robot.model.legs] == ["FL_foot", "FR_foot", "RL_foot", "RR_foot"]
    assert kinematics.joint_margin_rad(robot.leg, robot.neutral_q()).min() >= math.radians(10.0) - 1e-9


# ---- URDF roots, meshes, knees, stances (made from the project's own test robots) ---------------------

def _bug6(tmp_path, name, replace=None) -> Path:
    text = (MODELS / "bug6.urdf").read_text()
    for a, b in (replace or {}).items():
        assert a in text
        text = text.replace(a, b, 1)
    path = tmp_path / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


BASE_LINK = '<link name="base_link">'
TRUNK_BOX = '<collision><geometry><box size="0.32 0.12 0.04"/></geometry></collision>'


@pytest.mark.parametrize("root", [
    '<link name="base"/>\n<joint name="floating_base" type="fixed"><parent link="base"/><child link="base_link"/></joint>\n',
    '<link name="world"/>\n<joint name="to_world" type="fixed"><parent link="world"/><child link="base_link"/>'
    '<origin xyz="0 0 0.3"/></joint>\n',
])
def test_urdf_root_conventions_give_the_same_robot(root, tmp_path):
    """A ``base`` link fixed to the real trunk, or a fixed joint to ``world``: the same legs, mounts
    and stance as the plain file (``--base`` of the nested trunk names its top body too)."""
    assert _import(MODELS / "bug6.urdf", tmp_path / "plain.toml") == 0
    plain = load_robot_toml(tmp_path / "plain.toml")
    model = _bug6(tmp_path, "rooted.urdf", {BASE_LINK: root + BASE_LINK})
    assert _import(model, tmp_path / "rooted.toml") == 0
    rooted = load_robot_toml(tmp_path / "rooted.toml")
    np.testing.assert_allclose(rooted.mount_xyz_m, plain.mount_xyz_m, atol=1e-9)
    assert rooted.neutral_q() == pytest.approx(plain.neutral_q(), abs=1e-9)
    assert rooted.total_mass_kg == pytest.approx(plain.total_mass_kg)
    if "base" in root.split('"')[1]:
        assert _import(model, tmp_path / "named.toml", "--base", "base_link") == 0
        assert load_robot_toml(tmp_path / "named.toml").model.base == "base"


def _box_stl(path: Path, half=(0.16, 0.06, 0.02)) -> None:
    """A binary STL box of half sizes ``half`` [m]."""
    v = np.array([[x, y, z] for x in (-half[0], half[0]) for y in (-half[1], half[1]) for z in (-half[2], half[2])])
    faces = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1), (2, 3, 7), (2, 7, 6), (0, 2, 6),
             (0, 6, 4), (1, 5, 7), (1, 7, 3)]
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as f:
        f.write(b"\0" * 80 + struct.pack("<I", len(faces)))
        for a, b, c in faces:
            f.write(struct.pack("<12fH", 0, 0, 0, *v[a], *v[b], *v[c], 0))


def test_package_collision_mesh_found_in_its_ros_package_else_refused(tmp_path, capsys):
    mesh = '<collision><geometry><mesh filename="package://bug6_description/meshes/trunk.stl"/></geometry></collision>'
    ws = tmp_path / "ws" / "src" / "bug6_description"
    model = _bug6(ws / "urdf", "bug6.urdf", {TRUNK_BOX: mesh})
    out = tmp_path / "r.toml"
    assert _import(model, out) == 2   # the package's mesh is not there yet
    err = capsys.readouterr().err
    assert "collision mesh 'package://bug6_description/meshes/trunk.stl' (a geom of body 'base_link') is absent" in err
    assert not out.exists()
    _box_stl(ws / "meshes" / "trunk.stl")
    assert _import(model, out) == 0
    assert load_robot_toml(out).n_legs == 6


def test_a_visual_mesh_of_a_urdf_is_noted_not_refused(tmp_path, capsys):
    vis = '<visual><geometry><mesh filename="package://bug6_description/meshes/trunk.dae"/></geometry></visual>'
    model = _bug6(tmp_path, "vis.urdf", {TRUNK_BOX: vis + TRUNK_BOX})
    assert _import(model, tmp_path / "r.toml") == 0
    out = capsys.readouterr().out
    assert "note: " in out and "1 visual mesh(es) not drawn (package://bug6_description/meshes/trunk.dae)" in out


def _dog_without_keyframe(tmp_path) -> Path:
    text = (MODELS / "dog12.xml").read_text()
    start, end = text.index("<keyframe>"), text.index("</keyframe>") + len("</keyframe>")
    path = tmp_path / "dogk.xml"
    path.write_text(text[:start] + text[end:])
    return path


def test_the_knee_follows_the_tibia_limits_and_a_knee_they_exclude_is_refused(tmp_path, capsys):
    """dog12 without its keyframe: the tibia limits allow one knee branch only, which the import
    writes (and the walk takes); ``--knee`` of the other branch is refused in one line naming the
    one that works."""
    from cpgait.pipeline.build import build
    from cpgait.pipeline.config import WalkConfig, resolve
    model = _dog_without_keyframe(tmp_path)
    out = tmp_path / "dog.toml"
    assert _import(model, out) == 0
    robot = load_robot_toml(out)
    lo, hi = robot.leg.lower_rad[2], robot.leg.upper_rad[2]
    assert (hi <= 0 and robot.leg.knee == "up") or (lo >= 0 and robot.leg.knee == "down")
    build(resolve(WalkConfig(robot=str(out), backend="mujoco", duration_s=1.0)))
    other = "down" if robot.leg.knee == "up" else "up"
    capsys.readouterr()
    assert _import(model, tmp_path / "bad.toml", "--knee", other) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"allow only knee {robot.leg.knee}" in err and f"pass --knee {robot.leg.knee}" in err
    assert not (tmp_path / "bad.toml").exists()


def test_a_stance_out_of_reach_is_refused_with_flags_that_work(tmp_path, capsys):
    model = CORPUS / IMPORTS["unitree_a1_urdf"]
    assert _import(model, tmp_path / "a.toml", "--stance-height-mm", "420", "--foot-reach-mm", "80") == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "outside the workspace" in err and "this stance stands: " in err, err
    flags = err.split("this stance stands: ")[1].split()
    assert flags[0] == "--stance-height-mm" and flags[2] == "--foot-reach-mm"
    assert not (tmp_path / "a.toml").exists()
    assert _import(model, tmp_path / "b.toml", *flags) == 0


# ---- the gait defaults and the compliance law ---------------------------------------------------------

def test_gait_defaults_scale_by_froude_number_and_the_builtins_keep_theirs(tmp_path):
    from cpgait.pipeline.config import WalkConfig, resolve
    from cpgait.robots.similarity import gait_defaults
    for name in ("quadruped", "hexapod"):
        assert gait_defaults(get_robot(name)) == {"stroke_mm": 60.0, "step_height_mm": 30.0, "frequency_hz": 0.5}
    big = get_robot("quadruped").replace(leg=get_robot("quadruped").leg.__class__(
        coxa_m=0.066, femur_m=0.140, tibia_m=0.226, lower_rad=get_robot("quadruped").leg.lower_rad,
        upper_rad=get_robot("quadruped").leg.upper_rad), stance_height_m=0.18, foot_reach_m=0.24)
    g = gait_defaults(big)                       # twice the leg: lengths x 2, times x sqrt 2
    assert g == {"stroke_mm": 120.0, "step_height_mm": 60.0, "frequency_hz": pytest.approx(0.5 / math.sqrt(2.0), rel=1e-3)}
    speed_ratio = (g["stroke_mm"] * g["frequency_hz"]) / (60.0 * 0.5)
    assert speed_ratio == pytest.approx(math.sqrt(2.0), rel=2e-3)   # equal Froude number v^2 / (g L)
    cfg = resolve(WalkConfig())
    assert (cfg.stroke_mm, cfg.step_height_mm, cfg.frequency_hz) == (60.0, 30.0, 0.5)
    cfg = resolve(WalkConfig(stroke_mm=80.0))
    assert (cfg.stroke_mm, cfg.step_height_mm) == (80.0, 30.0)
    toml = tmp_path / "big.toml"
    from cpgait.robots import robot_to_toml
    toml.write_text(robot_to_toml(big))
    cfg = resolve(WalkConfig(robot=str(toml)))   # the stability loop's lengths, times and rates scale alike
    assert (cfg.df_limit_mm, cfg.force_limit_mm) == (60.0, 30.0)
    assert cfg.cop_filter_s == pytest.approx(0.2 * math.sqrt(2.0), rel=1e-3)
    assert cfg.pi_ki == pytest.approx(0.05 / math.sqrt(2.0), rel=1e-3)
    assert cfg.df_rate_mm_s == pytest.approx(80.0 * math.sqrt(2.0), rel=1e-3)


def test_the_compliance_law_is_linear_for_the_builtins_and_a_power_law_for_a_soft_contact():
    from cpgait.spatial.compliance import lower_feet_into
    feet = np.array([[0.1, 0.1, -0.1], [0.1, -0.1, -0.1], [-0.1, 0.1, -0.1], [-0.1, -0.1, -0.1]])
    ref = np.array([10.0, 10.0, 10.0, 10.0])
    loads, low = np.zeros(4), np.zeros((4, 3))
    lower_feet_into(feet, ref, 40.0, 0.4e-3, 1.0, 1.0, loads, low)
    np.testing.assert_array_equal(low[:, 2], feet[:, 2] - 0.4e-3 * loads)   # c F exactly
    lower_feet_into(feet, ref, 40.0, 0.4e-3, 20.0, 0.25, loads, low)
    np.testing.assert_allclose(low[:, 2], feet[:, 2] - 0.4e-3 * 20.0 * (loads / 20.0) ** 0.25, rtol=1e-12)
    assert loads == pytest.approx([10.0] * 4)


# ---- the report, and the physics (slow) -----------------------------------------------------------------

def test_the_import_report_lists_what_was_found_and_check_reruns_it(tmp_path, capsys):
    out = tmp_path / "a1.toml"
    assert _import(CORPUS / IMPORTS["unitree_a1_urdf"], out) == 0
    text = capsys.readouterr().out
    report = (tmp_path / "a1.report.md").read_text()
    for section in ("## Legs: 4 generic legs", "## Masses", "## Neutral stance", "## Gait defaults and leg compliance"):
        assert section in text and section in report
    assert "| LF | tibia | FL_calf_joint | (+0.000, +1.000, +0.000) | -154.5 .. -52.5 | none | 33.5 |" in report
    assert "## Check walk" not in report   # --no-check-walk
    assert main(["robots", "--check", "quadruped"]) == 2
    assert "was not imported from a model file" in capsys.readouterr().err


@pytest.mark.physics
def test_menagerie_a1_crawls_as_commanded_and_its_report_says_so(tmp_path, capsys):
    """MuJoCo Menagerie's A1 (unnamed foot spheres, a soft contact, its home keyframe), imported with
    no options: the report's check walk passes every DESIGN.md 5a check, and so does a 20 s crawl."""
    out = tmp_path / "a1.toml"
    assert main(["robots", "--import", str(CORPUS / IMPORTS["menagerie_a1"]), "--out", str(out)]) == 0
    report = (tmp_path / "a1.report.md").read_text()
    assert "## Check walk" in report and "all checks pass" in report, report
    robot = load_robot_toml(out)
    assert robot.model.leg_compliance_exponent < 0.5   # the model's soft foot contact (solimp)
    walk = tmp_path / "walk"
    assert main(["walk", "--robot", str(out), "--backend", "mujoco", "--gait", "wave", "--beta", "0.8",
                 "--duration", "20", "--out", str(walk), "--quiet"]) == 0
    m = json.loads((walk / "metrics.json").read_text())
    assert not m["fell"] and m["swing_contact_fraction"] <= 0.02
    assert m["stance_unloaded_fraction"] <= m["statics_unloaded_fraction"] + 0.05
    assert abs(m["body_height_error_mm"]) <= 5.0
    assert m["speed_mps"] == pytest.approx(m["expected_speed_mps"], rel=0.10)


@pytest.mark.physics
def test_exported_to_urdf_and_imported_again_it_walks_with_the_same_metrics(tmp_path):
    """A corpus robot imported, written as URDF (``cpgait model --format urdf``: the model's own
    tree) and imported again at the same stance walks the crawl with the same DESIGN.md 5a figures:
    the model's masses, inertias, limits and feet survive; its soft contact (MuJoCo's ``solimp``,
    which URDF cannot carry) does not, so the leg compliance is measured again."""
    first = tmp_path / "a1.toml"
    assert _import(CORPUS / IMPORTS["unitree_a1_urdf"], first) == 0
    robot = load_robot_toml(first)
    urdf = tmp_path / "a1_export.urdf"
    assert main(["model", "--robot", str(first), "--format", "urdf", "--out", str(urdf)]) == 0
    again = tmp_path / "again.toml"
    assert _import(urdf, again, "--stance-height-mm", f"{1e3 * robot.stance_height_m:.6f}", "--foot-reach-mm",
                   f"{1e3 * robot.foot_reach_m:.6f}") == 0
    metrics = []
    for toml in (first, again):
        out = tmp_path / f"walk_{toml.stem}"
        assert main(["walk", "--robot", str(toml), "--backend", "mujoco", "--gait", "wave", "--beta", "0.8",
                     "--duration", "9", "--out", str(out), "--quiet"]) == 0
        metrics.append(json.loads((out / "metrics.json").read_text()))
    a, b = metrics
    assert a["mass_kg"] == pytest.approx(b["mass_kg"], rel=1e-9)
    assert not a["fell"] and not b["fell"]
    assert b["speed_mps"] == pytest.approx(a["speed_mps"], rel=0.03)
    assert abs(b["swing_contact_fraction"] - a["swing_contact_fraction"]) <= 0.01
    assert abs(b["body_height_error_mm"] - a["body_height_error_mm"]) <= 1.0
