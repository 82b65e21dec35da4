"""The force-feedback stability loop of Model 3 (section 5.1, Fig. 11 and 13).

    PCRG (BFP | AC | CC) reference from the planned feet and their reference forces
    measured COP (Eq. 5.1 with the measured foot forces and foot positions)
    error e = COP - reference, in the body frame           [m]
    PI with anti-windup and output limits, one per axis    -> displacement factor DF [m]

Why DF = +PI(COP - reference): DF shifts every foot target by DF in the body frame. With the feet
held by the ground the body, and with it the centre of mass and the COP, moves by -DF relative
to the feet, while the reference (a weighted point of the feet) moves with them by +DF in the
body frame. So e = COP - ref falls by DF: the loop converges with e -> 0, i.e. the COP at the
PCRG reference, well inside the support polygon.

Backends without force sensors (the kinematic walker) are quasi-static: their COP is the centre
of mass projection. The measured COP of a physical robot moves with impacts and with the robot
rocking on a diagonal (in MuJoCo a few mm per step), so it passes a first-order low-pass filter of
time constant ``cop_filter_s`` before the PI (a FlexiForce read-out is filtered the same way).
``df_rate_m_s`` > 0 limits how fast DF may change (a slew-rate limit, as hobby servos impose
anyway): a DF that jumps with the reference throws the body and unloads feet in physics.

**Reference preview** (``ref_window_s`` > 0): the reference the loop tracks is the mean of the
planned PCRG reference over a window of ``ref_window_s`` centred ``ref_lead_s`` ahead (the CPG's
plan: :meth:`cpgait.pipeline.controller.Controller.plan_ahead`). The raw reference jumps at every lift-off and
touch-down (AC / CC of the quadruped at beta 0.85: +-60 mm in y and +-65 mm in x within the 0.6 s in
which the two legs of one side swing one after the other; BFP sweeps to 170 mm), faster than a
slowed-down loop can follow, so the body arrived after the lift-off it was meant for, or shifted
fore and aft between two consecutive swings. The windowed mean keeps the lateral shift towards the
side that stays down (both triangles of a side share it) and averages out the fore-aft jump
between them; the lead makes the body arrive before the lift-off. Measured (MuJoCo Table 2, 30 s,
2 repeats, window 0.5 s, lead 0.15 s, with the leg admittance of :mod:`cpgait.stability.admittance`
on the hexapod): every PCRG raises the mean margin in all seven conditions; without the preview
the quadruped at beta 0.85 lost 0-9 % with AC / CC (the tuning range: ``WalkConfig``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import CpgaitError, check_choice, check_range
from .pi import PIParams, pi_step
from .geometry import PCRG_KINDS, pcrg_reference, pcrg_reference_batch

#: Feedforward schedule by the planned support fraction (support legs / legs): pairs of
#: ``(upper bound of the fraction, multiplier of the feedforward gain)``, first match wins.
#: A minimal support (half the legs or fewer: the hexapod's tripod) gets 3x, any larger support 1x.
#: Measured (MuJoCo Table 2, 30 s and 10 s): the tripod's margin +0 % -> +3 % for every PCRG, every
#: other cell unchanged (no quadruped gait at beta >= 0.75 has half its legs down). Tried and not
#: kept: 3x on a triangle of support (3 legs) also on the quadruped (beta 0.85: -12..-52 %); 0x
#: with all four quadruped legs down (beta 0.85 -1/-4/-3 %, but slope BFP -5 %) or on the hexapod's
#: 5-of-6 support (fails the kinematic walker's hexapod beta 0.8 gain); an x-only integral (+-1 %).
FEEDFORWARD_SCHEDULE = ((0.5, 3.0), (1.0, 1.0))


@dataclass(frozen=True)
class StabilityLoop:
    """PCRG + PI on the displacement factor.

    Attributes:
        kind: ``bfp``, ``ac``, ``cc`` or ``none`` (no control: DF stays at its initial value).
        pi: the PI parameters (gains, limits [m], control period).
    """

    kind: str
    pi: PIParams
    cop_filter_s: float = 0.0
    feedforward: float = 0.0
    df_rate_m_s: float = 0.0
    ref_window_s: float = 0.0
    ref_lead_s: float = 0.0

    #: planned references averaged over the preview window
    PREVIEW_SAMPLES = 11

    def __post_init__(self):
        check_choice("pcrg", self.kind, PCRG_KINDS)
        check_range("cop_filter_s", self.cop_filter_s, lo=0.0)
        check_range("df_rate_m_s", self.df_rate_m_s, lo=0.0)
        check_range("ref_window_s", self.ref_window_s, lo=0.0)
        check_range("ref_lead_s", self.ref_lead_s, lo=0.0)

    @classmethod
    def build(cls, kind: str, kp: float, ki: float, df_limit_m: float, dt: float, df0=(0.0, 0.0),
              cop_filter_s: float = 0.0, feedforward: float = 0.0, df_rate_m_s: float = 0.0,
              ref_window_s: float = 0.0, ref_lead_s: float = 0.0) -> "StabilityLoop":
        """Loop whose DF stays within ``df0 +- df_limit_m`` on each axis."""
        for name, v in (("--pi-gains KP", kp), ("--pi-gains KI", ki)):
            check_range(name, v, lo=0.0)
        check_range("df limit", df_limit_m, lo=0.0, lo_open=True)
        df0 = np.asarray(df0, dtype=float)
        check_range("feedforward", feedforward, 0.0, 2.0)
        return cls(kind, PIParams(kp, ki, tuple(df0 - df_limit_m), tuple(df0 + df_limit_m), dt), cop_filter_s,
                   feedforward, df_rate_m_s, ref_window_s, ref_lead_s)

    def filter_cop(self, cop_f: np.ndarray | None, cop: np.ndarray) -> np.ndarray:
        """One step of the COP low-pass (exact discretisation of a first-order lag); ``None`` starts it."""
        if cop_f is None or self.cop_filter_s <= 0.0:
            return cop
        a = 1.0 - np.exp(-self.pi.dt / self.cop_filter_s)
        return cop_f + a * (cop - cop_f)

    @property
    def active(self) -> bool:
        return self.kind != "none"

    def reference(self, feet_body: np.ndarray, ref_force: np.ndarray) -> np.ndarray:
        """PCRG reference ``(2,)`` [m, body frame] from planned feet ``(N, 3)`` and reference forces ``(N,)``."""
        if not self.active:
            raise CpgaitError("pcrg 'none' has no reference")
        return pcrg_reference(self.kind, feet_body[:, :2], ref_force)

    @property
    def previews(self) -> bool:
        """Whether the loop tracks the previewed reference (module docstring)."""
        return self.active and self.ref_window_s > 0.0

    def preview_horizons(self) -> np.ndarray:
        """Times ahead [s] ``(PREVIEW_SAMPLES,)`` at which the planned reference is averaged."""
        u = np.linspace(-0.5, 0.5, self.PREVIEW_SAMPLES)
        return self.ref_lead_s + self.ref_window_s * u

    def preview_reference(self, feet_body: np.ndarray, ref_force: np.ndarray) -> np.ndarray:
        """Mean PCRG reference ``(2,)`` [m, body frame of the plan] of planned feet ``(M, N, 3)``
        and reference forces ``(M, N)`` (:meth:`cpgait.pipeline.controller.Controller.plan_ahead` at
        :meth:`preview_horizons`)."""
        if not self.active:
            raise CpgaitError("pcrg 'none' has no reference")
        return pcrg_reference_batch(self.kind, feet_body[..., :2], ref_force).mean(axis=0)

    def initial_integral(self, df0) -> np.ndarray:
        """The integral that makes the PI output start at ``df0`` (bumpless start)."""
        ki = np.asarray(self.pi.ki, dtype=float)
        return np.where(ki > 0, np.asarray(df0, dtype=float) / np.where(ki > 0, ki, 1.0), 0.0)

    def feedforward_gain(self, support_fraction: float | None) -> float:
        """The feedforward gain for ``support_fraction`` of the legs in planned support
        (:data:`FEEDFORWARD_SCHEDULE` times ``feedforward``); ``feedforward`` when not given."""
        if support_fraction is None:
            return self.feedforward
        for upper, mult in FEEDFORWARD_SCHEDULE:
            if support_fraction <= upper + 1e-9:
                return mult * self.feedforward
        return 0.0

    def step(self, integral: np.ndarray, cop_body: np.ndarray, ref_body: np.ndarray, df: np.ndarray | None = None,
             com_body: np.ndarray | None = None, support_fraction: float | None = None):
        """One step: returns ``(df (2,) [m], new integral)``.

        The PI acts on error = COP - reference. With ``feedforward`` > 0, the DF that would put the
        planned centre of mass ``com_body`` on the reference, ``com - (ref - df)`` (the reference
        moves with DF), is added, scaled by :meth:`feedforward_gain` of the planned
        ``support_fraction`` (legs in planned support / legs), and the sum clipped to the PI limits.
        With ``df_rate_m_s`` > 0 and the current ``df`` given, the new DF is within
        ``df +- df_rate_m_s * dt`` on each axis.
        """
        u, integral = pi_step(self.pi, integral, np.asarray(cop_body) - np.asarray(ref_body))
        gain = self.feedforward_gain(support_fraction)
        if gain > 0.0 and df is not None and com_body is not None:
            ff = gain * (np.asarray(com_body) - (np.asarray(ref_body) - df))
            lo, hi = np.asarray(self.pi.out_min), np.asarray(self.pi.out_max)
            u = np.minimum(np.maximum(u + ff - 0.5 * (lo + hi), lo), hi)
        if self.df_rate_m_s > 0.0 and df is not None:  # slew-rate limit: DF moves at most rate * dt per step
            step = self.df_rate_m_s * self.pi.dt
            u = np.minimum(np.maximum(u, np.asarray(df) - step), np.asarray(df) + step)
        return u, integral


def measured_cop_world(sensing) -> np.ndarray:
    """Measured centre of pressure ``(2,)`` [m, world]: Eq. 5.1 with measured forces and foot
    positions (the same as :func:`cpgait.stability.geometry.centre_of_pressure`, without its input checks:
    this runs every control step on the backend's own arrays); the COM projection where the
    backend has no force sensing or no foot is loaded."""
    forces = sensing.forces
    if forces is None:
        return sensing.com_world[:2].copy()
    total = float(forces.sum())  # per-step path: the backend's arrays are finite and >= 0
    if total <= 0.0:
        return sensing.com_world[:2].copy()
    return forces @ sensing.feet_world[:, :2] / total


def world_to_body_xy(p_world: np.ndarray, body_pose: np.ndarray) -> np.ndarray:
    """A ground-plane point ``(2,)`` from the world frame into the body frame (yaw and x, y of the pose)."""
    c, s = np.cos(body_pose[5]), np.sin(body_pose[5])
    d = np.asarray(p_world[:2]) - body_pose[:2]
    return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])


def body_to_world_xy(p_body: np.ndarray, body_pose: np.ndarray) -> np.ndarray:
    """Inverse of :func:`world_to_body_xy`."""
    c, s = np.cos(body_pose[5]), np.sin(body_pose[5])
    return np.array([c * p_body[0] - s * p_body[1], s * p_body[0] + c * p_body[1]]) + body_pose[:2]
