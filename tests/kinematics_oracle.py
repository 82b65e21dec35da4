"""Oracle for the compiled kinematics and plant kernels: the numpy implementations of
:mod:`cpgait.kinematics`, :mod:`cpgait.robots.mass` and the kinematic walker
(:mod:`cpgait.backends.kinematic`) as they were before the kernels replaced them (copied unchanged, renamed ``o_*``). Only the tests use it."""

from __future__ import annotations

import numpy as np

from cpgait.kinematics.frames import _transforms

# --------------------------------------------------------------------------------------------
# oracle: the vectorised numpy implementation of cpgait.kinematics before the kernels
# --------------------------------------------------------------------------------------------

LIMIT_TOL_RAD, REACH_TOL_M, MISS_TOL_M = 1e-9, 1e-12, 1e-9


def o_lengths(leg):
    return float(leg.coxa_m), float(leg.femur_m), float(leg.tibia_m)


def o_branch_limits(leg, knee):
    lo, hi = np.asarray(leg.lower_rad, dtype=float), np.asarray(leg.upper_rad, dtype=float)
    if knee == "up":
        hi = np.array([hi[0], hi[1], min(hi[2], 0.0)])
    else:
        lo = np.array([lo[0], lo[1], max(lo[2], 0.0)])
    return lo, hi


def o_consts(leg, knee):
    lo, hi = o_branch_limits(leg, knee)
    _, l2, l3 = o_lengths(leg)
    return (lo, hi, lo - LIMIT_TOL_RAD, hi + LIMIT_TOL_RAD,
            (abs(l2 - l3) - REACH_TOL_M) ** 2, (l2 + l3 + REACH_TOL_M) ** 2)


def o_fk_hip(leg, q):
    q = np.asarray(q, dtype=float)
    l1, l2, l3 = o_lengths(leg)
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    rho = l1 + l2 * np.cos(q2) + l3 * np.cos(q2 + q3)
    z = l2 * np.sin(q2) + l3 * np.sin(q2 + q3)
    return np.stack([rho * np.cos(q1), rho * np.sin(q1), z], axis=-1)


def o_analytic_ik_r2(leg, p, knee):
    l1, l2, l3 = o_lengths(leg)
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    q = np.empty(p.shape)
    np.arctan2(y, x, out=q[..., 0])
    d = np.hypot(x, y)
    d -= l1
    r2 = d * d + z * z
    c3 = np.clip((r2 - (l2 * l2 + l3 * l3)) * (1.0 / (2.0 * l2 * l3)), -1.0, 1.0)
    q3 = q[..., 2]
    np.arccos(c3, out=q3)
    if knee == "up":
        np.negative(q3, out=q3)
    q2 = np.arctan2(z, d) - np.arctan2(l3 * np.sin(q3), l2 + l3 * c3)
    q[..., 1] = np.remainder(q2 + np.pi, 2.0 * np.pi) - np.pi
    return q, r2


def o_wrap(a):
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def o_arcs(leg, lo, hi):
    l1, l2, l3 = o_lengths(leg)
    arcs = []
    for b in (lo[2], hi[2]):
        w = complex(l2, 0.0) + l3 * np.exp(1j * b)
        g = float(np.angle(w))
        arcs.append((np.array([l1, 0.0]), float(abs(w)), lo[1] + g, hi[1] + g, "b", float(b)))
    for a in (lo[1], hi[1]):
        centre = np.array([l1 + l2 * np.cos(a), l2 * np.sin(a)])
        arcs.append((centre, l3, a + lo[2], a + hi[2], "a", float(a)))
    return arcs


def o_planar_fk(leg, a, b):
    l1, l2, l3 = o_lengths(leg)
    return l1 + l2 * np.cos(a) + l3 * np.cos(a + b), l2 * np.sin(a) + l3 * np.sin(a + b)


def o_planar_consts(leg, knee):
    lo, hi = o_consts(leg, knee)[:2]
    l2, l3 = leg.femur_m, leg.tibia_m
    arcs = o_arcs(leg, lo, hi)
    centre = np.array([c for c, *_ in arcs])
    radius = np.array([r for _, r, *_ in arcs])
    t0 = np.array([t for _, _, t, *_ in arcs])
    span = np.array([t1 - t0_ for _, _, t0_, t1, *_ in arcs])
    is_b = np.array([kind == "b" for *_, kind, _ in arcs])
    fixed = np.array([f for *_, f in arcs])
    offset = np.where(is_b, np.angle(l2 + l3 * np.exp(1j * fixed)), 0.0)
    const_a, const_b = [], []
    for k in range(4):
        ts = [t0[k], t0[k] + span[k]]
        if radius[k] >= abs(centre[k, 0]):
            h = np.sqrt(radius[k] ** 2 - centre[k, 0] ** 2)
            for zc in (centre[k, 1] + h, centre[k, 1] - h):
                dc = (np.arctan2(zc - centre[k, 1], -centre[k, 0]) - t0[k]) % (2.0 * np.pi)
                if dc <= span[k] + 1e-12:
                    ts.append(t0[k] + min(dc, span[k]))
        for t in ts:
            const_a.append(t - offset[k] if is_b[k] else fixed[k])
            const_b.append(fixed[k] if is_b[k] else t - fixed[k])
    return centre, radius, t0, span, is_b, fixed, offset, np.array(const_a), np.array(const_b)


def o_nearest_planar(leg, u, z, lo, hi, knee):
    centre, radius, t0, span, is_b, fixed, offset, const_a, const_b = o_planar_consts(leg, knee)
    m = u.shape[0]
    theta = np.arctan2(z[:, None] - centre[:, 1], u[:, None] - centre[:, 0])
    delta = (theta - t0) % (2.0 * np.pi)
    t = np.where(delta <= span, t0 + delta, np.where(2.0 * np.pi - delta < delta - span, t0, t0 + span))
    arc_a = np.where(is_b, t - offset, fixed)
    arc_b = np.where(is_b, fixed, t - fixed)
    _, _, lo_tol, hi_tol, r2_min, r2_max = o_consts(leg, knee)
    pts = np.zeros((2, m, 3))
    pts[0, :, 0] = np.maximum(u, 0.0)
    pts[:, :, 2] = z
    q_x, r2_x = o_analytic_ik_r2(leg, pts, knee)
    ok_x = np.all((q_x[..., 1:] >= lo_tol[1:]) & (q_x[..., 1:] <= hi_tol[1:]), axis=-1)
    ok_x &= (r2_x <= r2_max) & (r2_x >= r2_min)
    a_all = np.concatenate([arc_a, np.broadcast_to(const_a, (m, const_a.size)), q_x[..., 1].T], axis=1)
    b_all = np.concatenate([arc_b, np.broadcast_to(const_b, (m, const_b.size)), q_x[..., 2].T], axis=1)
    cu, cz = o_planar_fk(leg, a_all, b_all)
    dist2 = (cu - u[:, None]) ** 2 + (cz - z[:, None]) ** 2
    valid = cu >= -1e-12
    valid[:, -2:] = ok_x.T
    dist2[~valid] = np.inf
    k = np.argmin(dist2, axis=1)
    rows = np.arange(m)
    return np.clip(a_all[rows, k], lo[1], hi[1]), np.clip(b_all[rows, k], lo[2], hi[2])


def o_nearest_reachable(leg, p, knee, lo, hi):
    phi = np.arctan2(p[:, 1], p[:, 0])
    rho = np.hypot(p[:, 0], p[:, 1])
    d_lo = np.abs(o_wrap(phi - lo[0]))
    d_hi = np.abs(o_wrap(phi - hi[0]))
    in_range = (phi >= lo[0]) & (phi <= hi[0])
    q1 = np.where(in_range, phi, np.where(d_lo <= d_hi, lo[0], hi[0]))
    u = rho * np.cos(phi - q1)
    a, b = o_nearest_planar(leg, u, p[:, 2], lo, hi, knee)
    return np.stack([q1, a, b], axis=-1)


def o_solve(leg, p_hip, knee):
    p = np.asarray(p_hip, dtype=float).reshape(-1, 3)
    lo, hi, lo_tol, hi_tol, r2_min, r2_max = o_consts(leg, knee)
    q, r2 = o_analytic_ik_r2(leg, p, knee)
    ok = (q >= lo_tol) & (q <= hi_tol)
    bad = ~(ok[:, 0] & ok[:, 1] & ok[:, 2] & (r2 <= r2_max) & (r2 >= r2_min))
    miss = np.zeros(bad.shape)
    if bad.any():
        idx = np.nonzero(bad)
        q_n = o_nearest_reachable(leg, p[idx], knee, lo, hi)
        q[idx] = q_n
        miss[idx] = np.linalg.norm(o_fk_hip(leg, q_n) - p[idx], axis=-1)
        tiny = bad & (miss <= MISS_TOL_M)
        miss[tiny] = 0.0
        bad &= ~tiny
    return q, bad, miss


def o_hip_from_body(spec, p):
    t = _transforms(spec.mount_xyz_m, spec.mount_yaw_rad)
    xyz, rot = t[:, :3, 3], t[:, :3, :3]
    return np.matmul((p - xyz)[..., None, :], rot)[..., 0, :]


def o_body_from_hip(spec, p):
    t = _transforms(spec.mount_xyz_m, spec.mount_yaw_rad)
    xyz, rot = t[:, :3, 3], t[:, :3, :3]
    return np.matmul(rot, p[..., None])[..., 0] + xyz


def o_foot_body_from_q(spec, q):
    return o_body_from_hip(spec, o_fk_hip(spec.leg, q))


# --------------------------------------------------------------------------------------------
# cpgait.robots.mass
# --------------------------------------------------------------------------------------------

def o_link_centres_hip(robot, q):
    leg = robot.leg
    q = np.asarray(q, dtype=float)
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    c1, s1 = np.cos(q1), np.sin(q1)
    knee_rho = leg.coxa_m + leg.femur_m * np.cos(q2)
    knee_z = leg.femur_m * np.sin(q2)
    rho = np.stack([0.5 * leg.coxa_m * np.ones_like(q1),
                    leg.coxa_m + 0.5 * leg.femur_m * np.cos(q2),
                    knee_rho + 0.5 * leg.tibia_m * np.cos(q2 + q3)], axis=-1)
    z = np.stack([np.zeros_like(q1), 0.5 * knee_z, knee_z + 0.5 * leg.tibia_m * np.sin(q2 + q3)], axis=-1)
    return np.stack([rho * c1[..., None], rho * s1[..., None], z], axis=-1)


def o_com_body(robot, q):
    centres = o_link_centres_hip(robot, q)
    masses = np.array([robot.coxa_mass_kg, robot.femur_mass_kg, robot.tibia_mass_kg])
    leg_com_hip = np.einsum("...lk,l->...k", centres, masses) / masses.sum()
    leg_com_body = o_body_from_hip(robot, leg_com_hip)
    total = robot.total_mass_kg
    return (masses.sum() * leg_com_body.sum(axis=-2)) / total


# --------------------------------------------------------------------------------------------
# cpgait.backends.kinematic
# --------------------------------------------------------------------------------------------

def o_rot(yaw):
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s], [s, c]])


def o_rigid_fit_2d(src, dst):
    if len(src) == 1:
        return 0.0, dst[0] - src[0]
    cs, cd = src.mean(axis=0), dst.mean(axis=0)
    a, b = src - cs, dst - cd
    yaw = float(np.arctan2(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]), np.sum(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1])))
    return yaw, cd - o_rot(yaw) @ cs


class OKinematicBackend:
    """The ideal walker as it was (a class with ``start`` / ``apply`` / ``read``, ``read`` a dict)."""

    def __init__(self, robot, dt, contact_tol_m=1e-6):
        self.robot = robot
        self.dt = dt
        self.contact_tol_m = contact_tol_m
        self._t = 0.0
        self._xy = np.zeros(2)
        self._yaw = 0.0
        self._feet_body = None
        self._q = None

    def _world(self, p_body):
        out = np.empty_like(p_body)
        out[..., :2] = p_body[..., :2] @ o_rot(self._yaw).T + self._xy
        out[..., 2] = p_body[..., 2] + self.robot.stance_height_m
        return out

    def _contact(self, feet_body):
        return feet_body[:, 2] + self.robot.stance_height_m <= self.contact_tol_m

    def start(self, q_ref):
        self._t, self._xy, self._yaw = 0.0, np.zeros(2), 0.0
        self._q = np.asarray(q_ref, dtype=float).copy()
        self._feet_body = o_foot_body_from_q(self.robot, self._q)

    def apply(self, q_ref):
        q = np.asarray(q_ref, dtype=float)
        feet = o_foot_body_from_q(self.robot, q)
        held = self._contact(self._feet_body) & self._contact(feet)
        if held.any():
            dst = self._world(self._feet_body)[held, :2]
            yaw, t = o_rigid_fit_2d(feet[held, :2], dst)
            self._yaw, self._xy = yaw, t
        self._feet_body, self._q = feet, q.copy()
        self._t += self.dt

    def read(self):
        com = o_com_body(self.robot, self._q)
        pose = np.array([self._xy[0], self._xy[1], self.robot.stance_height_m, 0.0, 0.0, self._yaw])
        return dict(t=self._t, q=self._q.copy(), feet_world=self._world(self._feet_body),
                    contact=self._contact(self._feet_body), body_pose=pose, com_world=self._world(com))
