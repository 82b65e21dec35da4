"""The full configuration of a walk: every parameter of every stage, validated in one place.

A :class:`WalkConfig` is what ``cpgait walk`` builds from its flags, what ``metrics.json`` stores
under ``config``, and what a sweep grid varies (its field names are the grid keys).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from ..errors import CpgaitError, check_choice, check_finite, check_positive, check_range
from ..stability.geometry import PCRG_KINDS
from ..temporal.sources import SOURCE_KINDS

BACKENDS = ("kinematic", "mujoco", "ssc32")
SPATIAL = ("parametric", "ffnn")


@dataclass(frozen=True)
class WalkConfig:
    """Everything a walk needs. Units in the names; see ``cpgait walk --help`` for each flag.

    Temporal: ``gait``, ``beta`` (None = the gait's default), ``frequency_hz``, ``temporal``
    (source kind), ``topology``, ``coupling``, ``normalise``, ``ctrnn_file``; an optional gait switch
    ``switch_to`` / ``switch_at_s`` / ``switch_beta`` / ``transition_s``.
    Spatial: ``shape``, ``stroke_mm``, ``step_height_mm``, ``df_mm`` (x, y), ``turn_rate``.
    Run: ``robot`` (name or TOML path), ``duration_s``, ``control_hz``, ``backend``, ``seed``,
    ``force_slope`` (reference-force ramps, companded phase units).
    Physics (MuJoCo backend): ``terrain`` (flat | uneven | slope), ``roughness_mm`` and
    ``terrain_seed`` (uneven; the seed defaults to ``seed``), ``slope_rad`` (slope, rising along +x),
    ``payload`` ("KG@X_MM,Y_MM", a mass fixed on the body), ``timestep_s`` (None = the model's 2 ms).
    Stability loop (section 5.1): ``pcrg`` (bfp | ac | cc | none), ``pi_kp`` [1], ``pi_ki`` [1/s],
    ``df_limit_mm`` (the PI output limit around the initial DF on each axis), ``cop_filter_s``
    (time constant of the measured COP's low-pass filter), ``feedforward`` (share of the DF that
    puts the planned COM on the reference, added to the PI), ``df_rate_mm_s`` (DF slew-rate limit,
    0 = none), ``ref_window_s`` / ``ref_lead_s`` (the loop tracks the planned reference averaged
    over a window of that length centred that far ahead; window 0 = the current reference; see
    :mod:`cpgait.stability.loop`), ``force_ki_mm_ns`` (integral gain of the leg admittance [mm of
    foot height per N of internal force error per s], 0 = off), ``force_limit_mm`` (bound of each
    foot's offset), ``force_decay_s`` (time constant of its return to 0 in transfer),
    ``force_min_feet`` (fewest planned-support feet at which it acts; see
    :mod:`cpgait.stability.admittance`). Preview and admittance act only with a loop (``pcrg`` not
    none); the admittance needs measured forces (MuJoCo).
    Preview defaults (window 0.5 s, lead 0.15 s), MuJoCo Table 2 (30 s): every cell above no
    control for windows 0.4-0.5 s at leads 0.15-0.2 s and for leads 0.125-0.2 s at 0.5 s; the
    quadruped at beta 0.85 with AC / CC is the narrow cell (-4 %..+3 %: lead 0.1 s -4 %, 0.25 s
    -0.4 %, window 0.55-0.6 s -2 %). Leads of 0.2 s and more cut the kinematic walker's gain (the
    hexapod at beta 0.8, AC: +1.7 mm without preview, +1.1 at lead 0.15 s, +0.9 at 0.2 s).
    Admittance defaults (0.5 mm/(N s), 15 mm, 0.05 s, 5 feet): the hexapod on uneven ground
    -2..-5 % -> +13..+17 % (2 mm/(N s): +25 %, but the flat hexapod at beta 0.8 -1 %; 5: -5 %).
    Loop defaults (kp 0, ki 0.05 1/s, filter 0.2 s, feedforward 0.1, 80 mm/s), tuned on both robots
    in MuJoCo and on the kinematic walker (the figures below at 100 Hz, before the preview): the
    measured COP itself is smooth (quadruped beta 0.85: median change 1.7 mm per step, 7 mm from
    the COM), but the BFP/AC/CC references jump or swing (+-150 mm laterally for BFP on the crawl,
    where reference-force ramps overlap three-leg support) and a fast sway unloads the feet of
    the position-servoed legs, so a fast PI (the old 0.5, 4) cut the MuJoCo margin by 10-60 %. A slow integral plus a small planned-COM feedforward,
    with DF slewing at most 80 mm/s (hobby-servo-like), keeps every Table 2 MuJoCo margin within
    about -15 %..+15 % of no control and still raises the kinematic walker's margin; larger
    feedforward (0.3-0.6) helps the quadruped crawl (beta 0.75, +25 % for BFP) but costs the
    quadruped at beta 0.85 15-40 % (lateral sway during the short four-leg phase unloads feet).
    ki 0.05 (was 0.15): 30 s MuJoCo Table 2 worst change -8 % (was -17 %); the quadruped at beta
    0.85 loses 0-5 % with any loop (its static-DF landscape is chaotic: +-10 mm of DF moves its
    margin by -15..+2 %), the hexapod tripod gains only with feedforward >= 0.2, which costs the
    quadruped; ki 0.03 / ff 0.03 (worst -3 %) leaves the kinematic walker's gain below 1 mm.
    The feedforward is scheduled by the planned support fraction
    (:data:`cpgait.stability.loop.FEEDFORWARD_SCHEDULE`): 3x on half the legs or fewer (the hexapod
    tripod: 0 % -> +3 % for every PCRG), 1x otherwise.
    """

    robot: str = "quadruped"
    gait: str = "wave"
    beta: float | None = None
    frequency_hz: float = 0.5
    temporal: str = "acpo"
    topology: str = "all"
    coupling: float = 4.0
    normalise: bool = False
    ctrnn_file: str | None = None
    switch_to: str | None = None
    switch_at_s: float | None = None
    switch_beta: float | None = None
    transition_s: float = 0.0
    shape: str = "bezier"
    stroke_mm: float = 60.0
    step_height_mm: float = 30.0
    df_mm: tuple[float, float] = (0.0, 0.0)
    turn_rate: float = 0.0
    duration_s: float = 10.0
    control_hz: float = 50.0
    backend: str = "kinematic"
    seed: int = 0
    force_slope: float = 0.1
    terrain: str = "flat"
    roughness_mm: float | None = None
    terrain_seed: int | None = None
    slope_rad: float | None = None
    payload: str | None = None
    timestep_s: float | None = None
    pcrg: str = "none"
    pi_kp: float = 0.0
    pi_ki: float = 0.05
    df_limit_mm: float = 30.0
    cop_filter_s: float = 0.2
    feedforward: float = 0.1
    df_rate_mm_s: float = 80.0
    ref_window_s: float = 0.5
    ref_lead_s: float = 0.15
    force_ki_mm_ns: float = 0.5
    force_limit_mm: float = 15.0
    force_decay_s: float = 0.05
    force_min_feet: int = 5
    spatial: str = "parametric"
    weights_file: str | None = None
    mode: float | None = None
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        check_positive("frequency_hz", self.frequency_hz)
        check_positive("duration_s", self.duration_s)
        check_positive("control_hz", self.control_hz)
        check_positive("stroke_mm", self.stroke_mm)
        check_positive("step_height_mm", self.step_height_mm)
        check_positive("coupling", self.coupling)
        check_range("turn_rate", self.turn_rate, -1.0, 1.0)
        check_range("transition_s", self.transition_s, lo=0.0)
        check_range("force_slope", self.force_slope, 0.0, 0.25)
        if self.beta is not None:
            check_range("beta", self.beta, 0.0, 1.0, lo_open=True, hi_open=True)
        if len(self.df_mm) != 2:
            raise CpgaitError(f"df_mm = {self.df_mm!r} must be two numbers (x, y)")
        check_finite("df_mm", self.df_mm)
        object.__setattr__(self, "df_mm", (float(self.df_mm[0]), float(self.df_mm[1])))
        check_choice("backend", self.backend, BACKENDS)
        check_choice("temporal source", self.temporal, SOURCE_KINDS)
        check_choice("topology", self.topology, ("all", "ladder"))
        check_choice("pcrg", self.pcrg, PCRG_KINDS)
        from ..terrain import make_terrain, parse_payload  # numpy-only specs: validate here, before any run
        make_terrain(self.terrain, roughness_mm=self.roughness_mm, terrain_seed=self.terrain_seed,
                     slope_rad=self.slope_rad)
        if self.payload is not None:
            parse_payload(self.payload)
        if self.timestep_s is not None:
            check_range("timestep_s", self.timestep_s, 1e-5, 0.02)
        if self.backend != "mujoco" and (self.terrain != "flat" or self.payload is not None):
            raise CpgaitError(f"terrain {self.terrain!r} / payload need the physics backend (--backend mujoco), "
                              f"not {self.backend!r}")
        check_range("pi_kp", self.pi_kp, lo=0.0)
        check_range("pi_ki", self.pi_ki, lo=0.0)
        check_positive("df_limit_mm", self.df_limit_mm)
        check_range("cop_filter_s", self.cop_filter_s, lo=0.0)
        check_range("feedforward", self.feedforward, 0.0, 2.0)
        check_range("df_rate_mm_s", self.df_rate_mm_s, lo=0.0)
        check_range("ref_window_s", self.ref_window_s, 0.0, 10.0)
        check_range("ref_lead_s", self.ref_lead_s, 0.0, 10.0)
        check_range("force_ki_mm_ns", self.force_ki_mm_ns, lo=0.0)
        check_range("force_limit_mm", self.force_limit_mm, 0.0, 50.0)
        check_positive("force_decay_s", self.force_decay_s)
        if int(self.force_min_feet) != self.force_min_feet or self.force_min_feet < 4:
            raise CpgaitError(f"force_min_feet = {self.force_min_feet!r} must be an integer >= 4")
        check_choice("spatial", self.spatial, SPATIAL)
        if (self.spatial == "ffnn") != (self.weights_file is not None):
            raise CpgaitError("spatial = 'ffnn' and weights_file (--spatial ffnn, --weights FILE.npz) go together")
        if self.mode is not None:
            if self.spatial != "ffnn":
                raise CpgaitError("mode (--mode) is the FFNN's shape input; it needs --spatial ffnn")
            check_finite("mode", self.mode)
        if self.duration_s * self.control_hz < 2:
            raise CpgaitError(f"duration_s = {self.duration_s:g} at control_hz = {self.control_hz:g} gives fewer than 2 steps")
        if (self.switch_to is None) != (self.switch_at_s is None):
            raise CpgaitError("switch_to and switch_at_s (--switch-to, --switch-at) must be given together")
        if self.switch_at_s is not None:
            check_range("switch_at_s", self.switch_at_s, 0.0, self.duration_s)
        if int(self.seed) != self.seed:
            raise CpgaitError(f"seed = {self.seed!r} must be an integer")

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return 1.0 / self.control_hz

    def to_dict(self) -> dict:
        """Plain-data form (for ``metrics.json`` and results stores)."""
        d = dataclasses.asdict(self)
        d["df_mm"] = list(self.df_mm)
        return d

    def replace(self, **changes) -> "WalkConfig":
        """A validated copy with ``changes`` (unknown keys raise, naming them)."""
        return from_dict({**self.to_dict(), **changes})


def parameter_names() -> tuple[str, ...]:
    """Every field of :class:`WalkConfig` (the keys a sweep grid may vary)."""
    return tuple(f.name for f in dataclasses.fields(WalkConfig) if f.name != "extra")


def from_dict(d: dict) -> WalkConfig:
    """Build a config from plain data; an unknown key raises naming it and listing the known ones."""
    known = {f.name for f in dataclasses.fields(WalkConfig)}
    unknown = [k for k in d if k not in known]
    if unknown:
        raise CpgaitError(f"{unknown[0]!r} is not a walk parameter; known: {', '.join(parameter_names())}")
    d = dict(d)
    if "df_mm" in d and d["df_mm"] is not None:
        d["df_mm"] = tuple(d["df_mm"])
    return WalkConfig(**d)
