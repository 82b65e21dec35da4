"""Robot descriptions in TOML: load (Python's ``tomllib``), validate with messages naming the file and
the field, and write back so that a saved robot loads to the same :class:`RobotSpec`.

File format (units in the key names; angles in degrees; every section but the top-level ``n_legs``
and ``[body] length_m, width_m`` is optional and defaults to the Lynxmotion kit of
:mod:`cpgait.robots.builtin`)::

    name = "octopod"                 # default: the file name without .toml
    description = "..."
    n_legs = 8                       # even, >= 4

    [body]
    length_m = 0.45
    width_m = 0.15
    thickness_m = 0.045
    mass_kg = 1.4                    # default: battery + electronics + coxa servos + plates

    [stance]
    height_m = 0.09                  # body origin above flat ground
    foot_reach_m = 0.12              # coxa axis -> foot, horizontally, along the mount direction

    [leg]                            # the same for every leg
    coxa_m = 0.033
    femur_m = 0.070
    tibia_m = 0.113
    lower_deg = [-90, -90, -170]     # coxa, femur, tibia
    upper_deg = [90, 90, -10]
    knee = "up"                      # or "down"
    coxa_mass_kg = 0.060
    femur_mass_kg = 0.060
    tibia_mass_kg = 0.025

    [servo]
    model = "HS-485HB"
    stall_torque_nm = 0.588
    speed_rad_s = 5.82
    mass_kg = 0.045

    [mounts]                         # either: spaced evenly along the long sides ...
    corner_splay_deg = 45
    z_m = 0.0

    [[mount]]                        # ... or: one table per leg, in cpgait.legs order
    leg = "LF"
    xyz_m = [0.12, 0.095, 0.0]
    yaw_deg = 45.0

A robot imported from a model file (``cpgait robots --import``, :mod:`cpgait.robots.imported`)
also has ``topology`` in ``[leg]`` ("yaw-pitch-pitch", the default, "roll-pitch-pitch" or "generic") and
a ``[model]`` table naming the file (relative to the TOML file's folder) and each leg's joints::

    [model]
    file = "dog.xml"
    base = "torso"
    foot_radius_m = 0.02
    leg_compliance_mm_n = 0.05       # measured standing in MuJoCo at import
    com_offset_m = [-0.01, 0.0]      # the centre of mass from the feet's centre, measured alike

    [gait_beta]                      # optional, any robot: its own default beta of a gait
    trot = 0.6                       # (an import measures the trot's: cpgait.experiments.gait_beta)

    [[model.leg]]                    # one per leg, in cpgait.legs order
    leg = "LF"
    joints = ["lf_abduct", "lf_hip", "lf_knee"]
    foot = "lf_foot"                 # a site, body or geom name
    # foot_xyz_m = [0, 0, -0.2]      # optional: the foot point in body `foot`'s frame [m]
    sign = [1, 1, 1]                 # q_cpgait = sign * q_model + offset
    offset_deg = [0.0, 0.0, 0.0]

A ``generic`` leg's table adds its chain in its hip frame at q = 0 (:class:`~cpgait.robots.spec.ModelLeg`)::

    axes = [0.34, 0.0, 0.94, 0.0, -1.0, 0.0, 0.0, -1.0, 0.0]   # coxa, femur, tibia unit axes
    links_m = [0.03, 0.0, 0.0, 0.06, 0.0, 0.0, 0.1, 0.0, 0.0]  # hip -> femur -> tibia joint -> foot
    seed_deg = [0.0, 10.0, -80.0]    # where its IK starts without previous angles
"""

from __future__ import annotations


import json
import math
from pathlib import Path

from ..io import read_toml, toml_value as _value
from ..errors import CpgaitError
from ..legs import JOINTS, check_leg_count, leg_names
from .builtin import (DEFAULT_CORNER_SPLAY_RAD, DEFAULT_FOOT_REACH_M, DEFAULT_LINK_MASSES_KG,
                      DEFAULT_STANCE_HEIGHT_M, DEFAULT_THICKNESS_M, LYNXMOTION_LEG, body_mass_model_kg)
from .spec import LegSpec, ModelLeg, ModelRef, RobotSpec, ServoSpec, evenly_spaced_mounts

_TOP_KEYS = {"name", "description", "n_legs", "body", "stance", "leg", "servo", "mounts", "mount", "model",
             "gait_beta"}
_MODEL_KEYS = {"file", "base", "foot_radius_m", "leg_compliance_mm_n", "leg_compliance_load_n",
               "leg_compliance_exponent", "com_offset_m", "leg"}
_MODEL_LEG_KEYS = {"leg", "joints", "foot", "foot_xyz_m", "sign", "offset_deg", "axes", "links_m", "seed_deg"}
_BODY_KEYS = {"length_m", "width_m", "thickness_m", "mass_kg"}
_STANCE_KEYS = {"height_m", "foot_reach_m"}
_LEG_KEYS = {"topology", "coxa_m", "femur_m", "tibia_m", "lower_deg", "upper_deg", "knee", "coxa_mass_kg",
             "femur_mass_kg", "tibia_mass_kg"}
_SERVO_KEYS = {"model", "stall_torque_nm", "speed_rad_s", "mass_kg"}
_MOUNTS_KEYS = {"corner_splay_deg", "z_m"}
_MOUNT_KEYS = {"leg", "xyz_m", "yaw_deg"}


class _Reader:
    """Typed access to one table of the file, errors naming ``source`` and ``[table] key``."""

    def __init__(self, source: str, table: str, data, allowed: set[str]):
        self.source, self.table = source, table
        if not isinstance(data, dict):
            self.fail(f"[{table}] is a {type(data).__name__}; a table is required")
        self.data = data
        unknown = sorted(set(data) - allowed)
        if unknown:
            self.fail(f"unknown key {self.label(unknown[0])}; known: {', '.join(sorted(allowed))}")

    def label(self, key: str) -> str:
        return f"[{self.table}] {key}" if self.table else key

    def fail(self, msg: str):
        raise CpgaitError(f"{self.source}: {msg}")

    def has(self, key: str) -> bool:
        return key in self.data

    def number(self, key: str, default=None, *, positive: bool = False) -> float:
        if key not in self.data:
            if default is None:
                self.fail(f"missing field {self.label(key)}; a number is required")
            return default
        v = self.data[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(f"{self.label(key)} = {v!r} is a {type(v).__name__}; a number is required")
        v = float(v)
        if not math.isfinite(v):
            self.fail(f"{self.label(key)} = {v!r} is not finite")
        if positive and v <= 0:
            self.fail(f"{self.label(key)} = {v:g} is not allowed; a positive number is required")
        return v

    def integer(self, key: str) -> int:
        if key not in self.data:
            self.fail(f"missing field {self.label(key)}; an integer is required")
        v = self.data[key]
        if isinstance(v, bool) or not isinstance(v, int):
            self.fail(f"{self.label(key)} = {v!r} is a {type(v).__name__}; an integer is required")
        return v

    def string(self, key: str, default=None) -> str:
        if key not in self.data:
            if default is None:
                self.fail(f"missing field {self.label(key)}; a string is required")
            return default
        v = self.data[key]
        if not isinstance(v, str):
            self.fail(f"{self.label(key)} = {v!r} is a {type(v).__name__}; a string is required")
        return v

    def numbers(self, key: str, n: int, default=None, what: str = "") -> tuple[float, ...]:
        if key not in self.data:
            if default is None:
                self.fail(f"missing field {self.label(key)}; a list of {n} numbers {what}is required")
            return default
        v = self.data[key]
        if (not isinstance(v, list) or len(v) != n
                or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in v)):
            self.fail(f"{self.label(key)} = {v!r} is not allowed; a list of {n} numbers {what}is required")
        if not all(math.isfinite(float(x)) for x in v):
            self.fail(f"{self.label(key)} = {v!r} is not finite")
        return tuple(float(x) for x in v)

    def table_of(self, key: str, allowed: set[str]) -> "_Reader":
        return _Reader(self.source, key, self.data.get(key, {}), allowed)


def _read_leg(top: _Reader) -> tuple[LegSpec, tuple[float, float, float]]:
    r = top.table_of("leg", _LEG_KEYS)
    d = LYNXMOTION_LEG
    generic = r.data.get("topology") == "generic"   # a generic chain's first two axes may meet: coxa_m 0
    lengths = {k: r.number(k, getattr(d, k), positive=not (generic and k == "coxa_m"))
               for k in ("coxa_m", "femur_m", "tibia_m")}
    what = "(coxa, femur, tibia) in degrees "
    lo = r.numbers("lower_deg", 3, tuple(math.degrees(v) for v in d.lower_rad), what)
    hi = r.numbers("upper_deg", 3, tuple(math.degrees(v) for v in d.upper_rad), what)
    for j, joint in enumerate(JOINTS):
        if not lo[j] < hi[j]:
            r.fail(f"[leg] lower_deg[{joint}] = {lo[j]:g} is not below upper_deg[{joint}] = {hi[j]:g}; "
                   f"lower < upper is required")
        for key, v in (("lower_deg", lo[j]), ("upper_deg", hi[j])):
            if not -180.0 <= v <= 180.0:
                r.fail(f"[leg] {key}[{joint}] = {v:g} is outside the allowed range [-180, 180]")
    knee = r.string("knee", d.knee)
    if knee not in ("up", "down"):
        r.fail(f"[leg] knee = {knee!r} is not allowed; 'up' or 'down' is required")
    topology = r.string("topology", d.topology)
    masses = tuple(r.number(k, m, positive=True)
                   for k, m in zip(("coxa_mass_kg", "femur_mass_kg", "tibia_mass_kg"), DEFAULT_LINK_MASSES_KG))
    leg = _wrap(top, lambda: LegSpec(**lengths, lower_rad=tuple(math.radians(v) for v in lo),
                                     upper_rad=tuple(math.radians(v) for v in hi), knee=knee,
                                     topology=topology))
    return leg, masses


def _read_mounts(top: _Reader, n: int, length: float, width: float):
    if top.has("mounts") and top.has("mount"):
        top.fail("give either [mounts] (even spacing) or [[mount]] tables (explicit), not both")
    if not top.has("mount"):
        r = top.table_of("mounts", _MOUNTS_KEYS)
        splay = r.number("corner_splay_deg", math.degrees(DEFAULT_CORNER_SPLAY_RAD))
        if not 0.0 <= splay <= 90.0:
            r.fail(f"[mounts] corner_splay_deg = {splay:g} is outside the allowed range [0, 90]")
        return evenly_spaced_mounts(n, length, width, corner_splay_rad=math.radians(splay),
                                    mount_z_m=r.number("z_m", 0.0))
    tables = top.data["mount"]
    if not isinstance(tables, list):
        top.fail("mount must be an array of tables ([[mount]]), one per leg")
    names = leg_names(n)
    if len(tables) != n:
        top.fail(f"{len(tables)} [[mount]] tables for n_legs = {n}; one per leg ({', '.join(names)}) is required")
    xyz, yaw = [], []
    for i, t in enumerate(tables):
        r = _Reader(top.source, f"mount {i + 1}", t, _MOUNT_KEYS)
        leg = r.string("leg", names[i])
        if leg != names[i]:
            r.fail(f"[[mount]] number {i + 1} is for leg {leg!r}; legs go in the order {', '.join(names)} "
                   f"(expected {names[i]!r})")
        xyz.append(r.numbers("xyz_m", 3, what="(x, y, z) in metres "))
        yaw.append(math.radians(r.number("yaw_deg")))
    return xyz, yaw


def _read_model(top: _Reader, n: int, base_dir: Path | None) -> ModelRef | None:
    if not top.has("model"):
        return None
    r = top.table_of("model", _MODEL_KEYS)
    file = Path(r.string("file"))
    if base_dir is not None and not file.is_absolute():
        file = base_dir / file
    tables = r.data.get("leg")
    names = leg_names(n)
    if not isinstance(tables, list) or len(tables) != n:
        r.fail(f"[model] needs one [[model.leg]] table per leg ({', '.join(names)})")
    legs = []
    for i, t in enumerate(tables):
        lr = _Reader(top.source, f"model.leg {i + 1}", t, _MODEL_LEG_KEYS)
        if lr.string("leg", names[i]) != names[i]:
            lr.fail(f"[[model.leg]] number {i + 1} is for leg {t.get('leg')!r}; legs go in the order "
                    f"{', '.join(names)}")
        joints = lr.data.get("joints")
        if not isinstance(joints, list) or len(joints) != 3 or not all(isinstance(j, str) for j in joints):
            lr.fail(f"[model.leg] joints = {joints!r}; a list of 3 joint names is required")
        sign = lr.numbers("sign", 3, (1.0, 1.0, 1.0), "(1 or -1) ")
        if any(v not in (-1.0, 1.0) for v in sign):
            lr.fail(f"[model.leg] sign = {list(sign)!r}; 1 or -1 per joint is required")
        offset = lr.numbers("offset_deg", 3, (0.0, 0.0, 0.0), "in degrees ")
        chain = {}
        if any(lr.has(k) for k in ("axes", "links_m", "seed_deg")):   # a generic leg's chain
            chain = {"axes": lr.numbers("axes", 9, None, "(coxa, femur, tibia unit axes) "),
                     "links_m": lr.numbers("links_m", 9, None, "(three link offsets, metres) "),
                     "seed_rad": tuple(math.radians(v) for v in lr.numbers("seed_deg", 3, None, "in degrees "))}
        if lr.has("foot_xyz_m"):   # the foot a point of body `foot` (an unnamed foot geom)
            chain["foot_xyz_m"] = lr.numbers("foot_xyz_m", 3, None, "(the foot in its body's frame, metres) ")
        legs.append(_wrap(lr, lambda: ModelLeg(tuple(joints), lr.string("foot"), tuple(int(v) for v in sign),
                                               tuple(math.radians(v) for v in offset), **chain)))
    return _wrap(top, lambda: ModelRef(str(file), r.string("base"), r.number("foot_radius_m", 0.0), tuple(legs),
                                       r.number("leg_compliance_mm_n", 0.0), r.number("leg_compliance_load_n", 1.0),
                                       r.number("leg_compliance_exponent", 1.0),
                                       r.numbers("com_offset_m", 2, (0.0, 0.0), "(x, y of the centre of mass, metres) ")))


def _wrap(top: _Reader, build):
    try:
        return build()
    except CpgaitError as exc:
        top.fail(str(exc))


def robot_from_dict(data: dict, source: str = "<robot>", default_name: str = "robot",
                    base_dir=None) -> RobotSpec:
    """Build a :class:`RobotSpec` from parsed TOML ``data`` (format in the module docstring);
    ``base_dir``: the folder a relative ``[model] file`` is in (the TOML file's)."""
    top = _Reader(source, "", data, _TOP_KEYS)
    n_legs = top.integer("n_legs")
    n = _wrap(top, lambda: check_leg_count(n_legs, "n_legs"))
    name = top.string("name", default_name)
    body = top.table_of("body", _BODY_KEYS)
    length = body.number("length_m", positive=True)
    width = body.number("width_m", positive=True)
    thickness = body.number("thickness_m", DEFAULT_THICKNESS_M, positive=True)
    stance = top.table_of("stance", _STANCE_KEYS)
    height = stance.number("height_m", DEFAULT_STANCE_HEIGHT_M, positive=True)
    reach = stance.number("foot_reach_m", DEFAULT_FOOT_REACH_M)   # > 0, or >= 0 for roll legs: RobotSpec checks
    leg, (m_coxa, m_femur, m_tibia) = _read_leg(top)
    s = top.table_of("servo", _SERVO_KEYS)
    d = ServoSpec()
    servo = _wrap(top, lambda: ServoSpec(model=s.string("model", d.model),
                                         stall_torque_nm=s.number("stall_torque_nm", d.stall_torque_nm, positive=True),
                                         speed_rad_s=s.number("speed_rad_s", d.speed_rad_s, positive=True),
                                         mass_kg=s.number("mass_kg", d.mass_kg, positive=True)))
    body_mass = body.number("mass_kg", body_mass_model_kg(n, length, width, servo.mass_kg), positive=True)
    xyz, yaw = _read_mounts(top, n, length, width)
    model = _read_model(top, n, None if base_dir is None else Path(base_dir))
    description = top.string("description", f"{n}-legged robot from {source}")
    gait_beta = top.data.get("gait_beta", {})
    if not isinstance(gait_beta, dict):
        top.fail(f"gait_beta = {gait_beta!r}: a table [gait_beta] of gait = beta is required")
    return _wrap(top, lambda: RobotSpec(
        name=name, description=description, n_legs=n, body_length_m=length, body_width_m=width,
        body_thickness_m=thickness, mount_xyz_m=xyz, mount_yaw_rad=yaw, leg=leg, stance_height_m=height,
        foot_reach_m=reach, body_mass_kg=body_mass, coxa_mass_kg=m_coxa, femur_mass_kg=m_femur,
        tibia_mass_kg=m_tibia, servo=servo, model=model, gait_beta=gait_beta))


def load_robot_toml(path) -> RobotSpec:
    """Load and validate a robot TOML file; errors name the file, the field and what was expected."""
    p = Path(path)
    data = read_toml(p, "robot file")
    return robot_from_dict(data, source=str(p), default_name=p.stem, base_dir=p.parent)


def _num(v: float) -> float:
    """Round to 12 significant digits so that degrees <-> radians round trips print identically."""
    return float(f"{v:.12g}")


def robot_to_dict(spec: RobotSpec) -> dict:
    """The TOML data of ``spec`` (explicit ``[[mount]]`` tables, angles in degrees)."""
    leg = spec.leg
    return {
        "name": spec.name,
        "description": spec.description,
        "n_legs": spec.n_legs,
        "body": {"length_m": _num(spec.body_length_m), "width_m": _num(spec.body_width_m),
                 "thickness_m": _num(spec.body_thickness_m), "mass_kg": _num(spec.body_mass_kg)},
        "stance": {"height_m": _num(spec.stance_height_m), "foot_reach_m": _num(spec.foot_reach_m)},
        "leg": {"coxa_m": _num(leg.coxa_m), "femur_m": _num(leg.femur_m), "tibia_m": _num(leg.tibia_m),
                "lower_deg": [_num(math.degrees(v)) for v in leg.lower_rad],
                "upper_deg": [_num(math.degrees(v)) for v in leg.upper_rad], "knee": leg.knee,
                **({"topology": leg.topology} if leg.topology != LegSpec.topology else {}),
                "coxa_mass_kg": _num(spec.coxa_mass_kg), "femur_mass_kg": _num(spec.femur_mass_kg),
                "tibia_mass_kg": _num(spec.tibia_mass_kg)},
        "servo": {"model": spec.servo.model, "stall_torque_nm": _num(spec.servo.stall_torque_nm),
                  "speed_rad_s": _num(spec.servo.speed_rad_s), "mass_kg": _num(spec.servo.mass_kg)},
        "mount": [{"leg": name, "xyz_m": [_num(v) for v in xyz], "yaw_deg": _num(math.degrees(yaw))}
                  for name, xyz, yaw in zip(spec.leg_names, spec.mount_xyz_m, spec.mount_yaw_rad)],
        **({"gait_beta": {g: _num(b) for g, b in spec.gait_beta}} if spec.gait_beta else {}),
        **({} if spec.model is None else {"model": _model_dict(spec)}),
    }


def _model_dict(spec: RobotSpec) -> dict:
    m = spec.model
    return {"file": m.file, "base": m.base, "foot_radius_m": _num(m.foot_radius_m),
            "leg_compliance_mm_n": _num(m.leg_compliance_mm_n), "leg_compliance_load_n": _num(m.leg_compliance_load_n),
            "leg_compliance_exponent": _num(m.leg_compliance_exponent),
            "com_offset_m": [_num(v) for v in m.com_offset_m],
            "leg": [{"leg": name, "joints": list(ml.joints), "foot": ml.foot,
                     **({} if ml.foot_xyz_m is None else {"foot_xyz_m": [_num(v) for v in ml.foot_xyz_m]}),
                     "sign": list(ml.sign),
                     "offset_deg": [_num(math.degrees(v)) for v in ml.offset_rad], **_chain_dict(ml)}
                    for name, ml in zip(spec.leg_names, m.legs)]}


def _chain_dict(ml) -> dict:
    """A generic leg's chain keys of its ``[[model.leg]]`` table (none for the closed-form legs)."""
    if ml.axes is None:
        return {}
    return {"axes": [_num(v) for v in ml.axes], "links_m": [_num(v) for v in ml.links_m],
            "seed_deg": [_num(math.degrees(v)) for v in ml.seed_rad]}


def robot_to_toml(spec: RobotSpec) -> str:
    """TOML text of ``spec``; :func:`load_robot_toml` of it gives ``spec`` back (to ~1e-12)."""
    return robot_data_to_toml(robot_to_dict(spec))


def _tables(lines: list, name: str, table: dict) -> None:
    """``[name]`` with ``table``'s plain keys, then its arrays of tables as ``[[name.key]]``."""
    lines.append("")
    lines.append(f"[{name}]")
    lines.extend(f"{k} = {_value(x)}" for k, x in table.items() if not _is_tables(x))
    for k, x in table.items():
        if _is_tables(x):
            for entry in x:
                lines.append("")
                lines.append(f"[[{name}.{k}]]")
                lines.extend(f"{kk} = {_value(v)}" for kk, v in entry.items())


def _is_tables(v) -> bool:
    return isinstance(v, list) and bool(v) and isinstance(v[0], dict)


def robot_data_to_toml(data: dict) -> str:
    """TOML text of robot data in the layout of :func:`robot_to_dict` (numbers written exactly)."""
    lines = ["# cpgait robot description: units in the key names, angles in degrees.",
             "# Frames: body x forward, y left, z up, origin at the body centre (see cpgait.kinematics)."]
    for key, v in data.items():
        if not isinstance(v, dict) and not _is_tables(v):
            lines.append(f"{key} = {_value(v)}")
    for key, v in data.items():
        if isinstance(v, dict) and key != "model":
            _tables(lines, key, v)
    for entry in data.get("mount", ()):
        lines.append("")
        lines.append("[[mount]]")
        lines.extend(f"{k} = {_value(x)}" for k, x in entry.items())
    if "model" in data:
        _tables(lines, "model", data["model"])
    return "\n".join(lines) + "\n"


def save_robot_toml(spec: RobotSpec, path) -> Path:
    """Write :func:`robot_to_toml` of ``spec`` to ``path``; returns the path."""
    p = Path(path)
    try:
        p.write_text(robot_to_toml(spec), encoding="utf-8")
    except OSError as exc:
        raise CpgaitError(f"robot file {str(p)!r} cannot be written: {exc.strerror}") from None
    return p
