"""The legs' frames: each leg's hip frame in the body frame (its mount point, its yaw, its topology's
orientation), as :class:`LegFrames` for the compiled kernels, the kernels between the two frames
and their numpy API (:mod:`cpgait.kinematics`, the convention)."""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numba import njit

from ..errors import check_shape
from ._jit import _INLINE, _arrays
from .constants import GENERIC, TOPOLOGIES
from .generic import generic_chains
from .limits import _lengths


class LegFrames(NamedTuple):
    """The legs of a robot for the compiled kernels (build: :func:`leg_frames`): ``lengths (3,)``
    L1, L2, L3 [m], ``mount (N, 3)`` [m] hip origins in the body frame, ``yaw_c``, ``yaw_s (N,)``
    cosine and sine of the mount yaws, ``topology`` the leg's code in :data:`TOPOLOGIES`.

    Generic legs (:data:`GENERIC`) add their chains at ``q = 0``, in each leg's hip frame: ``axes
    (N, 3, 3)`` unit joint axes (rows: coxa, femur, tibia), ``links (N, 3, 3)`` [m] the offsets
    hip origin -> femur joint, femur -> tibia joint, tibia joint -> foot, and ``seed (N, 3)`` [rad]
    the angles the IK starts from without a previous solution (the neutral stance at import). For
    the closed-form topologies they are empty ``(0, 3, 3)``, ``(0, 3)``."""

    lengths: np.ndarray
    mount: np.ndarray
    yaw_c: np.ndarray
    yaw_s: np.ndarray
    topology: int
    axes: np.ndarray
    links: np.ndarray
    seed: np.ndarray


def _leg_frames(spec) -> LegFrames:
    xyz, yaw = _frames(spec)
    code = topology_code(spec.leg)
    if code == GENERIC:
        chains = generic_chains(spec)
        axes, links, seed = (np.array([ch[k] for ch in chains], dtype=float) for k in range(3))
    else:
        axes, links, seed = np.zeros((0, 3, 3)), np.zeros((0, 3, 3)), np.zeros((0, 3))
    return LegFrames(*_arrays(np.array(_lengths(spec.leg)), xyz, np.cos(yaw), np.sin(yaw)), code,
                     *_arrays(axes, links, seed))


def topology_code(leg) -> int:
    """The code of ``leg``'s topology in :data:`TOPOLOGIES` (a leg without one: yaw-pitch-pitch)."""
    return TOPOLOGIES.index(getattr(leg, "topology", TOPOLOGIES[0]))


@lru_cache(maxsize=64)
def _leg_frames_cached(spec) -> LegFrames:
    return _leg_frames(spec)


def leg_frames(spec) -> LegFrames:
    """The :class:`LegFrames` of robot ``spec`` (cached per robot: do not modify its arrays)."""
    try:
        return _leg_frames_cached(spec)
    except TypeError:  # an unhashable robot description
        return _leg_frames(spec)


def _frames(spec):
    """``(mount xyz (n, 3) [m], mount yaw (n,) [rad])`` as arrays."""
    return np.asarray(spec.mount_xyz_m, dtype=float), np.asarray(spec.mount_yaw_rad, dtype=float)


# --------------------------------------------------------------------------------------------
# compiled kernels: hip frame <-> body frame
# --------------------------------------------------------------------------------------------


@njit(**_INLINE)
def hip_from_mount(topology, c, s, dx, dy, dz):
    """Hip-frame coordinates of the body-frame offset (dx, dy, dz) [m] from a mount of yaw cosine
    ``c`` and sine ``s``, for leg topology code ``topology`` (the convention: :mod:`cpgait.kinematics`)."""
    if topology == 1:      # roll-pitch-pitch: hip x = -z, y = y, z = x
        return -dz, dy, dx
    return c * dx + s * dy, c * dy - s * dx, dz


@njit(**_INLINE)
def mount_from_hip(topology, c, s, x, y, z):
    """The inverse of :func:`hip_from_mount`: the body-frame offset from the mount of a hip-frame point."""
    if topology == 1:
        return z, y, -x
    return c * x - s * y, s * x + c * y, z


@njit(**_INLINE)
def _hip_from_body(frames, i, x, y, z):
    return hip_from_mount(frames.topology, frames.yaw_c[i], frames.yaw_s[i], x - frames.mount[i, 0],
                          y - frames.mount[i, 1], z - frames.mount[i, 2])


@njit(**_INLINE)
def hip_from_body_into(frames, i, x, y, z, out):
    """Hip-frame coordinates ``out (3,)`` of leg ``i`` of the body-frame point (x, y, z) [m]."""
    hx, hy, hz = _hip_from_body(frames, i, x, y, z)
    out[0] = hx
    out[1] = hy
    out[2] = hz


@njit(**_INLINE)
def _body_from_hip(frames, i, x, y, z):
    bx, by, bz = mount_from_hip(frames.topology, frames.yaw_c[i], frames.yaw_s[i], x, y, z)
    return bx + frames.mount[i, 0], by + frames.mount[i, 1], bz + frames.mount[i, 2]


@njit(**_INLINE)
def body_from_hip_into(frames, i, x, y, z, out):
    """Body-frame coordinates ``out (3,)`` of the point (x, y, z) [m] in the hip frame of leg ``i``."""
    bx, by, bz = _body_from_hip(frames, i, x, y, z)
    out[0] = bx
    out[1] = by
    out[2] = bz


# --------------------------------------------------------------------------------------------
# compiled loops behind the numpy API
# --------------------------------------------------------------------------------------------


@njit(cache=True)
def _hip_from_body_many(frames, p, out):
    for k in range(p.shape[0]):
        for i in range(p.shape[1]):
            out[k, i, 0], out[k, i, 1], out[k, i, 2] = _hip_from_body(frames, i, p[k, i, 0], p[k, i, 1], p[k, i, 2])


@njit(cache=True)
def _body_from_hip_many(frames, p, out):
    for k in range(p.shape[0]):
        for i in range(p.shape[1]):
            out[k, i, 0], out[k, i, 1], out[k, i, 2] = _body_from_hip(frames, i, p[k, i, 0], p[k, i, 1], p[k, i, 2])


# --------------------------------------------------------------------------------------------
# the numpy API: body frame
# --------------------------------------------------------------------------------------------


ROLL_HIP_ROTATION = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
"""Hip -> body rotation of a roll-pitch-pitch leg (columns: the hip x, y, z axes in the body frame)."""


def hip_quat(yaw_rad: float, topology: str = TOPOLOGIES[0]) -> tuple[float, float, float, float]:
    """The hip -> body rotation of a leg as a unit quaternion (w, x, y, z): a turn by the mount yaw
    about z, or for a roll-pitch-pitch leg :data:`ROLL_HIP_ROTATION` (a quarter turn about y)."""
    if topology == "roll-pitch-pitch":
        return (math.sqrt(0.5), 0.0, math.sqrt(0.5), 0.0)
    return (math.cos(yaw_rad / 2), 0.0, 0.0, math.sin(yaw_rad / 2))


def _transforms(mount_xyz_m, mount_yaw_rad, topology: str = TOPOLOGIES[0]) -> np.ndarray:
    """Homogeneous hip -> body transforms ``(n_legs, 4, 4)`` of mounts ``(n, 3)`` [m], yaws ``(n,)`` [rad]
    and the legs' ``topology``."""
    xyz = np.asarray(mount_xyz_m, dtype=float)
    yaw = np.asarray(mount_yaw_rad, dtype=float)
    t = np.zeros((len(yaw), 4, 4))
    c, s = np.cos(yaw), np.sin(yaw)
    t[:, 0, 0], t[:, 0, 1], t[:, 1, 0], t[:, 1, 1] = c, -s, s, c
    t[:, 2, 2] = t[:, 3, 3] = 1.0
    if topology == "roll-pitch-pitch":
        t[:, :3, :3] = ROLL_HIP_ROTATION
    t[:, :3, 3] = xyz
    return t


def _check_legs(spec, name, arr):
    check_shape(name, arr, (spec.n_legs, 3))


def _per_leg(kernel, spec, name, arr) -> np.ndarray:
    """Apply the per-leg kernel ``kernel(frames, (m, N, 3), out)`` to ``arr (..., N, 3)``."""
    a = np.asarray(arr, dtype=float)
    _check_legs(spec, name, a)
    flat = np.ascontiguousarray(a).reshape(-1, spec.n_legs, 3)
    out = np.empty(flat.shape)
    kernel(leg_frames(spec), flat, out)
    return out.reshape(a.shape)


def hip_from_body(spec, p_body) -> np.ndarray:
    """Per-leg hip-frame coordinates ``(..., n_legs, 3)`` of body-frame points ``(..., n_legs, 3)`` [m]."""
    return _per_leg(_hip_from_body_many, spec, "p_body", p_body)


def body_from_hip(spec, p_hip) -> np.ndarray:
    """Body-frame coordinates ``(..., n_legs, 3)`` of per-leg hip-frame points ``(..., n_legs, 3)`` [m]."""
    return _per_leg(_body_from_hip_many, spec, "p_hip", p_hip)
