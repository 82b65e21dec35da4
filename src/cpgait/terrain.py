"""Terrains and payloads of a physics run (numpy only; :mod:`cpgait.robots.mjcf` turns them into MJCF).

Terrains (``--terrain``):

* ``flat``: the plane z = 0.
* ``uneven``: a height field over a square ``size_m`` wide centred on the start, heights drawn
  i.i.d. uniform in ``[0, roughness_m]`` at grid points ``cell_m`` apart (``--roughness-mm``,
  ``--terrain-seed``), the triangulated surface between them as MuJoCo's ``hfield`` renders it,
  on a base :data:`FIELD_BASE_M` deep (a soft foot that sinks into it must not reach its bottom
  face, which pushes down). A walk's field is wide enough for its planned distance
  (:func:`field_size_m`). A disc of radius ``start_flat_m`` around the start (the robot's neutral
  footprint) is flat at height 0 so every run starts on level ground; outside the field the ground
  is the plane z = 0.
* ``slope``: a plane through the origin rising by ``slope_rad`` in the walking direction (+x):
  ``z = x tan(slope_rad)``.

Payload (``--payload KG@X_MM,Y_MM``): a mass fixed on the top of the body at body-frame
``(x, y)``, the chapter's "uneven weight" case.
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass

import numpy as np

from .errors import CpgaitError, check_choice, check_positive, check_range

TERRAINS = ("flat", "uneven", "slope")
MAX_SLOPE_RAD = 0.5
MAX_ROUGHNESS_M = 0.1
#: [m] depth of the height field's base below z = 0: deeper than any foot sinks into the ground (a
#: 10 mm base let Menagerie's Go2, whose soft feet sink ~18 mm, through its bottom face: 4 kN on a
#: foot, the trot stalled at 0.3 x plan on 2 mm of roughness).
FIELD_BASE_M = 0.1
#: [m] the side of a walk's height field: at least this, more for a longer walk (:func:`field_size_m`).
MIN_FIELD_SIZE_M = 6.0
#: [m] the side of the largest height field (1000 cells of the default 40 mm).
MAX_FIELD_SIZE_M = 40.0
#: [m] the field reaches this far beyond the planned walk on every side.
FIELD_MARGIN_M = 1.0


def field_size_m(distance_m: float) -> float:
    """The side [m] of a height field centred on the start that holds a walk of ``distance_m`` [m]
    (its planned distance) with :data:`FIELD_MARGIN_M` to spare, in [MIN_FIELD_SIZE_M,
    MAX_FIELD_SIZE_M]; a longer walk leaves the field onto the plane (a warning says when)."""
    need = 2.0 * (abs(float(distance_m)) + FIELD_MARGIN_M)
    if need > MAX_FIELD_SIZE_M:
        warnings.warn(f"the walk plans {distance_m:.1f} m; the uneven ground's field is {MAX_FIELD_SIZE_M:g} m wide "
                      f"at most, so the walk leaves it onto flat ground after {MAX_FIELD_SIZE_M / 2 - FIELD_MARGIN_M:g} m",
                      stacklevel=3)
    return min(max(need, MIN_FIELD_SIZE_M), MAX_FIELD_SIZE_M)


@dataclass(frozen=True)
class TerrainSpec:
    """The ground of a physics run (module docstring). Lengths [m], angles [rad].

    ``kind``: one of :data:`TERRAINS`; ``roughness_m`` in [0, 0.1] and ``seed`` (uneven);
    ``slope_rad`` in [-0.5, 0.5] (slope, positive rises along +x); ``cell_m`` grid spacing and
    ``size_m`` side of the height field; ``start_flat_m`` radius of the flat start patch.
    """

    kind: str = "flat"
    roughness_m: float = 0.01
    seed: int = 0
    slope_rad: float = 0.02
    cell_m: float = 0.04
    size_m: float = 6.0
    start_flat_m: float = 0.35

    def __post_init__(self):
        check_choice("terrain", self.kind, TERRAINS)
        object.__setattr__(self, "roughness_m", check_range("roughness_m", self.roughness_m, 0.0, MAX_ROUGHNESS_M))
        object.__setattr__(self, "slope_rad", check_range("slope_rad", self.slope_rad, -MAX_SLOPE_RAD, MAX_SLOPE_RAD))
        object.__setattr__(self, "cell_m", check_range("cell_m", self.cell_m, 0.005, 1.0))
        object.__setattr__(self, "size_m", check_range("size_m", self.size_m, 0.5, 100.0))
        object.__setattr__(self, "start_flat_m", check_range("start_flat_m", self.start_flat_m, 0.0, self.size_m / 2))
        try:
            seed = int(self.seed)
        except (TypeError, ValueError):
            raise CpgaitError(f"terrain_seed = {self.seed!r} is not an integer") from None
        if seed != self.seed or seed < 0:
            raise CpgaitError(f"terrain_seed = {self.seed!r} must be a non-negative integer")
        object.__setattr__(self, "seed", seed)
        if self.grid_points > 1001:
            raise CpgaitError(f"terrain size_m / cell_m = {self.size_m / self.cell_m:g} cells is too fine; "
                              f"at most 1000 per side are allowed")

    @property
    def grid_points(self) -> int:
        """Points per side of the height field (odd, so one sits on the origin)."""
        n = int(round(self.size_m / self.cell_m))
        return n + 1 if n % 2 == 0 else n + 2

    def heights(self) -> np.ndarray:
        """Height-field samples ``(n, n)`` [m], row = y (from -size/2), column = x; uneven terrain only."""
        if self.kind != "uneven":
            raise CpgaitError(f"terrain {self.kind!r} has no height field")
        n = self.grid_points
        rng = np.random.default_rng(self.seed)
        h = rng.uniform(0.0, self.roughness_m, size=(n, n))
        c = self.grid_coords()
        xx, yy = np.meshgrid(c, c)
        h[np.hypot(xx, yy) <= self.start_flat_m] = 0.0
        return h

    def grid_coords(self) -> np.ndarray:
        """Coordinates ``(n,)`` [m] of the grid lines (the same along x and y)."""
        n = self.grid_points
        half = (n - 1) * self.cell_m / 2
        return np.linspace(-half, half, n)

    def height_at(self, xy) -> np.ndarray:
        """Ground height ``(...)`` [m] under points ``(..., 2)`` [m, world]. Uneven: bilinear between the
        grid samples (exact at grid points; MuJoCo triangulates the cells, which differs inside a cell
        by up to about a third of ``roughness_m``)."""
        p = np.asarray(xy, dtype=float)
        if self.kind == "flat":
            return np.zeros(p.shape[:-1])
        if self.kind == "slope":
            return p[..., 0] * math.tan(self.slope_rad)
        h = self.heights()
        c = self.grid_coords()
        u = np.clip((p[..., 0] - c[0]) / self.cell_m, 0, len(c) - 1 - 1e-9)
        v = np.clip((p[..., 1] - c[0]) / self.cell_m, 0, len(c) - 1 - 1e-9)
        i, j = np.floor(v).astype(int), np.floor(u).astype(int)
        fu, fv = u - j, v - i
        out = (h[i, j] * (1 - fu) * (1 - fv) + h[i, j + 1] * fu * (1 - fv)
               + h[i + 1, j] * (1 - fu) * fv + h[i + 1, j + 1] * fu * fv)
        inside = (np.abs(p[..., 0]) <= c[-1]) & (np.abs(p[..., 1]) <= c[-1])
        return np.where(inside, out, 0.0)

    def describe(self) -> str:
        if self.kind == "uneven":
            return f"uneven (roughness {1e3 * self.roughness_m:g} mm, seed {self.seed})"
        if self.kind == "slope":
            return f"slope ({self.slope_rad:g} rad)"
        return "flat"


def make_terrain(kind: str = "flat", *, roughness_mm: float | None = None, terrain_seed: int | None = None,
                 slope_rad: float | None = None, distance_m: float | None = None) -> TerrainSpec:
    """A :class:`TerrainSpec` from the CLI's values (None = default); options of another terrain kind
    raise. ``distance_m`` [m]: the walk's planned distance, which sizes an uneven field
    (:func:`field_size_m`; None: the default size)."""
    check_choice("terrain", kind, TERRAINS)
    if kind != "uneven" and (roughness_mm is not None or terrain_seed is not None):
        raise CpgaitError(f"--roughness-mm / --terrain-seed apply to --terrain uneven, not {kind!r}")
    if kind != "slope" and slope_rad is not None:
        raise CpgaitError(f"--slope-rad applies to --terrain slope, not {kind!r}")
    kw = {"kind": kind}
    if roughness_mm is not None:
        kw["roughness_m"] = check_range("roughness_mm", roughness_mm, 0.0, 1e3 * MAX_ROUGHNESS_M) * 1e-3
    if terrain_seed is not None:
        kw["seed"] = terrain_seed
    if slope_rad is not None:
        kw["slope_rad"] = slope_rad
    if kind == "uneven" and distance_m is not None:
        kw["size_m"] = field_size_m(distance_m)
    return TerrainSpec(**kw)


@dataclass(frozen=True)
class PayloadSpec:
    """A mass ``mass_kg`` (0, 20] fixed on top of the body at body-frame ``(x_m, y_m)`` [m]."""

    mass_kg: float
    x_m: float = 0.0
    y_m: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "mass_kg", check_range("payload mass_kg", self.mass_kg, 0.0, 20.0, lo_open=True))
        object.__setattr__(self, "x_m", check_range("payload x_m", self.x_m, -1.0, 1.0))
        object.__setattr__(self, "y_m", check_range("payload y_m", self.y_m, -1.0, 1.0))


_PAYLOAD_RE = re.compile(r"^\s*([^@\s]+)\s*(?:@\s*([^,\s]+)\s*,\s*([^,\s]+)\s*)?$")


def parse_payload(text: str, name: str = "--payload") -> PayloadSpec:
    """``"KG@X_MM,Y_MM"`` (or ``"KG"``, at the body centre) -> :class:`PayloadSpec`, e.g. ``"0.3@40,-20"``.
    ``name``: how messages call the value."""
    m = _PAYLOAD_RE.match(str(text))
    form = "KG@X_MM,Y_MM, e.g. 0.3@40,-20"
    if not m:
        raise CpgaitError(f"{name} {text!r} is not of the form {form}")
    try:
        mass = float(m.group(1))
        x = float(m.group(2)) if m.group(2) is not None else 0.0
        y = float(m.group(3)) if m.group(3) is not None else 0.0
    except ValueError:
        raise CpgaitError(f"{name} {text!r} is not of the form {form}") from None
    if not all(math.isfinite(v) for v in (mass, x, y)):
        raise CpgaitError(f"{name} {text!r} has a non-finite number; {form}")
    check_positive(f"{name} mass [kg]", mass)
    return PayloadSpec(mass, x * 1e-3, y * 1e-3)
