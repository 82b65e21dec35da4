"""The compiled leg kernels (FK, IK with the exact nearest-point clamp, hip <-> body frames) against
an independent oracle: the numpy implementation they replaced (tests/kinematics_oracle.py) and brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from cpgait import kinematics as K
from cpgait.kinematics.workspace import _solve
from cpgait.robots import LegSpec, get_robot
from kinematics_oracle import (o_body_from_hip, o_branch_limits, o_fk_hip, o_hip_from_body, o_lengths,
                               o_planar_consts, o_solve)

# --------------------------------------------------------------------------------------------
# legs under test
# --------------------------------------------------------------------------------------------

CUSTOM_TOML = """
name = "longfemur"
description = "test robot: femur longer than tibia, asymmetric coxa range, tibia range across 0"
n_legs = 4

[body]
length_m = 0.30
width_m = 0.16

[stance]
height_m = 0.08
foot_reach_m = 0.10

[leg]
coxa_m = 0.040
femur_m = 0.090
tibia_m = 0.080
lower_deg = [-60, -80, -150]
upper_deg = [75, 100, 30]
knee = "up"
"""


def mirrored_down(leg):
    """The leg with the mirrored (mammal-like) knee: tibia limits reflected to q3 > 0."""
    lo, hi = leg.lower_rad, leg.upper_rad
    return LegSpec(coxa_m=leg.coxa_m, femur_m=leg.femur_m, tibia_m=leg.tibia_m,
                   lower_rad=(lo[0], math.radians(-160.0), -hi[2]),
                   upper_rad=(hi[0], math.radians(20.0), -lo[2]), knee="down")


@pytest.fixture(scope="module")
def custom_robot(tmp_path_factory):
    path = tmp_path_factory.mktemp("robots") / "longfemur.toml"
    path.write_text(CUSTOM_TOML)
    return get_robot(str(path))


def robots(custom):
    return {"quadruped": get_robot("quadruped"), "hexapod": get_robot("hexapod"),
            "octopod": get_robot("octopod"), "custom": custom}


CASES = [("quadruped", "up"), ("quadruped", "down"), ("hexapod", "up"), ("hexapod", "down"),
         ("octopod", "up"), ("custom", "up"), ("custom", "down"), ("custom", "mirrored")]


def leg_and_knee(custom, name, knee):
    leg = robots(custom)[name].leg
    if knee == "mirrored" or (knee == "down" and leg.upper_rad[2] <= 0.0):
        return mirrored_down(leg), "down"
    return leg, knee


def sample_q(leg, knee, n, rng):
    """Joint angles inside the branch limits with the foot outboard of the coxa axis."""
    lo, hi = o_branch_limits(leg, knee)
    q = rng.uniform(lo, hi, size=(4 * n, 3))
    rho = leg.coxa_m + leg.femur_m * np.cos(q[:, 1]) + leg.tibia_m * np.cos(q[:, 1] + q[:, 2])
    return q[rho > 1e-3][:n]


def targets(leg, knee, rng, n=4000):
    """Targets inside (FK of random joint angles), near the boundary and far outside [m, hip frame]."""
    inside = o_fk_hip(leg, sample_q(leg, knee, n, rng))
    near = inside + rng.normal(scale=0.01, size=inside.shape)
    box = rng.uniform(-0.35, 0.35, size=(n, 3))
    return np.concatenate([inside, near, box])


# --------------------------------------------------------------------------------------------
# tests
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name,knee", CASES)
def test_kernel_ik_equals_the_numpy_implementation(custom_robot, name, knee):
    leg, knee = leg_and_knee(custom_robot, name, knee)
    rng = np.random.default_rng(11)
    p = targets(leg, knee, rng)
    q, bad, miss = _solve(leg, p, knee)
    q_o, bad_o, miss_o = o_solve(leg, p, knee)
    assert 0.2 < bad.mean() < 0.8          # both kinds in the data
    np.testing.assert_array_equal(bad, bad_o)
    np.testing.assert_allclose(q, q_o, rtol=0, atol=1e-12)
    np.testing.assert_allclose(miss, miss_o, rtol=0, atol=1e-12)
    # the one-leg kernel called directly gives the same
    c = K.ik_consts(leg, knee)
    q_one = np.empty(3)
    for k in range(0, len(p), 397):
        bad_k, miss_k = K.ik_hip_into(p[k, 0], p[k, 1], p[k, 2], c, q_one)
        assert bad_k == bad[k] and miss_k == miss[k]
        np.testing.assert_array_equal(q_one, q[k])


@pytest.mark.parametrize("name,knee", CASES)
def test_fk_of_kernel_ik_is_the_target_inside_the_workspace(custom_robot, name, knee):
    leg, knee = leg_and_knee(custom_robot, name, knee)
    rng = np.random.default_rng(12)
    q_in = sample_q(leg, knee, 3000, rng)
    p = o_fk_hip(leg, q_in)
    q, bad, miss = _solve(leg, p, knee)
    assert not bad.any() and not miss.any()
    lo, hi = o_branch_limits(leg, knee)
    assert np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9)
    out = np.empty(3)
    for k in range(0, len(q), 101):
        K.fk_hip_into(*o_lengths(leg), q[k], out)
        np.testing.assert_allclose(out, p[k], rtol=0, atol=1e-9)
    np.testing.assert_allclose(K.fk_hip(leg, q), p, rtol=0, atol=1e-9)


@pytest.mark.parametrize("name,knee", CASES)
def test_clamped_point_is_nearer_than_every_sampled_reachable_point(custom_robot, name, knee):
    """Brute force, independent of both implementations: a dense cloud of reachable feet."""
    leg, knee = leg_and_knee(custom_robot, name, knee)
    rng = np.random.default_rng(13)
    cloud = o_fk_hip(leg, sample_q(leg, knee, 300_000, rng))
    p = rng.uniform(-0.3, 0.3, size=(300, 3))
    q, bad, miss = _solve(leg, p, knee)
    assert bad.sum() > 100
    reached = o_fk_hip(leg, q)
    d_clamp = np.linalg.norm(reached - p, axis=-1)
    d_cloud, _ = cKDTree(cloud).query(p)
    assert np.all(d_clamp <= d_cloud + 1e-9)
    assert np.all(d_cloud - d_clamp < 0.01)          # and the clamped point is on the workspace
    np.testing.assert_allclose(miss, np.where(bad, d_clamp, 0.0), rtol=0, atol=1e-12)
    lo, hi = o_branch_limits(leg, knee)
    assert np.all(q >= lo) and np.all(q <= hi)


def test_fk_kernel_equals_the_numpy_formula():
    rng = np.random.default_rng(14)
    leg = get_robot("hexapod").leg
    q = rng.uniform(-3.0, 3.0, size=(2, 500, 3))
    np.testing.assert_allclose(K.fk_hip(leg, q), o_fk_hip(leg, q), rtol=0, atol=1e-15)
    assert K.fk_hip(leg, q[0, 0]).shape == (3,)


@pytest.mark.parametrize("name", ["quadruped", "hexapod", "octopod", "custom"])
def test_frame_kernels_equal_the_numpy_transforms(custom_robot, name):
    spec = robots(custom_robot)[name]
    rng = np.random.default_rng(15)
    p = rng.normal(scale=0.2, size=(7, 3, spec.n_legs, 3))
    np.testing.assert_allclose(K.hip_from_body(spec, p), o_hip_from_body(spec, p), rtol=0, atol=1e-15)
    np.testing.assert_allclose(K.body_from_hip(spec, p), o_body_from_hip(spec, p), rtol=0, atol=1e-15)
    q = rng.uniform(-2.0, 2.0, size=(5, spec.n_legs, 3))
    np.testing.assert_allclose(K.foot_body_from_q(spec, q), o_body_from_hip(spec, o_fk_hip(spec.leg, q)),
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(K.body_from_hip(spec, K.hip_from_body(spec, p)), p, rtol=0, atol=1e-15)


@pytest.mark.parametrize("name", ["quadruped", "hexapod", "octopod", "custom"])
def test_one_step_body_frame_ik_kernel_equals_q_from_foot_body(custom_robot, name):
    spec = robots(custom_robot)[name]
    rng = np.random.default_rng(16)
    frames, c = K.leg_frames(spec), K.ik_consts(spec.leg)
    n = spec.n_legs
    q, bad, miss = np.empty((n, 3)), np.empty(n, dtype=bool), np.empty(n)
    n_bad = 0
    for _ in range(200):
        feet = spec.neutral_feet_body() + rng.normal(scale=0.05, size=(n, 3))
        K.q_from_feet_body_into(frames, c, feet, q, bad, miss, K.DLS_MAX_ITER)
        q_ref, bad_ref = K.q_from_foot_body(spec, feet, clamp=True)
        np.testing.assert_array_equal(q, q_ref)
        np.testing.assert_array_equal(bad, bad_ref)
        np.testing.assert_array_equal(miss, np.where(bad, K.workspace_miss_body(spec, feet), 0.0))
        q_o, bad_o, _ = o_solve(spec.leg, o_hip_from_body(spec, feet), spec.leg.knee)
        np.testing.assert_array_equal(bad, bad_o)
        np.testing.assert_allclose(q, q_o.reshape(n, 3), rtol=0, atol=1e-12)
        n_bad += bad.sum()
    assert n_bad > 20


def test_constant_containers_are_built_once(custom_robot):
    leg = custom_robot.leg
    c = K.ik_consts(leg, "up")
    assert isinstance(c, K.IKConsts) and c is K.ik_consts(leg, "up") and c is K.ik_consts(leg)
    assert c.knee_up and not K.ik_consts(leg, "down").knee_up
    centre, radius, t0, span, is_b, fixed, offset, ca, cb = o_planar_consts(leg, "up")
    for got, want in ((c.arc_centre, centre), (c.arc_radius, radius), (c.arc_t0, t0), (c.arc_span, span),
                      (c.arc_is_b, is_b), (c.arc_fixed, fixed), (c.arc_offset, offset), (c.cand_a, ca),
                      (c.cand_b, cb)):
        np.testing.assert_array_equal(got, want)
    frames = K.leg_frames(custom_robot)
    assert frames is K.leg_frames(custom_robot) and frames.mount.shape == (4, 3)
    np.testing.assert_array_equal(frames.yaw_c, np.cos(custom_robot.mount_yaw_rad))
