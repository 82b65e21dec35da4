"""Parametric foot paths: the spatial subsystem of Model 3 (chapter section 5, shapes of section 3.1).

A foot path maps the companded phase ``c`` in [0, 1) (Eq. 4.1; docs/conventions.md) to a foot
offset from the leg's neutral foot position:

* **support**, ``c`` in [0, 0.5): the foot is on the ground (``z = 0``) and moves backward in a
  straight line at constant speed, from ``x = +stroke/2`` (front) at ``c = 0`` to ``x = -stroke/2``
  at ``c = 0.5``;
* **transfer**, ``c`` in [0.5, 1): the foot returns through the air from ``-stroke/2`` to
  ``+stroke/2``; the shape of this return is the path's ``shape``.

``x`` is along the walking direction, ``z`` up; the path is closed (``c -> 1`` gives ``c = 0``).

Shapes (``SHAPES``), all with maximum height ``step_height_m``:

=============  ==========================================================================
``triangle``   straight up-and-forward to the apex ``(0, h)``, straight down to the front
``rectangle``  straight up at the back, forward at height ``h``, straight down at the front
``rounded``    the rectangle with its two upper corners rounded to ``corner_radius_m``
               (the lower corners are lift-off and touch-down and stay on the support line)
``bezier``     a smooth swing that lifts and lands vertically: quintic Hermite profile in
               ``x`` (horizontal foot velocity *relative to the ground* zero at lift-off and
               touch-down), ``h * (1 - |1 - 2 s|^3)`` in ``z``
=============  ==========================================================================

The three polygonal shapes are traversed at constant speed along their arc length (so the
transfer velocity jumps at the corners, as the chapter's shapes do).

**Ground-relative velocity of the bezier swing.** The support foot is still in the world; in the
body frame it moves backward at the body speed. "Zero velocity relative to the ground" at the
transfer's ends therefore means that the *body-frame* foot velocity, in time, equals the support
velocity there. The companding of Eq. 4.1 makes ``c`` advance at ``f / (2 beta)`` in support and at
``f / (2 (1 - beta))`` in transfer, so with the transfer progress ``s = 2 (c - 0.5)`` and the
normalised stroke coordinate ``xi = x / stroke`` the matching condition is

    d xi / d s = -(1 - beta) / beta     at s = 0 and s = 1,

together with zero second derivatives of ``x`` (zero horizontal world acceleration, since the
support foot does not accelerate). It depends on the support factor ``beta``, which is why
:func:`foot_offset` takes ``beta`` (default 0.5, where the condition reduces to continuity of
``dx/dc``). The bezier foot overshoots the stroke slightly near the ends (it keeps moving
backward for a moment after lift-off): :func:`max_reach` gives the extent.

**Height profile of the bezier swing: vertical lift-off and touch-down.** With the horizontal
world velocity zero at the transfer's ends, the foot leaves and meets the ground vertically, at
``dz/ds = 2 n h`` (``n`` = :data:`BEZIER_LIFT_EXPONENT` = 3: 6 h per transfer; 30 mm over the
crawl's 0.5 s transfer is 0.36 m/s, over beta 0.85's 0.3 s 0.6 m/s, which the HS-485HB's
5.8 rad/s reaches only after its first control period), and is ``1 - 0.9^3`` = 27 % of the step
height up after 5 % of the transfer. The earlier profile ``64 s^3 (1 - s)^3`` (zero vertical
velocity at the ends, 0.7 % of the height at 5 %) stayed within the 1.5-3 mm by which the loaded
robot sinks for the first and last 11 % of every transfer, so the foot scuffed at both ends
(MuJoCo, issue 12: 21-34 % of the transfer time loaded). Measured (MuJoCo, 20 s, with the servo
compliance feedforward of :mod:`cpgait.spatial.compliance`) on the crawl (beta 0.75), beta 0.85 and
the hexapod tripod, each with no loop, BFP, AC and CC: loaded transfer time 0-0.7 %; ``n`` = 2
also gives <= 1.2 % but leaves feet in planned support unloaded 5.2 points above statics at beta
0.85 with AC; ``n`` = 4 passes too, at about 1.6 times the servo work of ``n`` = 3 (the servo's
speed limit and damping).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..companding import SUPPORT_END
from ..errors import CpgaitError, check_choice, check_finite, check_positive, check_range, check_shape

SHAPES: tuple[str, ...] = ("triangle", "rectangle", "rounded", "bezier")
"""The foot-path shapes :class:`FootPath` knows."""



@dataclass(frozen=True)
class FootPath:
    """One leg's foot path in its stroke plane.

    Attributes
    ----------
    shape : str
        One of :data:`SHAPES`.
    stroke_m : float
        Length of the support line [m], > 0.
    step_height_m : float
        Maximum foot height during transfer [m], > 0.
    corner_radius_m : float or None
        Radius of the rounded shape's two upper corners [m], in (0, min(step_height_m,
        stroke_m / 2)]. ``None`` for ``rounded`` means a quarter of ``min(step_height_m, stroke_m)``;
        it must be ``None`` for the other shapes.
    """

    shape: str
    stroke_m: float
    step_height_m: float
    corner_radius_m: float | None = None

    def __post_init__(self) -> None:
        check_choice("shape", self.shape, SHAPES)
        object.__setattr__(self, "stroke_m", check_positive("stroke_m", self.stroke_m))
        object.__setattr__(self, "step_height_m", check_positive("step_height_m", self.step_height_m))
        if self.shape == "rounded":
            if self.corner_radius_m is None:
                r = 0.25 * min(self.step_height_m, self.stroke_m)
            else:
                r = check_range("corner_radius_m", self.corner_radius_m,
                                lo=0.0, hi=min(self.step_height_m, self.stroke_m / 2), lo_open=True)
            object.__setattr__(self, "corner_radius_m", r)
        elif self.corner_radius_m is not None:
            raise CpgaitError(
                f"corner_radius_m = {self.corner_radius_m!r} is only allowed for shape 'rounded', "
                f"not {self.shape!r}; leave it None")


# --------------------------------------------------------------------------- shapes of the transfer
def _polyline_transfer(s: np.ndarray, path: FootPath) -> tuple[np.ndarray, np.ndarray]:
    """x, z [m] of the triangle / rectangle / rounded transfer at progress ``s`` in [0, 1], by arc length."""
    half, h = path.stroke_m / 2, path.step_height_m
    if path.shape == "triangle":
        # two straight legs of equal length: back corner -> apex (0, h) -> front corner
        x = -half + path.stroke_m * s
        z = h * (1.0 - np.abs(2.0 * s - 1.0))
        return x, z
    r = path.corner_radius_m if path.shape == "rounded" else 0.0
    arc = 0.5 * math.pi * r
    lengths = np.array([h - r, arc, path.stroke_m - 2 * r, arc, h - r])
    ends = np.cumsum(lengths)
    sigma = s * ends[-1]
    x = np.empty_like(sigma)
    z = np.empty_like(sigma)
    seg = np.searchsorted(ends, sigma, side="left").clip(0, 4)
    local = sigma - np.concatenate(([0.0], ends[:-1]))[seg]
    # 0: up at the back
    m = seg == 0
    x[m], z[m] = -half, local[m]
    # 1: back upper corner, centre (-half + r, h - r), angle from pi to pi/2
    m = seg == 1
    ang = math.pi - local[m] / r if r > 0 else np.zeros(np.count_nonzero(m))
    x[m], z[m] = -half + r + r * np.cos(ang), h - r + r * np.sin(ang)
    # 2: forward at height h
    m = seg == 2
    x[m], z[m] = -half + r + local[m], h
    # 3: front upper corner, centre (half - r, h - r), angle from pi/2 to 0
    m = seg == 3
    ang = 0.5 * math.pi - local[m] / r if r > 0 else np.zeros(np.count_nonzero(m))
    x[m], z[m] = half - r + r * np.cos(ang), h - r + r * np.sin(ang)
    # 4: down at the front
    m = seg == 4
    x[m], z[m] = half, h - r - local[m]
    return x, z


def _bezier_xi(s: np.ndarray, beta: float) -> np.ndarray:
    """Normalised stroke coordinate xi = x / stroke of the bezier swing at progress ``s`` in [0, 1].

    Quintic Hermite from xi = -1/2 to +1/2 with end slopes ``-(1 - beta) / beta`` and zero
    end curvature (module docstring).
    """
    k = -(1.0 - beta) / beta
    s2, s3 = s * s, s * s * s
    s4, s5 = s3 * s, s3 * s2
    h00 = 1 - 10 * s3 + 15 * s4 - 6 * s5
    h10 = s - 6 * s3 + 8 * s4 - 3 * s5
    h01 = 10 * s3 - 15 * s4 + 6 * s5
    h11 = -4 * s3 + 7 * s4 - 3 * s5
    return -0.5 * h00 + 0.5 * h01 + k * (h10 + h11)


BEZIER_LIFT_EXPONENT: float = 3.0
"""Exponent ``n`` of the bezier's height profile ``1 - |1 - 2 s|^n`` (module docstring)."""


def _bezier_z(s: np.ndarray) -> np.ndarray:
    """Normalised height z / step_height of the bezier swing at progress ``s`` in [0, 1]:
    ``1 - |1 - 2 s|^n``, n = :data:`BEZIER_LIFT_EXPONENT` (module docstring)."""
    return 1.0 - np.abs(1.0 - 2.0 * s) ** BEZIER_LIFT_EXPONENT


def _stroke_and_height(path: FootPath, cphase, beta: float) -> tuple[np.ndarray, np.ndarray]:
    """x, z [m] of the path at ``cphase`` (any shape), the core of :func:`foot_offset`."""
    c = np.mod(np.asarray(cphase, dtype=float), 1.0)
    x = np.empty_like(c)
    z = np.zeros_like(c)
    sup = c < SUPPORT_END
    x[sup] = path.stroke_m * (0.5 - c[sup] / SUPPORT_END)
    tr = ~sup
    s = (c[tr] - SUPPORT_END) / (1.0 - SUPPORT_END)
    if path.shape == "bezier":
        x[tr] = path.stroke_m * _bezier_xi(s, beta)
        z[tr] = path.step_height_m * _bezier_z(s)
    else:
        x[tr], z[tr] = _polyline_transfer(s, path)
    return x, z


def _check_cphase(cphase) -> np.ndarray:
    c = np.asarray(cphase, dtype=float)
    check_finite("cphase", c)
    return c


def foot_offset(path: FootPath, cphase, beta: float = 0.5) -> np.ndarray:
    """Foot offset from the neutral foot position along the path (section 3.1 shapes, section 5).

    Parameters
    ----------
    path : FootPath
    cphase : array_like, shape (...)
        Companded phase (Eq. 4.1); any real value, taken modulo 1.
    beta : float
        Support factor in (0, 1); used by the ``bezier`` shape only, to make its end velocity
        match the support velocity in time (module docstring).

    Returns
    -------
    ndarray, shape (..., 3) [m]
        ``(x, 0, z)``: x along the walking direction (+stroke/2 front), z up from the ground.
    """
    c = _check_cphase(cphase)
    beta = check_range("beta", beta, 0.0, 1.0, lo_open=True, hi_open=True)
    x, z = _stroke_and_height(path, c, beta)
    return np.stack([x, np.zeros_like(x), z], axis=-1)


def max_reach(path: FootPath, beta: float = 0.5, samples: int = 4001) -> float:
    """Largest ``|x|`` [m] the path reaches (stroke/2 except for the bezier's small overshoot)."""
    c = np.linspace(0.0, 1.0, samples, endpoint=False)
    x, _ = _stroke_and_height(path, c, check_range("beta", beta, 0.0, 1.0, lo_open=True, hi_open=True))
    return float(np.max(np.abs(x)))


def support_speed(path: FootPath, frequency_hz: float, beta: float) -> float:
    """Body speed [m/s] the path gives: ``stroke * frequency / beta``.

    The support phase lasts a fraction ``beta`` of a cycle of ``frequency_hz`` and sweeps one stroke.
    """
    f = check_positive("frequency_hz", frequency_hz)
    b = check_range("beta", beta, 0.0, 1.0, lo_open=True, hi_open=True)
    return path.stroke_m * f / b


# --------------------------------------------------------------------------- body-frame targets
def _arc_map(xi: np.ndarray, neutral_xy: np.ndarray, stroke: float, turn: np.ndarray,
             rho: float) -> np.ndarray:
    """Horizontal body-frame foot position [m] at normalised stroke coordinate ``xi``.

    The ground moves in the body frame by the rigid motion of the turning model (see
    :func:`foot_targets_body`): rotation by ``alpha = theta * xi`` about the instantaneous centre
    ``(0, R)``, ``R = d / theta``, written without dividing by ``theta`` so that ``turn = 0`` is exact.

    xi : (..., n_legs); neutral_xy : (n_legs, 2); turn : (..., 1) -> (..., n_legs, 2)
    """
    d = (1.0 - np.abs(turn)) * stroke           # body-origin travel per support phase [m]
    theta = turn * stroke / rho                 # body yaw per support phase [rad]
    alpha = theta * xi
    ca, sa = np.cos(alpha), np.sin(alpha)
    # sin(a)/a and (1 - cos a)/a, stable at a -> 0
    sinc = np.sinc(alpha / np.pi)
    half = np.sinc(alpha / (2 * np.pi))
    omc = 0.5 * alpha * half * half
    tx = d * xi * sinc
    ty = d * xi * omc
    nx, ny = neutral_xy[:, 0], neutral_xy[:, 1]
    px = ca * nx - sa * ny + tx
    py = sa * nx + ca * ny + ty
    return np.stack([px, py], axis=-1)


def foot_targets_body(path: FootPath, cphase, neutral_body, df_xy=None, turn_rate=0.0,
                      beta: float = 0.5) -> np.ndarray:
    """Foot targets of every leg in the body frame, with the displacement factor (section 4.1).

    Parameters
    ----------
    path : FootPath
        The same path for every leg.
    cphase : array_like, shape (..., n_legs) or (..., 1)
        Companded phase of each leg (Eq. 4.1), or one for every leg (the path is computed once).
    neutral_body : array_like, shape (n_legs, 3) [m]
        Neutral foot positions in the body frame; ``z`` is the ground height in the body frame
        (minus the stance height).
    df_xy : array_like, shape (..., 2) [m], optional
        Displacement factor: one offset in the plane of locomotion added to every foot target
        (chapter section 4.1; the PI loop of section 5 moves it). Broadcast against ``cphase[..., 0]``.
    turn_rate : float or array_like, shape (...), in [-1, 1]
        Turning. 0 walks straight along body x. Otherwise, over one support phase the body yaws by
        ``theta = turn_rate * stroke / rho`` (``rho`` = the largest horizontal distance of a
        neutral foot from the body origin) while its origin travels ``(1 - |turn_rate|) * stroke``
        along a circle; positive turns left (counter-clockwise seen from above). The instantaneous
        centre of rotation is ``(0, (1 - |turn_rate|) * rho / turn_rate)`` in the body frame, and
        every support foot moves on a circle about it, through its neutral position at mid-support
        (``turn_rate = +-1`` turns on the spot). Each foot's support arc is at most one stroke long.
        The transfer follows the same arc backward, lifted by the shape's height profile.
    beta : float
        Support factor, used by the ``bezier`` shape (see :func:`foot_offset`).

    Returns
    -------
    ndarray, shape (..., n_legs, 3) [m]
        Foot targets in the body frame.
    """
    c = _check_cphase(cphase)
    if c.ndim < 1:
        raise CpgaitError(f"cphase has shape {c.shape}; expected (..., n_legs)")
    neutral = np.asarray(neutral_body, dtype=float)
    if neutral.ndim != 2 or neutral.shape[1] != 3 or c.shape[-1] not in (1, neutral.shape[0]):
        raise CpgaitError(f"neutral_body has shape {neutral.shape}; expected (n_legs, 3) = ({c.shape[-1]}, 3)")
    check_finite("neutral_body", neutral)
    beta = check_range("beta", beta, 0.0, 1.0, lo_open=True, hi_open=True)
    turn = np.asarray(turn_rate, dtype=float)
    check_finite("turn_rate", turn)
    if turn.size and (turn.min() < -1.0 or turn.max() > 1.0):
        bad = turn.min() if turn.min() < -1.0 else turn.max()
        raise CpgaitError(f"turn_rate = {bad:g} is outside the allowed range [-1, 1]")
    try:
        turn = np.broadcast_to(turn, c.shape[:-1])[..., None]
    except ValueError:
        raise CpgaitError(f"turn_rate has shape {np.shape(turn_rate)}; expected a scalar or "
                          f"{c.shape[:-1]} (cphase without its leg axis)") from None

    x, z = _stroke_and_height(path, c, beta)
    xi = x / path.stroke_m
    rho = float(np.max(np.hypot(neutral[:, 0], neutral[:, 1])))
    if rho <= 0.0 and np.any(turn != 0.0):
        raise CpgaitError("neutral_body puts every foot at the body origin; turning needs a radius > 0")
    xy = _arc_map(xi, neutral[:, :2], path.stroke_m, turn, rho if rho > 0 else 1.0)
    if df_xy is not None:
        df = np.asarray(df_xy, dtype=float)
        check_shape("df_xy", df, (2,))
        check_finite("df_xy", df)
        xy = xy + df[..., None, :]
    out = np.empty(xy.shape[:-1] + (3,))
    out[..., :2] = xy
    out[..., 2] = neutral[:, 2] + z
    return out
