"""Servo calibration: which channel drives each joint, and how an angle becomes a pulse width.

Angle convention (the one the kinematics uses): radians, angle 0 = the leg stretched out
horizontally. A joint's calibration maps its angle ``q`` [rad] to a pulse width [us]:

    pulse_us = neutral_us + direction * us_per_rad * (q - neutral_rad)

``neutral_rad`` is the joint angle at which the servo sits at ``neutral_us`` (usually the
stance-like pose the servo horn was mounted in, not 0), ``direction`` is +1 or -1 (mirrored
servos on the right side turn the other way), ``us_per_rad`` the servo's gain (a standard hobby
servo: about 2000 us per pi rad = 636.6). ``min_us`` / ``max_us`` are the pulse limits no command
may cross.

A calibration file is TOML (see ``data/calibration/quadruped.toml``, commented)::

    robot = "quadruped"               # or "hexapod"; n_legs = N for another robot
    [safety]
    max_speed_rad_s = 3.0             # no joint is ever commanded faster
    startup_speed_rad_s = 0.5         # the start-up ramp from the queried pose to stance
    watchdog_s = 0.5                  # no command for this long -> safe pose
    safe_mode = "stance"              # what stopping does: "stance" (hold stance) or "off" (P0)
    [joints.LF]
    coxa = { channel = 0, neutral_us = 1500, neutral_rad = 0.0, direction = 1,
             us_per_rad = 636.6, min_us = 1100, max_us = 1900 }

Everything is validated when loaded: a missing or unknown joint, two joints on one channel,
``min_us >= max_us`` or a neutral outside ``[min_us, max_us]`` is a one-line
:class:`~cpgait.errors.CpgaitError`.
"""

from __future__ import annotations


import math
import os
import tomllib
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path

import numpy as np

from ...io import read_toml
from .protocol import PULSE_MAX_US, PULSE_MIN_US, check_channel
from ...errors import CpgaitError, check_choice, check_positive, check_range, show_value
from ...legs import JOINTS, check_leg_count, leg_names

SAFE_MODES = ("stance", "off")
"""What a stop does: hold the stance pose, or turn every servo off (``P0``)."""

ROBOT_LEGS = {"quadruped": 4, "hexapod": 6}
"""Leg count of the robots cpgait ships (used when ``cpgait.robots`` cannot tell)."""

JOINT_KEYS = ("channel", "neutral_us", "neutral_rad", "direction", "us_per_rad", "min_us", "max_us")


def robot_leg_count(robot: str) -> int:
    """Number of legs of the robot called ``robot`` (``quadruped`` 4, ``hexapod`` 6)."""
    try:  # the robot registry, when it exists, is the authority
        from ...robots import get_robot  # type: ignore[attr-defined]

        spec = get_robot(robot)
        n = getattr(spec, "n_legs", None)
        if n is not None:
            return check_leg_count(n)
    except (ImportError, AttributeError, CpgaitError, KeyError):
        pass
    check_choice("robot", robot, ROBOT_LEGS)
    return ROBOT_LEGS[robot]


@dataclass(frozen=True)
class JointCalibration:
    """One joint's servo: channel and the affine angle -> pulse map (module docstring)."""

    leg: str
    joint: str
    channel: int
    neutral_us: int
    neutral_rad: float
    direction: int
    us_per_rad: float
    min_us: int
    max_us: int

    def __post_init__(self):
        name = f"joints.{self.leg}.{self.joint}"
        try:
            check_channel(self.channel)
        except CpgaitError as exc:
            raise CpgaitError(f"{name}.{exc}") from None
        for key in ("neutral_us", "min_us", "max_us"):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
                raise CpgaitError(f"{name}.{key} = {v!r} is not an integer pulse width [us]")
            check_range(f"{name}.{key}", v, PULSE_MIN_US, PULSE_MAX_US)
        if self.min_us >= self.max_us:
            raise CpgaitError(f"{name}: min_us = {self.min_us} >= max_us = {self.max_us}; min_us < max_us is required")
        if not self.min_us <= self.neutral_us <= self.max_us:
            raise CpgaitError(f"{name}.neutral_us = {self.neutral_us} is outside its range "
                              f"[min_us, max_us] = [{self.min_us}, {self.max_us}]")
        if isinstance(self.direction, bool) or self.direction not in (1, -1):
            raise CpgaitError(f"{name}.direction = {self.direction!r} is not allowed; +1 or -1 is required")
        check_range(f"{name}.neutral_rad", self.neutral_rad, -math.pi, math.pi)
        check_positive(f"{name}.us_per_rad", self.us_per_rad)
        for key in ("channel", "neutral_us", "direction", "min_us", "max_us"):
            object.__setattr__(self, key, int(getattr(self, key)))
        for key in ("neutral_rad", "us_per_rad"):
            object.__setattr__(self, key, float(getattr(self, key)))

    def pulse_us(self, angle_rad):
        """Pulse width [us, float, not clamped] for ``angle_rad`` (scalar or array)."""
        return self.neutral_us + self.direction * self.us_per_rad * (np.asarray(angle_rad) - self.neutral_rad)

    def angle_rad(self, pulse_us):
        """Joint angle [rad] at ``pulse_us`` (the inverse of :meth:`pulse_us`)."""
        return self.neutral_rad + (np.asarray(pulse_us) - self.neutral_us) / (self.direction * self.us_per_rad)


@dataclass(frozen=True)
class SafetyConfig:
    """The ``[safety]`` section: speed limits [rad/s], watchdog [s], what a stop does."""

    max_speed_rad_s: float = 3.0
    startup_speed_rad_s: float = 0.5
    watchdog_s: float = 0.5
    safe_mode: str = "stance"

    def __post_init__(self):
        check_range("safety.max_speed_rad_s", self.max_speed_rad_s, 0.0, 20.0, lo_open=True)
        check_range("safety.startup_speed_rad_s", self.startup_speed_rad_s, 0.0, self.max_speed_rad_s, lo_open=True)
        check_range("safety.watchdog_s", self.watchdog_s, 0.0, 10.0, lo_open=True)
        check_choice("safety.safe_mode", self.safe_mode, SAFE_MODES)


@dataclass(frozen=True)
class Calibration:
    """Every joint of a robot, flattened in leg order x :data:`~cpgait.legs.JOINTS` order.

    Array views (:attr:`channels`, :attr:`min_us`, ...) have shape ``(n_legs, 3)``.
    """

    robot: str
    n_legs: int
    joints: tuple
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    source: str = "<memory>"

    def __post_init__(self):
        check_leg_count(self.n_legs)
        expected = [(leg, j) for leg in leg_names(self.n_legs) for j in JOINTS]
        got = [(jc.leg, jc.joint) for jc in self.joints]
        if got != expected:
            missing = [f"{leg}.{j}" for leg, j in expected if (leg, j) not in got]
            if missing:
                raise CpgaitError(f"calibration {self.source}: joint {missing[0]} is missing "
                                  f"(a {self.n_legs}-legged robot needs {', '.join(leg_names(self.n_legs))} "
                                  f"x {', '.join(JOINTS)})")
            raise CpgaitError(f"calibration {self.source}: joints must be given in leg order x joint order")
        seen: dict[int, str] = {}
        for jc in self.joints:
            name = f"{jc.leg}.{jc.joint}"
            if jc.channel in seen:
                raise CpgaitError(f"calibration {self.source}: joints {seen[jc.channel]} and {name} "
                                  f"both use channel {jc.channel}; every joint needs its own channel")
            seen[jc.channel] = name

    def _array(self, key: str, dtype) -> np.ndarray:
        return np.array([getattr(jc, key) for jc in self.joints], dtype=dtype).reshape(self.n_legs, 3)

    @property
    def channels(self) -> np.ndarray:
        """Channel of every joint, ``(n_legs, 3)`` int."""
        return self._array("channel", int)

    @property
    def min_us(self) -> np.ndarray:
        """Lowest allowed pulse of every joint, ``(n_legs, 3)`` int [us]."""
        return self._array("min_us", int)

    @property
    def max_us(self) -> np.ndarray:
        """Highest allowed pulse of every joint, ``(n_legs, 3)`` int [us]."""
        return self._array("max_us", int)

    @property
    def neutral_us(self) -> np.ndarray:
        """Neutral pulse of every joint, ``(n_legs, 3)`` int [us]."""
        return self._array("neutral_us", int)

    @property
    def us_per_rad(self) -> np.ndarray:
        """Servo gain of every joint, ``(n_legs, 3)`` float [us/rad]."""
        return self._array("us_per_rad", float)

    @property
    def neutral_rad(self) -> np.ndarray:
        """Neutral angle of every joint, ``(n_legs, 3)`` float [rad]."""
        return self._array("neutral_rad", float)

    def joint(self, leg: str, joint: str) -> JointCalibration:
        """The calibration of one joint, by names."""
        for jc in self.joints:
            if jc.leg == leg and jc.joint == joint:
                return jc
        raise CpgaitError(f"calibration {self.source} has no joint {leg}.{joint}")

    def joint_name(self, i_leg: int, i_joint: int) -> str:
        """``"LF.femur"`` style name of joint ``(i_leg, i_joint)``."""
        return f"{leg_names(self.n_legs)[i_leg]}.{JOINTS[i_joint]}"

    def to_pulses(self, q_rad: np.ndarray) -> np.ndarray:
        """Pulse widths [us, float, neither rounded nor clamped] for angles ``q_rad`` ``(..., n_legs, 3)``."""
        direction = self._array("direction", float)
        return self.neutral_us + direction * self.us_per_rad * (np.asarray(q_rad, dtype=float) - self.neutral_rad)

    def to_angles(self, pulses_us: np.ndarray) -> np.ndarray:
        """Joint angles [rad] ``(..., n_legs, 3)`` for pulse widths ``pulses_us`` (inverse of :meth:`to_pulses`)."""
        direction = self._array("direction", float)
        return self.neutral_rad + (np.asarray(pulses_us, dtype=float) - self.neutral_us) / (direction * self.us_per_rad)

    def with_joint(self, leg: str, joint: str, **changes) -> "Calibration":
        """A copy with one joint's fields changed (validated)."""
        joints = tuple(replace(jc, **changes) if (jc.leg, jc.joint) == (leg, joint) else jc for jc in self.joints)
        return replace(self, joints=joints)


def calibration_from_dict(data: dict, source: str = "<memory>") -> Calibration:
    """Build a :class:`Calibration` from the parsed TOML document ``data`` (format: module docstring)."""
    def fail(msg):
        raise CpgaitError(f"calibration {source}: {msg}")

    def table(value, where: str) -> dict:
        if not isinstance(value, dict):
            fail(f"{where} = {show_value(value)} is a {type(value).__name__}; a table is required")
        return value

    known_top = {"robot", "n_legs", "safety", "joints"}
    for key in data:
        if key not in known_top:
            fail(f"unknown key {key!r}; known: {', '.join(sorted(known_top))}")
    robot = data.get("robot")
    if not isinstance(robot, str):
        fail("robot = ... is missing (the robot's name, e.g. \"quadruped\")")
    if "n_legs" in data:
        try:
            n_legs = check_leg_count(data["n_legs"], "n_legs")
        except CpgaitError as exc:
            fail(str(exc))
        if robot in ROBOT_LEGS and ROBOT_LEGS[robot] != n_legs:
            fail(f"n_legs = {n_legs} but a {robot} has {ROBOT_LEGS[robot]} legs")
    else:
        try:
            n_legs = robot_leg_count(robot)
        except CpgaitError as exc:
            fail(f"{exc} (or give n_legs = N)")
    safety_data = table(data.get("safety", {}), "[safety]")
    unknown = set(safety_data) - set(SafetyConfig.__dataclass_fields__)
    if unknown:
        fail(f"unknown key safety.{sorted(unknown)[0]}; known: {', '.join(SafetyConfig.__dataclass_fields__)}")
    try:
        safety = SafetyConfig(**safety_data)
    except CpgaitError as exc:
        fail(str(exc))
    joints_data = table(data.get("joints", {}), "[joints]")
    names = leg_names(n_legs)
    for leg in joints_data:
        if leg not in names:
            fail(f"unknown leg joints.{leg}; a {n_legs}-legged robot has {', '.join(names)}")
        for j in table(joints_data[leg], f"[joints.{leg}]"):
            if j not in JOINTS:
                fail(f"unknown joint joints.{leg}.{j}; known: {', '.join(JOINTS)}")
    joints = []
    for leg in names:
        for j in JOINTS:
            entry = joints_data.get(leg, {}).get(j)
            if entry is None:
                fail(f"joint {leg}.{j} is missing (every joint needs {', '.join(JOINT_KEYS)})")
            table(entry, f"[joints.{leg}] {j}")
            for key in entry:
                if key not in JOINT_KEYS:
                    fail(f"unknown key joints.{leg}.{j}.{key}; known: {', '.join(JOINT_KEYS)}")
            for key in JOINT_KEYS:
                if key not in entry:
                    fail(f"joints.{leg}.{j}.{key} is missing")
            try:
                joints.append(JointCalibration(leg=leg, joint=j, **entry))
            except (CpgaitError, TypeError) as exc:
                fail(str(exc))
    try:
        return Calibration(robot=robot, n_legs=n_legs, joints=tuple(joints), safety=safety, source=source)
    except CpgaitError as exc:
        raise CpgaitError(str(exc)) from None


def load_calibration(path: str | os.PathLike) -> Calibration:
    """Read and validate a calibration TOML file; every problem is a one-line CpgaitError."""
    p = Path(path)
    data = read_toml(p, "calibration file")
    return calibration_from_dict(data, source=p.name)


def default_calibration_path(robot: str) -> Path:
    """The calibration shipped for ``robot`` (``quadruped`` or ``hexapod``)."""
    if robot not in ROBOT_LEGS:
        raise CpgaitError(f"robot {robot!r} has no shipped calibration (known: {', '.join(ROBOT_LEGS)}); make one "
                          f"with cpgait calibrate --robot ROBOT.toml --out CAL.toml and pass --calibration CAL.toml")
    return Path(str(resources.files("cpgait") / "data" / "calibration" / f"{robot}.toml"))


STARTING_US_PER_RAD = 636.6
"""A standard hobby servo's gain (2000 us per pi rad), the starting point of every joint."""


def starting_calibration(spec) -> Calibration:
    """A first calibration of any robot (a :class:`~cpgait.robots.spec.RobotSpec`, e.g. one
    imported from a model file) for ``cpgait calibrate`` to refine on the real robot: channels 0,
    1, ... in leg x joint order, every servo at 1500 us in the neutral stance (``neutral_rad`` its
    joint angle), direction +1, :data:`STARTING_US_PER_RAD`, and ``min_us`` / ``max_us`` the joint
    limits (inside the board's range)."""
    n = spec.n_legs
    if 3 * n > 32:
        raise CpgaitError(f"robot {spec.name!r} has {3 * n} joints; an SSC-32 drives at most 32")
    q0 = spec.neutral_q()
    lo, hi = spec.leg.lower_rad, spec.leg.upper_rad
    joints = []
    for i, leg in enumerate(leg_names(n)):
        for j, joint in enumerate(JOINTS):
            ends = [1500 + STARTING_US_PER_RAD * (v - q0[i, j]) for v in (lo[j], hi[j])]
            joints.append(JointCalibration(leg=leg, joint=joint, channel=3 * i + j, neutral_us=1500,
                                           neutral_rad=float(q0[i, j]), direction=1, us_per_rad=STARTING_US_PER_RAD,
                                           min_us=int(max(PULSE_MIN_US, math.ceil(ends[0]))),
                                           max_us=int(min(PULSE_MAX_US, math.floor(ends[1])))))
    return Calibration(robot=spec.name, n_legs=n, joints=tuple(joints), source=f"(starting calibration of {spec.name})")


def calibration_to_toml(cal: Calibration, header: str = "") -> str:
    """The TOML text of ``cal`` (the same format :func:`load_calibration` reads)."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    lines += [f'robot = "{cal.robot}"']
    if cal.robot not in ROBOT_LEGS:
        lines.append(f"n_legs = {cal.n_legs}")
    s = cal.safety
    lines += ["", "[safety]", f"max_speed_rad_s = {s.max_speed_rad_s!r}",
              f"startup_speed_rad_s = {s.startup_speed_rad_s!r}", f"watchdog_s = {s.watchdog_s!r}",
              f'safe_mode = "{s.safe_mode}"']
    for leg in leg_names(cal.n_legs):
        lines += ["", f"[joints.{leg}]"]
        for j in JOINTS:
            jc = cal.joint(leg, j)
            fields = ", ".join(f"{k} = {getattr(jc, k)!r}" for k in JOINT_KEYS)
            lines.append(f"{j:<5} = {{ {fields} }}")
    return "\n".join(lines) + "\n"


def save_calibration(cal: Calibration, path: str | os.PathLike, header: str = "") -> Path:
    """Write ``cal`` to ``path`` as TOML (checked by reading it back); return the path."""
    p = Path(path)
    text = calibration_to_toml(cal, header)
    calibration_from_dict(tomllib.loads(text), source=p.name)  # round trip: never save what cannot load
    try:
        p.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise CpgaitError(f"calibration file {str(p)!r} cannot be written: {exc.strerror}") from None
    return p
