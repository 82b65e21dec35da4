"""The one configuration of a walk: every parameter of every stage, with its section, unit, allowed
range and help, validated here and only here, and resolved once.

* :class:`WalkConfig` is the table: each field is declared with :func:`_field`, which carries its
  :class:`FieldSpec` (section, unit, range or choices, help, CLI flag). :data:`FIELDS` lists them
  in order; :data:`SECTIONS` names the sections (``robot``, ``gait``, ``spatial``, ``stability``,
  ``terrain``, ``run``, ``hardware``, ``output``).
* Constructing a :class:`WalkConfig` validates every field (type, finiteness, range, choices) and
  the rules between fields that need no robot (terrain options need MuJoCo, FFNN needs weights,
  ...). :func:`resolve` then fills every value the run chooses itself (beta from the gait's
  default, the terrain seed, the physics timestep, ...) and checks what needs the robot (beta
  within the gait's range). Later stages receive the resolved config and neither validate nor
  default it again.
* ``cpgait walk`` builds its flags from the table (:mod:`cpgait.cli.walk`); ``metrics.json`` stores
  ``resolve(cfg).to_dict()`` under ``config`` (sectioned); ``cpgait walk --config FILE`` reads it
  back (:func:`load_config`, a metrics.json or a TOML file with the same sections); a sweep grid
  varies the flat field names (:func:`parameter_names`).

Messages: one line in the style of :mod:`cpgait.errors` (``--beta 2: out of range; must be in (0, 1)``),
naming the field by what the user typed (a CLI flag, or a file's table and key: :func:`from_dict`
``labels``), else by its field name.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from ..errors import CpgaitError, bad_value, check_size, label, labelled, shown
from ..backends.ssc32.protocol import BAUD_RATES
from ..robots.mjcf import DEFAULT_TIMESTEP_S, TIMESTEP_RANGE_S
from ..robots.similarity import REFERENCE_STEP_HEIGHT_MM, REFERENCE_STROKE_MM
from ..spatial.trajectories import SHAPES
from ..backends.plants import BACKEND_KINDS
from ..spatial import SPATIAL_CODES
from ..stability.pcrg import PCRG_KINDS
from ..temporal.sources import SOURCE_KINDS
from ..terrain import MAX_ROUGHNESS_M, MAX_SLOPE_RAD, TERRAINS, TerrainSpec, parse_payload

BACKENDS = tuple(BACKEND_KINDS)
SPATIAL = tuple(SPATIAL_CODES)

#: Sections in order, with the title ``cpgait walk --help`` gives each.
SECTIONS: dict[str, str] = {
    "robot": "robot",
    "gait": "gait and CPG (temporal subsystem)",
    "spatial": "spatial subsystem (foot paths)",
    "stability": "stability loop (section 5.1)",
    "feedback": "sensory feedback into the oscillators (--backend mujoco)",
    "terrain": "terrain and payload (--backend mujoco)",
    "run": "run",
    "hardware": "real robot (--backend ssc32)",
    "output": "output",
}

#: Most control steps one run may take (``duration_s * control_hz``): the trace is held in memory
#: (about 1 kB per step for a hexapod in MuJoCo) and written as CSV, so 1e6 steps is ~1 GB.
MAX_STEPS = 1_000_000
#: Highest control rate [Hz].
MAX_CONTROL_HZ = 10_000.0
#: Fewest control steps per stepping cycle (control rate / frequency): below it the oscillators'
#: integration cannot follow the cycle and diverges.
MIN_STEPS_PER_CYCLE = 4
#: Most memory the recorded arrays of one run may take [bytes] (checked against the robot's legs).
MAX_TRACE_BYTES = 4 * 2**30
#: The MuJoCo backend's settling time before the run [s] when none is given.
DEFAULT_SETTLE_S = 0.5
#: The start ramp of a gait with two feet or fewer down, in its stepping cycles, when none is given:
#: from a stand, a full stroke at once pitches the body on its first pair of feet (docs/gaits.md).
START_RAMP_CYCLES = 2.0
#: The SSC-32 link rate when none is given.
DEFAULT_BAUD = 115200
#: ``--video`` without a file name: this file in the output folder.
DEFAULT_VIDEO = "walk.mp4"
#: ``--rosbag`` without a folder name: this folder in the output folder.
DEFAULT_ROSBAG = "rosbag"
#: The text that sets an optional field back to "the run chooses" on the command line (``--beta default``).
DEFAULT_WORD = "default"

_HARDWARE = ("port", "calibration", "baud", "dry_run", "safe_mode")

class _Keep:
    """The :attr:`FieldSpec.nominal` of a field the nominal plan takes from the run."""

    def __repr__(self) -> str:
        return "KEEP"


#: :attr:`FieldSpec.nominal` of a field the nominal plan takes from the run (its robot, gait, foot path).
KEEP = _Keep()


def _fmt(v) -> str:
    return f"{v:g}" if isinstance(v, float) else repr(v)


@dataclass(frozen=True)
class FieldSpec:
    """One configuration field.

    Attributes:
        name: the flat field name (a :class:`WalkConfig` attribute, a sweep key).
        section: one of :data:`SECTIONS`.
        kind: ``float``, ``int``, ``bool``, ``str`` or ``pair`` (two floats).
        default: the value when none is given (``None``: the run chooses, see ``default_help``, or unused).
        help: one line for ``--help``.
        unit: e.g. ``mm``, ``s``, ``Hz``; ``""`` for none.
        lo, hi, lo_open, hi_open: the allowed range (``None``: unbounded); a pair's bounds apply to
            each number.
        choices: allowed values, or a callable returning them (a registry that can grow).
        optional: ``None`` is allowed (the run chooses the value, or it is not used).
        default_help: what ``None`` means, for ``--help`` (e.g. "the gait's").
        flag: the ``cpgait walk`` flag; ``None``: file only.
        metavar: the flag's value placeholder.
        part: index of this field in a flag shared by a pair of fields (``--pi-gains KP,KI``).
        const: the value of the flag given without one (``--video``).
        check: extra validation ``check(value, label) -> value`` (e.g. the payload's form).
        nominal: the field's value in the gait's nominal plan (the kinematic walker without a loop,
            over which the ``sway`` reference is planned: :func:`cpgait.pipeline.build.sway_table`),
            or :data:`KEEP` for the run's own value (what shapes the gait: its robot, gait, foot path).
        similar: the built-ins' value of a field whose default follows the robot's size (default
            ``None``: :func:`resolve` scales it by its unit, :mod:`cpgait.robots.similarity`), or
            a function of the configuration giving it (the frequency: the gait's).
    """

    name: str
    section: str
    kind: str
    default: Any
    help: str
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple | Callable[[], tuple] | None = None
    optional: bool = False
    default_help: str | None = None
    flag: str | None = None
    metavar: str | None = None
    part: int | None = None
    const: Any = None
    check: Callable | None = None
    similar: float | Callable | None = None
    nominal: Any = KEEP

    # ---- what is allowed ------------------------------------------------------------------
    def choice_list(self) -> tuple | None:
        c = self.choices
        return tuple(c()) if callable(c) else c

    def allowed(self) -> str:
        """What is allowed, in words: ``> 0``, ``in [0, 0.25]``, ``one of: a, b``, ..."""
        choices = self.choice_list()
        if choices is not None:
            return "one of: " + ", ".join(str(c) for c in choices)
        if self.kind == "bool":
            return "true or false"
        if self.kind == "str":
            return "a text"
        what = {"int": "an integer", "pair": "two numbers X,Y", "float": "a number"}[self.kind]
        lo, hi = self.lo, self.hi
        if lo is not None and hi is not None:
            rng = f"in {'(' if self.lo_open else '['}{lo:g}, {hi:g}{')' if self.hi_open else ']'}"
        elif lo is not None:
            rng = f"{'>' if self.lo_open else '>='} {lo:g}"
        elif hi is not None:
            rng = f"{'<' if self.hi_open else '<='} {hi:g}"
        else:
            return what + (", finite" if self.kind != "int" else "")
        if self.kind == "float":
            return rng
        return f"{what} {rng}" if self.kind == "int" else f"{what}, each {rng}"

    def _unit(self) -> str:
        return f" [{self.unit}]" if self.unit else ""

    def _range_error(self, lab: str, shown) -> CpgaitError:
        return self._error(lab, shown, "out of range")

    def _error(self, lab: str, value, problem: str) -> CpgaitError:
        return bad_value(lab, value, problem, f"must be {self.allowed()}{self._unit()}")

    def _number(self, v, lab: str) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)) and not hasattr(v, "__float__"):
            raise self._error(lab, v, "not a number")
        x = float(v)
        if not math.isfinite(x):
            raise self._error(lab, v, "not finite")
        bad_lo = self.lo is not None and (x <= self.lo if self.lo_open else x < self.lo)
        bad_hi = self.hi is not None and (x >= self.hi if self.hi_open else x > self.hi)
        if bad_lo or bad_hi:
            raise self._range_error(lab, x)
        return x

    # ---- validation -----------------------------------------------------------------------
    def coerce(self, value, lab: str | None = None):
        """``value`` (plain data: a TOML or JSON value) checked and normalised (ints of an ``int``
        field, floats, a pair as a tuple); raises a one-line :class:`CpgaitError` naming ``lab``."""
        lab = self.name if lab is None else lab
        if value is None:
            if self.optional:
                return None
            raise CpgaitError(f"{lab} is required: must be {self.allowed()}{self._unit()}")
        if self.kind == "float":
            v = self._number(value, lab)
        elif self.kind == "int":
            if isinstance(value, bool) or not isinstance(value, (int, float)) and not hasattr(value, "__index__"):
                raise self._error(lab, value, "not an integer")
            if isinstance(value, float) and (not math.isfinite(value) or value != int(value)):
                raise self._error(lab, value, "not an integer")
            v = int(value)
            bad_lo = self.lo is not None and (v <= self.lo if self.lo_open else v < self.lo)
            bad_hi = self.hi is not None and (v >= self.hi if self.hi_open else v > self.hi)
            if bad_lo or bad_hi:
                raise self._range_error(lab, v)
        elif self.kind == "bool":
            if not isinstance(value, bool):
                raise self._error(lab, value, "not true or false")
            v = value
        elif self.kind == "pair":
            if isinstance(value, str) or not hasattr(value, "__len__") or len(value) != 2:
                raise self._error(lab, value, "not two numbers")
            v = (self._number(value[0], lab), self._number(value[1], lab))
        else:
            if isinstance(value, Path):
                value = str(value)
            if not isinstance(value, str):
                raise self._error(lab, value, "not a text")
            v = value
        choices = self.choice_list()
        if choices is not None and v not in choices:
            raise bad_value(lab, v, f"unknown {self.name}", f"known: {', '.join(str(c) for c in choices)}")
        if self.check is not None:
            v = self.check(v, lab)
        return v

    def parse_text(self, text: str, lab: str | None = None):
        """A command-line value (text) as plain data for :meth:`coerce`; ``"default"`` is ``None``
        for an optional field. A pair is ``X,Y``."""
        lab = self.name if lab is None else lab
        if not isinstance(text, str):
            return text   # a flag's own value (True of --normalise, the const of --video)
        if self.optional and text == DEFAULT_WORD:
            return None
        if self.kind == "pair":
            return parse_pair(text, lab, self.metavar or "X,Y")
        try:
            if self.kind == "float":
                return float(text)
            if self.kind == "int":
                return int(text)
        except ValueError:
            raise self._error(lab, text, "not an integer" if self.kind == "int" else "not a number") from None
        return text

    def cli_metavar(self) -> str:
        """The flag's value placeholder: the spec's, else ``{a,b,c}`` for a few choices, ``X`` / ``N`` / ``NAME``."""
        if self.metavar is not None:
            return self.metavar
        choices = self.choice_list()
        if choices is not None:
            text = "{" + ",".join(str(c) for c in choices) + "}"
            return text if len(text) <= 24 else "NAME"
        return {"float": "X", "int": "N", "pair": "X,Y"}.get(self.kind, "TEXT")

    def help_text(self) -> str:
        """The ``--help`` line: help, allowed values, unit, default."""
        parts = [self.help]
        choices = self.choice_list()
        if choices is not None:
            parts.append("one of " + ", ".join(str(c) for c in choices))
        elif self.kind in ("float", "int", "pair") and self.choices is None:
            parts.append(self.allowed())
        text = "; ".join(parts) + self._unit()
        if self.default is None:
            text += f"; default {self.default_help}" if self.default_help else ""
        elif self.kind == "pair":
            text += f"; default {self.default[0]:g},{self.default[1]:g}"
        elif self.kind == "bool":
            text += f"; default {'on' if self.default else 'off'}"
        else:
            text += f"; default {_fmt(self.default) if not isinstance(self.default, str) else self.default}"
        return text


def parse_pair(text: str, lab: str, metavar: str = "X,Y") -> tuple[float, float]:
    """``"X,Y"`` -> two floats (not yet range-checked), or raise naming ``lab``."""
    parts = str(text).split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        return float(parts[0]), float(parts[1])
    except ValueError:
        raise bad_value(lab, text, "not of the form X,Y", f"two numbers ({metavar})") from None


def _payload(v: str, lab: str) -> str:
    parse_payload(v, lab)
    return v


def _gait_names() -> tuple[str, ...]:
    from ..gaits import gait_names
    return gait_names()


def _field(section: str, default, help: str, kind: str = "float", *, flag: str | None = "", **kw):
    """A :class:`WalkConfig` field with its :class:`FieldSpec` (``flag=""``: ``--name-with-dashes``)."""
    return field(default=default, metadata={"spec": dict(section=section, kind=kind, default=default, help=help,
                                                         flag=flag, **kw)})


def _similar(section: str, builtin, help: str, *, unit: str, builtin_help: str | None = None, **kw):
    """A field whose default is the built-ins' ``builtin`` (a number, or a function of the
    configuration) scaled to the robot's size by its ``unit`` (:mod:`cpgait.robots.similarity`,
    filled by :func:`resolve`)."""
    said = builtin_help or f"{builtin:g}"
    return _field(section, None, help, unit=unit, optional=True, similar=builtin,
                  default_help=f"{said} on the built-ins, scaled to the robot's leg length (Froude)", **kw)


def _gait_frequency(cfg) -> float:
    """The built-ins' stepping frequency [Hz] of ``cfg``'s gait (its registry entry)."""
    from ..gaits import get_gait
    return get_gait(cfg.gait).default_frequency_hz


@dataclass(frozen=True)
class WalkConfig:
    """Everything a walk needs, by section; each field's unit, range and help are in its
    :class:`FieldSpec` (:data:`FIELDS`, ``cpgait walk --help``).

    Construction validates each field and the rules between fields; :func:`resolve` fills the
    values the run chooses (``None`` fields: the gait's beta, the terrain seed, the timestep, ...).

    How the defaults of the stability loop, the preview and the admittance were chosen, with the
    measurements: ``docs/tuning.md``.
    """

    # ---- robot ----------------------------------------------------------------------------
    robot: str = _field("robot", "quadruped", "quadruped, hexapod, octopod, or a robot TOML file", "str",
                        metavar="NAME|FILE.toml")
    # ---- gait and CPG -----------------------------------------------------------------------
    gait: str = _field("gait", "wave", "gait (cpgait gaits lists them; wave on 4 legs is the crawl)", "str",
                       choices=_gait_names)
    beta: float | None = _field("gait", None, "support factor: the fraction of the cycle each foot is down",
                                lo=0.0, hi=1.0, lo_open=True, hi_open=True, optional=True,
                                default_help="the robot's own ([gait_beta] of its file), else the gait's (wave 0.75)")
    frequency_hz: float | None = _similar("gait", _gait_frequency, "stepping frequency", unit="Hz", lo=0.0,
                                          hi=20.0, lo_open=True, flag="--frequency", metavar="HZ",
                                          builtin_help="the gait's (0.5; trot, pace, bound, gallops 3)")
    temporal: str = _field("gait", "acpo", "temporal source", "str", choices=SOURCE_KINDS)
    topology: str = _field("gait", "all", "ACPO coupling: all-to-all (Eq. 1.5) or ladder (Fig. 12)", "str",
                           choices=("all", "ladder"))
    coupling: float = _field("gait", 4.0, "ACPO total coupling per node", unit="1/s", lo=0.0, hi=1000.0,
                             lo_open=True)
    normalise: bool = _field("gait", False, "normalise the ACPO vectors' magnitude (section 4.2)", "bool")
    ctrnn_file: str | None = _field("gait", None, "CTRNN parameters (cpgait synthesize-ctrnn) for --temporal ctrnn",
                                    "str", optional=True, default_help="Beer's 1995 oscillator",
                                    flag="--ctrnn", metavar="FILE.json")
    switch_to: str | None = _field("gait", None, "change gait at --switch-at", "str", choices=_gait_names,
                                   optional=True, metavar="GAIT", nominal=None)
    switch_at_s: float | None = _field("gait", None, "time of the gait switch", unit="s", lo=0.0, optional=True,
                                       flag="--switch-at", metavar="S", nominal=None)
    switch_beta: float | None = _field("gait", None, "beta after the switch (each leg takes it at its next "
                                       "touch-down)", lo=0.0, hi=1.0, lo_open=True, hi_open=True, optional=True,
                                       default_help="unchanged if the new gait allows it, else its default", nominal=None)
    switch_frequency_hz: float | None = _field("gait", None, "stepping frequency from the gait switch on (a trot is "
                                               "faster than a crawl)", unit="Hz", lo=0.0, hi=20.0, lo_open=True,
                                               optional=True, flag="--switch-frequency", metavar="HZ",
                                               default_help="unchanged", nominal=None)
    transition_s: float = _field("gait", 0.0, "soft transition: the target phases blend over this time",
                                 unit="s", lo=0.0, hi=1000.0, flag="--transition", metavar="S")
    # ---- spatial subsystem --------------------------------------------------------------------
    spatial: str = _field("spatial", "parametric", "parametric foot path (Model 3) or a trained FFNN (Models 1 "
                          "and 2, needs --weights)", "str", choices=SPATIAL)
    weights_file: str | None = _field("spatial", None, "FFNN weights (cpgait train) for --spatial ffnn", "str",
                                      optional=True, flag="--weights", metavar="FILE.npz")
    mode: float | None = _field("spatial", None, "the FFNN's shape input (Model 1 networks trained with "
                                "--mode-shapes); outside the trained range is refused", optional=True,
                                default_help="none (a network without a mode input)")
    shape: str = _field("spatial", "bezier", "foot path shape", "str", choices=SHAPES)
    stroke_mm: float | None = _similar("spatial", REFERENCE_STROKE_MM, "stroke: the foot's travel in support",
                                       unit="mm", lo=0.0, hi=1000.0, lo_open=True)
    step_height_mm: float | None = _similar("spatial", REFERENCE_STEP_HEIGHT_MM, "step height in transfer", unit="mm",
                                            lo=0.0, hi=1000.0, lo_open=True)
    df_mm: tuple[float, float] | None = _field("spatial", None, "displacement factor: every foot target moved "
                                               "by (x, y) (section 4.1)", "pair", unit="mm", lo=-1000.0, hi=1000.0,
                                               metavar="X,Y", optional=True,
                                               default_help="the feet's centre under the centre of mass: 0,0 on the "
                                               "built-ins, an imported robot's offset measured at its import")
    turn_rate: float = _field("spatial", 0.0, "turning, + = left", lo=-1.0, hi=1.0)
    start_ramp_s: float | None = _field("spatial", None, "start: the stroke and step height grow from 0 to their values over this "
                                        "time (a standing robot breaking into a dynamic gait)", unit="s", lo=0.0,
                                        hi=60.0, optional=True, flag="--start-ramp", metavar="S",
                                        default_help="2 cycles for a gait with 2 feet or fewer down (trot, pace, "
                                        "bound, gallops), else 0")
    # ---- stability loop (section 5.1) -----------------------------------------------------------
    pcrg: str = _field("stability", "bfp", "pressure-centre reference of the loop (cpgait.stability.pcrg); "
                       "none = no loop", "str", choices=PCRG_KINDS, nominal='none')
    pi_kp: float = _field("stability", 0.0, "PI proportional gain on the displacement factor", lo=0.0,
                          flag="--pi-gains", metavar="KP,KI", part=0)
    pi_ki: float | None = _similar("stability", 0.05, "PI integral gain on the displacement factor", unit="1/s",
                                   builtin_help="0.05 (0 for a gait with 2 feet or fewer down)",
                                   lo=0.0, flag="--pi-gains", metavar="KP,KI", part=1)
    df_limit_mm: float | None = _similar("stability", 30.0, "PI output limit around --df-mm on each axis", unit="mm",
                                         lo=0.0, hi=1000.0, lo_open=True)
    cop_filter_s: float | None = _similar("stability", 0.2, "low-pass time constant of the measured COP, 0 = none",
                                          unit="s", lo=0.0, hi=100.0)
    feedforward: float = _field("stability", 0.5, "gain of the planned-COM feedforward onto the reference, "
                                "0 = none (bfp, ac, cc; sway applies its planned DF in full)", lo=0.0, hi=2.0)
    df_rate_mm_s: float | None = _similar("stability", 80.0, "DF slew-rate limit, 0 = none", unit="mm/s", lo=0.0)
    ref_window_s: float | None = _similar("stability", 0.5, "track the planned reference averaged over this window, "
                                          "0 = the current one (cpgait.stability.loop)", unit="s", lo=0.0, hi=10.0)
    ref_lead_s: float | None = _similar("stability", 0.15, "how far ahead the window is centred", unit="s", lo=0.0,
                                        hi=10.0)
    force_ki_mm_ns: float | None = _similar("stability", 0.5, "leg admittance gain on the internal foot-force error "
                                            "(physics, with a loop), 0 = off", unit="mm/(N s)", lo=0.0)
    force_limit_mm: float | None = _similar("stability", 15.0, "bound of each foot's admittance offset", unit="mm",
                                            lo=0.0, hi=50.0)
    force_decay_s: float | None = _similar("stability", 0.05, "time constant of the offset's return to 0 in "
                                           "transfer", unit="s", lo=0.0, hi=100.0, lo_open=True)
    force_min_feet: int = _field("stability", 5, "fewest planned-support feet at which the admittance acts",
                                 "int", lo=4, hi=1000)
    leg_compliance_mm_n: float | None = _field(
        "stability", None, "servo-compliance feedforward: each planned-support foot commanded this far below its "
        "path per newton of its planned load (cpgait.spatial.compliance), 0 = off", unit="mm/N", lo=0.0, hi=10.0,
        optional=True, metavar="MM_PER_N",
        default_help="0 on the kinematic walker (ideal servos), the MuJoCo model's measured 0.385 otherwise", nominal=None)
    force_slope: float = _field("stability", 0.1, "width of the reference-force ramps after touch-down and "
                                "before lift-off (companded phase)", lo=0.0, hi=0.25)
    # ---- sensory feedback (cpgait.temporal.feedback) -----------------------------------------------
    load_feedback: float | None = _field("feedback", None, "local load feedback on each ACPO oscillator's phase "
                                         "(Tegotae, Owaki and Ishiguro 2017): a loaded foot delays its lift-off and "
                                         "hastens its touch-down, sigma per unit of its weight share; 0 = off",
                                         unit="rad/s", lo=0.0, hi=100.0, metavar="SIGMA", nominal=0.0, optional=True,
                                         default_help="in MuJoCo with the ACPO oscillators, for a gait with 2 feet "
                                         "or fewer down: 1.5 on the built-ins, scaled to the robot's leg length "
                                         "(Froude); else 0 (off)")
    attitude_reflex: float = _field("feedback", 0.0, "vestibular reflex (Tekken, Fukuoka, Kimura and Cohen 2003): "
                                    "the body's roll and pitch (IMU) extend the support legs on the falling side and "
                                    "shorten them on the other, each foot gain x (roll y - pitch x); 1 levels the "
                                    "body over its feet; 0 = off", lo=0.0, hi=2.0, metavar="GAIN", nominal=0.0)
    placement_gain_s: float | None = _field("feedback", None, "foot placement from body velocity (Raibert): each "
                                            "transfer foot's touch-down point moves sideways by this gain x the body's "
                                            "measured lateral velocity (and stays there in support); 0 = off", unit="s",
                                            lo=0.0, hi=1.0, flag="--foot-placement", metavar="S", nominal=0.0,
                                            optional=True, default_help="sqrt(stance height / g) (the capture "
                                            "point's time) in MuJoCo for a gait with 2 feet or fewer down (trot, pace, "
                                            "bound, gallops) or a switch to one, else 0 (off)")
    # ---- terrain and payload ------------------------------------------------------------------
    terrain: str = _field("terrain", "flat", "ground: flat, uneven (a height field) or slope (rising along +x)",
                          "str", choices=TERRAINS, nominal='flat')
    roughness_mm: float | None = _field("terrain", None, "uneven terrain: height range", unit="mm", lo=0.0,
                                        hi=1e3 * MAX_ROUGHNESS_M, optional=True,
                                        default_help=f"{1e3 * TerrainSpec.roughness_m:g} on uneven terrain", nominal=None)
    terrain_seed: int | None = _field("terrain", None, "uneven terrain: seed of the height field", "int", lo=0,
                                      optional=True, default_help="--seed on uneven terrain", nominal=None)
    slope_rad: float | None = _field("terrain", None, "slope terrain: rising along +x", unit="rad",
                                     lo=-MAX_SLOPE_RAD, hi=MAX_SLOPE_RAD, optional=True,
                                     default_help=f"{TerrainSpec.slope_rad:g} on slope terrain", nominal=None)
    payload: str | None = _field("terrain", None, "a mass fixed on the body, e.g. 0.3@40,30 (the chapter's "
                                 "uneven weight)", "str", optional=True, metavar="KG@X_MM,Y_MM", check=_payload,
                                 default_help="none", nominal=None)
    # ---- run ------------------------------------------------------------------------------------
    duration_s: float = _field("run", 10.0, "duration of the walk", unit="s", lo=0.0, lo_open=True,
                               flag="--duration", metavar="S")
    control_hz: float = _field("run", 50.0, "control rate (50 Hz: a hobby servo's 20 ms pulse frame)", unit="Hz",
                               lo=0.0, hi=MAX_CONTROL_HZ, lo_open=True)
    backend: str = _field("run", "kinematic", "where the joint references go", "str", choices=BACKENDS, nominal='kinematic')
    seed: int = _field("run", 0, "seed (terrain, initial states)", "int", lo=0)
    phase_jitter: float = _field("run", 0.0, "start: each oscillator's phase offset drawn uniformly in +-this "
                                 "from --seed (cpgait.perturb)", unit="cycle", lo=0.0, hi=0.25, nominal=0.0)
    pose_jitter_mm: float = _field("run", 0.0, "MuJoCo start: the body set down off its home position by an offset "
                                   "drawn uniformly in +-this in x and y from --seed", unit="mm", lo=0.0, hi=50.0, nominal=0.0)
    yaw_jitter_deg: float = _field("run", 0.0, "MuJoCo start: the body's heading drawn uniformly in +-this "
                                   "from --seed", unit="deg", lo=0.0, hi=30.0, nominal=0.0)
    timestep_s: float | None = _field("run", None, "physics timestep (MuJoCo)", unit="s", lo=TIMESTEP_RANGE_S[0], hi=TIMESTEP_RANGE_S[1],
                                      optional=True, flag="--timestep", metavar="S",
                                      default_help=f"{DEFAULT_TIMESTEP_S:g} with --backend mujoco", nominal=None)
    settle_s: float | None = _field("run", None, "MuJoCo: settling time holding the start pose before the run",
                                    unit="s", lo=0.0, hi=10.0, optional=True, metavar="S",
                                    default_help=f"{DEFAULT_SETTLE_S:g} with --backend mujoco", nominal=None)
    # ---- real robot (SSC-32) ----------------------------------------------------------------------
    port: str | None = _field("hardware", None, "serial port of the SSC-32, e.g. /dev/ttyUSB0", "str",
                              optional=True, metavar="PORT", nominal=None)
    calibration: str | None = _field("hardware", None, "servo calibration (cpgait calibrate)", "str",
                                     optional=True, metavar="FILE.toml", default_help="the shipped one for the robot", nominal=None)
    baud: int | None = _field("hardware", None, "SSC-32 link rate", "int", choices=BAUD_RATES, optional=True,
                              default_help=f"{DEFAULT_BAUD} with --backend ssc32", nominal=None)
    dry_run: str | None = _field("hardware", None, "write the exact byte stream with timestamps to FILE instead "
                                 "of opening a port", "str", optional=True, metavar="FILE", nominal=None)
    safe_mode: str | None = _field("hardware", None, "on stop: move to the stance pose or turn the servos off",
                                   "str", choices=("stance", "off"), optional=True,
                                   default_help="the calibration's", nominal=None)
    # ---- output ----------------------------------------------------------------------------------
    video: str | None = _field("output", None, "render a video (30 fps, camera following the robot; MuJoCo); "
                               "a bare file name goes into --out DIR", "str", optional=True, metavar="FILE.mp4",
                               const=DEFAULT_VIDEO, default_help=f"none; --video alone: DIR/{DEFAULT_VIDEO}", nominal=None)
    rosbag: str | None = _field("output", None, "write the walk as a ROS 2 bag (MCAP storage, for ros2 bag play, "
                                "RViz and Foxglove; pip install 'cpgait[ros]') into the new folder DIR; a bare name "
                                "goes into --out DIR", "str", optional=True, metavar="DIR", const=DEFAULT_ROSBAG,
                                default_help=f"none; --rosbag alone: DIR/{DEFAULT_ROSBAG}", nominal=None)

    def __post_init__(self):
        for spec in FIELDS:
            object.__setattr__(self, spec.name, spec.coerce(getattr(self, spec.name), label(spec.name)))
        _check_rules(self)

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return 1.0 / self.control_hz

    @property
    def n_steps(self) -> int:
        """Control steps after the initial one: ``round(duration_s * control_hz)``."""
        return int(round(self.duration_s * self.control_hz))

    @property
    def planned_speed_mps(self) -> float:
        """The speed [m/s] the gait plans, ``stroke x frequency / beta`` (a resolved configuration)."""
        return self.stroke_mm * 1e-3 * self.frequency_hz / float(self.beta)

    @property
    def planned_distance_m(self) -> float:
        """The distance [m] the walk plans: :attr:`planned_speed_mps` over ``duration_s``."""
        return self.planned_speed_mps * self.duration_s

    @property
    def extra(self) -> dict:
        """Read-only: the hardware / output / settling values that are set, by the old ``extra`` keys
        (``port``, ``calibration``, ``baud``, ``dry_run``, ``safe_mode``, ``video``, ``settle_s``).
        Transitional: read the fields (``cfg.video``, ``cfg.settle_s``, ...) instead."""
        return {k: getattr(self, k) for k in (*_HARDWARE, "video", "settle_s") if getattr(self, k) is not None}

    def to_dict(self) -> dict:
        """The sectioned plain-data form ``{"robot": {...}, "gait": {...}, ...}`` (``metrics.json["config"]``)."""
        out: dict = {s: {} for s in SECTIONS}
        for spec in FIELDS:
            v = getattr(self, spec.name)
            out[spec.section][spec.name] = list(v) if isinstance(v, tuple) else v
        return out

    def to_flat_dict(self) -> dict:
        """The flat plain-data form ``{"robot": ..., "beta": ..., ...}`` (sweep trials, results stores)."""
        return {k: v for sec in self.to_dict().values() for k, v in sec.items()}

    def replace(self, **changes) -> "WalkConfig":
        """A validated copy with ``changes`` (unknown keys raise, naming them)."""
        return from_dict({**self.to_flat_dict(), **changes})


def _specs() -> tuple[FieldSpec, ...]:
    out = []
    for f in dataclasses.fields(WalkConfig):
        kw = dict(f.metadata["spec"])
        if kw["flag"] == "":
            kw["flag"] = "--" + f.name.replace("_", "-")
        if kw["section"] not in SECTIONS:  # pragma: no cover - a typo in the table
            raise RuntimeError(f"field {f.name}: unknown section {kw['section']!r}")
        out.append(FieldSpec(name=f.name, **kw))
    return tuple(out)


#: Every field's spec, in table order (sections in :data:`SECTIONS` order).
FIELDS: tuple[FieldSpec, ...] = _specs()
FIELD_BY_NAME: dict[str, FieldSpec] = {s.name: s for s in FIELDS}


def field_spec(name: str) -> FieldSpec:
    """The spec of field ``name``; an unknown name lists the known ones."""
    if name not in FIELD_BY_NAME:
        raise CpgaitError(f"{name!r} is not a walk parameter; known: {', '.join(parameter_names())}")
    return FIELD_BY_NAME[name]


def parameter_names() -> tuple[str, ...]:
    """Every field of :class:`WalkConfig`, flat, in table order (the keys a sweep grid may vary)."""
    return tuple(s.name for s in FIELDS)


def section_of(name: str) -> str:
    """The section of field ``name``."""
    return field_spec(name).section


# ---- rules between fields (no robot needed) --------------------------------------------------------

def _need(cond: bool, message: str) -> None:
    if not cond:
        raise CpgaitError(message)


def _check_rules(c: WalkConfig) -> None:
    L = label
    check_run_size(c.duration_s, c.control_hz, c.frequency_hz)   # frequency None: resolve() checks the robot's
    # gait switch
    _need((c.switch_to is None) == (c.switch_at_s is None),
          f"{L('switch_to')} and {L('switch_at_s')} must be given together")
    if c.switch_at_s is not None:
        _need(c.switch_at_s <= c.duration_s, f"{L('switch_at_s')} = {c.switch_at_s:g} s is after the end of the walk "
                                             f"({L('duration_s')} = {c.duration_s:g} s)")
        _need(c.temporal == "acpo", f"a gait change ({L('switch_to')}) needs coupled oscillators "
                                    f"({L('temporal')} acpo); {c.temporal!r} is free-running")
    _need(c.switch_beta is None or c.switch_to is not None,
          f"{L('switch_beta')} needs a gait switch ({L('switch_to')})")
    _need(c.switch_frequency_hz is None or c.switch_to is not None,
          f"{L('switch_frequency_hz')} needs a gait switch ({L('switch_to')})")
    _need(c.switch_frequency_hz is None or c.control_hz / c.switch_frequency_hz >= MIN_STEPS_PER_CYCLE,
          f"{L('switch_frequency_hz')} = {c.switch_frequency_hz} Hz: at most {c.control_hz / MIN_STEPS_PER_CYCLE:g} Hz "
          f"at {L('control_hz')} {c.control_hz:g} Hz ({MIN_STEPS_PER_CYCLE} control steps a cycle)")
    # sensory feedback: each kind on the backends that sense what it needs
    if (c.load_feedback or 0.0) > 0.0:
        _need(c.backend == "mujoco", f"{L('load_feedback')} {c.load_feedback:g} needs measured foot loads: "
                                     f"{L('backend')} mujoco, not {c.backend!r}")
        _need(c.temporal == "acpo", f"{L('load_feedback')} acts on the ACPO oscillators' phases: {L('temporal')} "
                                    f"acpo, not {c.temporal!r}")
    _need(c.placement_gain_s is None or c.placement_gain_s <= 0.0 or c.backend == "mujoco",
          f"{L('placement_gain_s')} {c.placement_gain_s or 0.0:g} needs the body's measured velocity: {L('backend')} "
          f"mujoco, not {c.backend!r}")
    _need(not c.start_ramp_s or c.spatial == "parametric",
          f"{L('start_ramp_s')} {c.start_ramp_s or 0.0:g} grows the foot path's stroke and step height: "
          f"{L('spatial')} parametric, not {c.spatial!r}")
    _need(c.attitude_reflex <= 0.0 or c.backend == "mujoco",
          f"{L('attitude_reflex')} {c.attitude_reflex:g} needs the body's measured roll and pitch (an IMU): "
          f"{L('backend')} mujoco, not {c.backend!r}")
    _need(c.ctrnn_file is None or c.temporal == "ctrnn",
          f"{L('ctrnn_file')} applies to {L('temporal')} ctrnn, not {c.temporal!r}")
    # spatial stage
    _need((c.spatial == "ffnn") == (c.weights_file is not None),
          f"{L('spatial')} ffnn and {L('weights_file')} FILE.npz go together")
    _need(c.mode is None or c.spatial == "ffnn", f"{L('mode')} is the FFNN's shape input; it needs {L('spatial')} ffnn")
    # terrain and payload
    _need(c.terrain == "uneven" or (c.roughness_mm is None and c.terrain_seed is None),
          f"{L('roughness_mm') if c.roughness_mm is not None else L('terrain_seed')} applies to "
          f"{L('terrain')} uneven, not {c.terrain!r}")
    _need(c.terrain == "slope" or c.slope_rad is None, f"{L('slope_rad')} applies to {L('terrain')} slope, "
                                                       f"not {c.terrain!r}")
    if c.backend != "mujoco":
        what = next((L(k) for k in ("terrain", "payload", "video", "pose_jitter_mm", "yaw_jitter_deg")
                     if getattr(c, k) not in (None, "flat", 0.0)), None)
        _need(what is None, f"{what} needs the physics backend ({L('backend')} mujoco), not {c.backend!r}")
    _need(c.video is None or c.video.endswith(".mp4"), f"{L('video')} = {c.video!r}: an .mp4 file name is required")
    _need(c.rosbag is None or (c.rosbag.strip() != "" and not c.rosbag.endswith((".mcap", ".db3"))),
          f"{L('rosbag')} = {c.rosbag!r}: a folder name is required (the bag's folder: metadata.yaml and its .mcap)")
    # real robot
    if c.backend != "ssc32":
        given = next((k for k in _HARDWARE if getattr(c, k) is not None), None)
        _need(given is None, f"{L(given)} is only for {L('backend')} ssc32, not {c.backend!r}" if given else "")
    elif c.port is not None and c.dry_run is not None:
        raise CpgaitError(f"{L('port')} and {L('dry_run')} exclude each other: the ssc32 backend writes to one")


def check_run_size(duration_s: float, control_hz: float, frequency_hz: float | None, names=None) -> int:
    """The limits of one run, the same for every command that steps a walk or a CPG: at least 2 and
    at most :data:`MAX_STEPS` control steps, and at least :data:`MIN_STEPS_PER_CYCLE` control steps
    per stepping cycle (fewer cannot resolve the oscillators' motion: the integration diverges; not
    checked for ``frequency_hz`` None).
    ``names``: the inputs' names (duration, control rate, frequency), default the field names. Returns
    the number of steps."""
    d, r, f = names or ("duration_s", "control_hz", "frequency_hz")
    steps = duration_s * control_hz
    at = f"{shown(d, duration_s)} s at {shown(r, control_hz)} Hz"
    _need(steps >= 2, f"{at}: fewer than 2 control steps; make {label(d)} longer")
    _need(steps <= MAX_STEPS, f"{at}: {steps:.3g} control steps; at most {MAX_STEPS} are allowed in one run "
                              f"(the trace is held in memory): lower {label(d)} or {label(r)}")
    if frequency_hz is None:
        return int(round(steps))
    per_cycle = control_hz / frequency_hz
    _need(per_cycle >= MIN_STEPS_PER_CYCLE,
          f"{shown(f, frequency_hz)} Hz at {shown(r, control_hz)} Hz: {per_cycle:.3g} control steps per cycle; at least "
          f"{MIN_STEPS_PER_CYCLE} are needed: lower {label(f)} to at most {control_hz / MIN_STEPS_PER_CYCLE:g} Hz "
          f"or raise {label(r)}")
    return int(round(steps))


def _check_substeps(control_hz: float, timestep_s: float) -> None:
    """MuJoCo: the control period must be an integer multiple of the physics timestep (the rule of
    :func:`cpgait.backends.mujoco.backend.substeps`)."""
    dt = 1.0 / control_hz
    n = int(round(dt / timestep_s))
    if n < 1 or abs(n * timestep_s - dt) > 1e-9 * max(dt, 1.0):
        raise bad_value("control_hz", control_hz, f"the control period {dt:g} s is not an integer multiple of the "
                        f"physics timestep {shown('timestep_s', timestep_s)} s",
                        f"choose 1/{label('control_hz')} = k * {timestep_s:g} s")


def check_trace_size(cfg: WalkConfig, robot) -> None:
    """Refuse a run whose recorded arrays on ``robot`` would take more than :data:`MAX_TRACE_BYTES`."""
    from .trace import trace_bytes

    check_size(f"{cfg.n_steps + 1} control steps of the {robot.n_legs}-legged {robot.name}",
               trace_bytes(cfg.n_steps, robot.n_legs), MAX_TRACE_BYTES,
               f"{label('duration_s')} or {label('control_hz')}")


# ---- resolve -------------------------------------------------------------------------------------

def resolve(cfg: WalkConfig, labels: dict[str, str] | None = None) -> WalkConfig:
    """The configuration the run will use: every value it chooses filled in, every check that needs
    the robot done. Idempotent; the one place defaults that depend on other fields are chosen.

    Fills: every field with a ``similar`` value (stroke, step height, frequency, the stability
    loop's lengths, times and rates: the built-ins' values scaled to the robot's size,
    :mod:`cpgait.robots.similarity`), ``beta`` (the robot's own default of the gait, its
    ``gait_beta``, else the gait's) and ``switch_beta`` (the beta in force when the new gait
    allows it, else its default), both checked against their gait's range on this robot; on uneven
    terrain ``roughness_mm`` and ``terrain_seed`` (= ``seed``); for a gait with 2 feet or fewer down
    (in MuJoCo) ``load_feedback`` and ``placement_gain_s`` (else 0), ``df_mm``, ``pi_ki`` and
    ``start_ramp_s``; on a slope ``slope_rad``; with MuJoCo
    ``timestep_s`` (the model's) and ``settle_s``, and checks that the control period is a whole
    number of timesteps; with the SSC-32 ``baud``; ``leg_compliance_mm_n`` (0 on the kinematic walker,
    :data:`cpgait.spatial.compliance.MUJOCO_LEG_COMPLIANCE_MM_N` on MuJoCo and SSC-32). ``timestep_s`` / ``settle_s`` are dropped (None)
    for the backends that do not simulate. ``labels``: as for :func:`from_dict`.
    """
    from ..robots import get_robot
    from ..robots.similarity import scaled, size_factor
    from ..temporal.schedule import gait_betas

    with labelled(labels):
        robot = get_robot(cfg.robot)
        check_trace_size(cfg, robot)
        beta, switch_beta = gait_betas(cfg.gait, cfg.beta, robot.n_legs, cfg.switch_to, cfg.switch_beta,
                                       names=(label("beta"), label("switch_beta")), own=dict(robot.gait_beta))
        ch: dict = {"beta": beta, "switch_beta": switch_beta}
        s = size_factor(robot)
        for spec in FIELDS:   # the robot's own: the built-ins' values scaled (cpgait.robots.similarity)
            if spec.similar is not None and getattr(cfg, spec.name) is None:
                builtin = spec.similar(cfg) if callable(spec.similar) else spec.similar
                ch[spec.name] = scaled(builtin, spec.unit, s)
        if cfg.frequency_hz is None:   # the robot's frequency, checked as a given one is at construction
            check_run_size(cfg.duration_s, cfg.control_hz, ch["frequency_hz"])
        from ..gaits import get_gait
        dynamic = get_gait(cfg.gait).is_dynamic(beta, robot.n_legs)   # it balances only by stepping
        if cfg.df_mm is None:   # the feet centred under the centre of mass (a trot's diagonals cross there)
            com = (0.0, 0.0) if robot.model is None else robot.model.com_offset_m
            ch["df_mm"] = (float(f"{1e3 * com[0]:.4g}"), float(f"{1e3 * com[1]:.4g}"))
        if cfg.pi_ki is None and dynamic:   # ... where the centre of pressure of a support line is no static
            ch["pi_ki"] = 0.0                # balance point: the loop's integral off, its feedforward kept
        if cfg.start_ramp_s is None:   # ... so it starts with short steps
            ramp = dynamic and cfg.spatial == "parametric"
            ch["start_ramp_s"] = START_RAMP_CYCLES / ch.get("frequency_hz", cfg.frequency_hz) if ramp else 0.0
        if cfg.load_feedback is None:   # ... its oscillators feel their feet's loads where they are sensed
            from ..temporal.feedback import DYNAMIC_LOAD_FEEDBACK_RAD_S
            on = dynamic and cfg.backend == "mujoco" and cfg.temporal == "acpo"
            ch["load_feedback"] = scaled(DYNAMIC_LOAD_FEEDBACK_RAD_S, "1/s", s) if on else 0.0
        if cfg.placement_gain_s is None:   # ... and a walk that switches to one or starts in one places its
            from ..temporal.feedback import capture_time_s   # feet by the body's velocity where it is sensed
            switch_dynamic = (cfg.switch_to is not None   # (gain: the robot's own pendulum time; docs/gaits.md)
                              and get_gait(cfg.switch_to).is_dynamic(switch_beta, robot.n_legs))
            on = (dynamic or switch_dynamic) and cfg.backend == "mujoco"
            ch["placement_gain_s"] = capture_time_s(robot.stance_height_m) if on else 0.0
        if cfg.terrain == "uneven":
            ch["terrain_seed"] = cfg.seed if cfg.terrain_seed is None else cfg.terrain_seed
            ch["roughness_mm"] = 1e3 * TerrainSpec.roughness_m if cfg.roughness_mm is None else cfg.roughness_mm
        if cfg.terrain == "slope" and cfg.slope_rad is None:
            ch["slope_rad"] = TerrainSpec.slope_rad
        if cfg.backend == "mujoco":
            ch["timestep_s"] = DEFAULT_TIMESTEP_S if cfg.timestep_s is None else cfg.timestep_s
            ch["settle_s"] = DEFAULT_SETTLE_S if cfg.settle_s is None else cfg.settle_s
            _check_substeps(cfg.control_hz, ch["timestep_s"])
        else:
            ch["timestep_s"] = ch["settle_s"] = None
        if cfg.leg_compliance_mm_n is None:   # ideal servos on the kinematic walker; else the model's measured
            from ..spatial.compliance import MUJOCO_LEG_COMPLIANCE_MM_N   # value (SSC-32: until its own is measured;
            measured = (MUJOCO_LEG_COMPLIANCE_MM_N if robot.model is None   # an imported robot's: at its import)
                        else robot.model.leg_compliance_mm_n)
            ch["leg_compliance_mm_n"] = 0.0 if cfg.backend == "kinematic" else measured
        if cfg.backend == "ssc32":
            ch["baud"] = DEFAULT_BAUD if cfg.baud is None else cfg.baud
            if cfg.port is None and cfg.dry_run is None:
                raise CpgaitError(f"{label('backend')} ssc32 needs {label('port')} PORT or {label('dry_run')} FILE")
        if all(getattr(cfg, k) == v for k, v in ch.items()):
            return cfg
        return dataclasses.replace(cfg, **ch)


# ---- plain data and files ------------------------------------------------------------------------

def flatten(d: dict, where: str = "config") -> dict:
    """A sectioned (``{"gait": {"beta": 0.8}}``), flat (``{"beta": 0.8}``) or mixed dict as a flat one.

    A key whose value is a table and that names a section is a section (``robot`` is both a section
    and a field: ``{"robot": "hexapod"}`` is the field). Raises for an unknown key (listing the known
    ones), a field under the wrong section, or a field given twice. An ``extra`` table (the
    hardware / output options of older metrics.json files) is read as fields.
    """
    out: dict = {}

    def put(k, v, sec=None):
        spec = FIELD_BY_NAME.get(k)
        if spec is None:
            inside = f" (in [{sec}])" if sec else ""
            raise CpgaitError(f"{where} key {k!r}{inside} is not a walk parameter; "
                              f"known: {', '.join(parameter_names())}")
        if sec is not None and sec != "extra" and spec.section != sec:
            raise CpgaitError(f"{where} key {k!r} belongs in section [{spec.section}], not [{sec}]")
        if k in out:
            raise CpgaitError(f"{where} key {k!r} is given twice")
        out[k] = v

    for k, v in d.items():
        if isinstance(v, dict) and (k in SECTIONS or k == "extra"):
            for kk, vv in v.items():
                put(kk, vv, k)
        else:
            put(k, v)
    return out


def from_dict(d: dict, labels: dict[str, str] | None = None) -> WalkConfig:
    """Build a config from plain data, sectioned or flat (:func:`flatten`); an unknown key raises
    naming it and listing the known ones. ``labels``: field -> what the user typed (a CLI flag),
    for the messages; the field name otherwise."""
    flat = flatten(d)
    with labelled(labels):
        return WalkConfig(**flat)


def read_config_file(path) -> dict:
    """The flat field values of a config file: a ``metrics.json`` (its ``config``), a JSON file of a
    config, or a TOML file with the sections of :data:`SECTIONS` (or flat keys). Names are checked,
    values are not (:func:`from_dict` does)."""
    import json

    from ..io import read_toml

    p = Path(path)
    what = "config file"
    if p.suffix.lower() == ".toml":
        data = read_toml(p, what)
    else:
        try:
            data = json.loads(p.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise CpgaitError(f"{what} {str(p)!r} does not exist") from None
        except OSError as exc:
            raise CpgaitError(f"{what} {str(p)!r} cannot be read: {exc.strerror}") from None
        except ValueError as exc:
            raise CpgaitError(f"{what} {str(p)!r} is not JSON ({exc}); give a metrics.json or a .toml file") from None
        if isinstance(data, dict) and isinstance(data.get("config"), dict):
            data = data["config"]   # a metrics.json
    if not isinstance(data, dict):
        raise CpgaitError(f"{what} {str(p)!r} holds no configuration table")
    return flatten(data, f"{what} {str(p)!r}")


def load_config(path) -> WalkConfig:
    """The :class:`WalkConfig` of a file (:func:`read_config_file`), validated, not resolved."""
    return from_dict(read_config_file(path))
