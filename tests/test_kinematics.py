"""Leg kinematics: FK/IK round trips, workspace errors, clamping to the exact nearest point."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cpgait import kinematics as K
from cpgait.errors import CpgaitError
from cpgait.robots import LegSpec, get_robot

ROBOTS = ["quadruped", "hexapod"]


def knee_down(spec):
    """The same robot with the mirrored (mammal-like) knee: tibia limits reflected to q3 > 0."""
    leg = spec.leg
    lo, hi = leg.lower_rad, leg.upper_rad
    # the femur of a knee-down leg points down at the neutral stance: its range is shifted down
    mirrored = LegSpec(coxa_m=leg.coxa_m, femur_m=leg.femur_m, tibia_m=leg.tibia_m,
                       lower_rad=(lo[0], math.radians(-160.0), -hi[2]),
                       upper_rad=(hi[0], math.radians(20.0), -lo[2]), knee="down")
    return spec.replace(leg=mirrored)


def variants():
    out = []
    for name in ROBOTS:
        spec = get_robot(name)
        out.append(pytest.param(spec, id=f"{name}-up"))
        out.append(pytest.param(knee_down(spec), id=f"{name}-down"))
    return out


def sample_q(leg, n, rng):
    """Joint angles inside the limits whose foot is outboard of the coxa axis (the workspace)."""
    lo, hi = np.array(leg.lower_rad), np.array(leg.upper_rad)
    q = rng.uniform(lo, hi, size=(4 * n, 3))
    rho = leg.coxa_m + leg.femur_m * np.cos(q[:, 1]) + leg.tibia_m * np.cos(q[:, 1] + q[:, 2])
    return q[rho > 1e-3][:n]


def sample_box_points(rng, n, half=0.3):
    return rng.uniform(-half, half, size=(n, 3))


def test_fk_matches_the_written_convention():
    leg = get_robot("quadruped").leg
    l1, l2, l3 = leg.coxa_m, leg.femur_m, leg.tibia_m
    assert np.allclose(K.fk_hip(leg, [0.0, 0.0, 0.0]), [l1 + l2 + l3, 0.0, 0.0])
    # femur straight up, tibia folded 90 deg down again: foot above the femur joint, tibia horizontal
    p = K.fk_hip(leg, [0.0, math.pi / 2, -math.pi / 2])
    assert np.allclose(p, [l1 + l3, 0.0, l2])
    # coxa +90 deg turns the leg to hip +y
    p = K.fk_hip(leg, [math.pi / 2, 0.0, 0.0])
    assert np.allclose(p, [0.0, l1 + l2 + l3, 0.0])


@pytest.mark.parametrize("spec", variants())
def test_fk_of_ik_is_identity_for_every_leg(spec):
    rng = np.random.default_rng(1)
    q = sample_q(spec.leg, 500 * spec.n_legs, rng).reshape(500, spec.n_legs, 3)
    p_body = K.foot_body_from_q(spec, q)
    q_ik = K.q_from_foot_body(spec, p_body)
    assert q_ik.shape == p_body.shape
    assert np.max(np.abs(K.foot_body_from_q(spec, q_ik) - p_body)) < 1e-9
    lo, hi = np.array(spec.leg.lower_rad), np.array(spec.leg.upper_rad)
    assert np.all(q_ik >= lo - 1e-9) and np.all(q_ik <= hi + 1e-9)


@pytest.mark.parametrize("spec", variants())
def test_ik_of_fk_recovers_the_joint_angles(spec):
    rng = np.random.default_rng(2)
    q = sample_q(spec.leg, 2000, rng)
    q_back = K.ik_hip(spec.leg, K.fk_hip(spec.leg, q))
    assert np.max(np.abs(q_back - q)) < 1e-7


@pytest.mark.parametrize("spec", variants())
def test_knee_branch_puts_the_knee_on_its_side_of_the_line(spec):
    rng = np.random.default_rng(3)
    leg = spec.leg
    q = K.ik_hip(leg, K.fk_hip(leg, sample_q(leg, 300, rng)))
    # planar (rho, z) positions: femur joint (L1, 0), knee, foot
    knee = np.stack([leg.coxa_m + leg.femur_m * np.cos(q[:, 1]), leg.femur_m * np.sin(q[:, 1])], axis=-1)
    foot_h = K.fk_hip(leg, q)
    foot = np.stack([np.hypot(foot_h[:, 0], foot_h[:, 1]), foot_h[:, 2]], axis=-1)
    joint = np.array([leg.coxa_m, 0.0])
    line, to_knee = foot - joint, knee - joint
    cross = line[:, 0] * to_knee[:, 1] - line[:, 1] * to_knee[:, 0]   # > 0: knee to the left of joint->foot
    # for a foot ahead of the femur joint, "left of the line" is above it
    ahead = line[:, 0] > 1e-3
    if leg.knee == "up":
        assert np.all(cross[ahead] > 0)
    else:
        assert np.all(cross[ahead] < 0)


def test_vectorised_over_leading_axes():
    spec = get_robot("hexapod")
    rng = np.random.default_rng(4)
    q = sample_q(spec.leg, 2 * 3 * 6, rng).reshape(2, 3, 6, 3)
    p = K.foot_body_from_q(spec, q)
    assert p.shape == (2, 3, 6, 3)
    q2 = K.q_from_foot_body(spec, p)
    assert q2.shape == (2, 3, 6, 3)
    # element-wise the same as one leg at a time in the hip frame
    p_hip = K.hip_from_body(spec, p)
    for i in range(6):
        assert np.allclose(K.ik_hip(spec.leg, p_hip[..., i, :]), q2[..., i, :], atol=1e-12)
    assert np.allclose(K.body_from_hip(spec, p_hip), p, atol=1e-15)


def test_wrong_shapes_are_refused():
    spec = get_robot("quadruped")
    with pytest.raises(CpgaitError, match=r"expected \(\.\.\., 4, 3\)"):
        K.q_from_foot_body(spec, np.zeros((6, 3)))
    with pytest.raises(CpgaitError, match="expected"):
        K.fk_hip(spec.leg, np.zeros(2))
    with pytest.raises(CpgaitError, match="not finite"):
        K.ik_hip(spec.leg, [np.nan, 0.0, 0.0])


@pytest.mark.parametrize("name", ROBOTS)
def test_unreachable_target_names_the_leg_target_and_miss(name):
    spec = get_robot(name)
    leg = spec.leg
    feet = spec.neutral_feet_body()
    for i, leg_name in enumerate(spec.leg_names):
        p = feet.copy()
        # push foot i straight out along its mount direction, well beyond the full reach
        yaw = spec.mount_yaw_rad[i]
        p[i] = np.array(spec.mount_xyz_m[i]) + 0.30 * np.array([math.cos(yaw), math.sin(yaw), 0.0])
        with pytest.raises(K.WorkspaceError) as info:
            K.q_from_foot_body(spec, p)
        err = info.value
        assert err.leg == leg_name
        assert f"leg {leg_name}" in str(err)
        assert f"{1e3 * p[i, 0]:.1f}" in str(err) and "mm" in str(err)
        # independent bounds on the miss: at least the excess over the full reach, at most the
        # distance to the neutral foot (a reachable point)
        lower = 0.30 - leg.coxa_m - (leg.femur_m + leg.tibia_m)
        assert lower - 1e-12 <= err.miss_m <= np.linalg.norm(p[i] - feet[i])
        assert f"{1e3 * err.miss_m:.1f} mm" in str(err)


def test_clamp_mask_and_points_are_right():
    spec = get_robot("quadruped")
    rng = np.random.default_rng(5)
    p = spec.neutral_feet_body() + rng.normal(scale=0.06, size=(400, 4, 3))
    q, mask = K.q_from_foot_body(spec, p, clamp=True)
    assert mask.shape == (400, 4) and mask.dtype == bool
    assert 0 < mask.sum() < mask.size          # the test data contain both kinds
    lo, hi = np.array(spec.leg.lower_rad), np.array(spec.leg.upper_rad)
    assert np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9)
    reached = K.foot_body_from_q(spec, q)
    assert np.max(np.abs(reached[~mask] - p[~mask])) < 1e-9
    # the mask agrees with the raising path, target by target
    for t in range(0, 400, 37):
        for i in range(4):
            single = spec.neutral_feet_body()
            single[i] = p[t, i]
            if mask[t, i]:
                with pytest.raises(K.WorkspaceError):
                    K.q_from_foot_body(spec, single)
            else:
                K.q_from_foot_body(spec, single)
    # clamped points are inside the workspace (IK succeeds and reproduces them)
    q_again = K.q_from_foot_body(spec, np.where(mask[..., None], reached, spec.neutral_feet_body()))
    assert np.allclose(K.foot_body_from_q(spec, q_again)[mask], reached[mask], atol=1e-9)


@pytest.mark.parametrize("knee", ["up", "down"])
def test_clamped_point_is_the_nearest_reachable_point(knee):
    """Against brute force: no sampled reachable point is nearer than the clamped one."""
    from scipy.spatial import cKDTree

    spec = get_robot("quadruped")
    leg = spec.leg if knee == "up" else knee_down(spec).leg
    rng = np.random.default_rng(6)
    cloud = K.fk_hip(leg, sample_q(leg, 300_000, rng))
    targets = sample_box_points(rng, 200, half=0.25)
    q, mask = K.ik_hip(leg, targets, clamp=True)
    d_clamp = np.linalg.norm(K.fk_hip(leg, q) - targets, axis=-1)
    d_cloud, _ = cKDTree(cloud).query(targets)
    assert mask.sum() > 100
    assert np.all(d_clamp <= d_cloud + 1e-9)
    # and the sampled cloud comes close to it (the clamped point is not an artefact off the workspace)
    assert np.all(d_cloud - d_clamp < 0.01)
    miss = K.workspace_miss_hip(leg, targets)
    assert np.allclose(miss, np.where(mask, d_clamp, 0.0))


@pytest.mark.parametrize("name", ROBOTS)
def test_neutral_stance_and_step_box_are_reachable_with_margin(name):
    spec = get_robot(name)
    q0 = spec.neutral_q()
    assert np.all(np.degrees(K.joint_margin_rad(spec.leg, q0)) > 15.0)
    # a 60 mm stroke along x and 30 mm step height around the neutral stance, every leg
    feet = spec.neutral_feet_body()
    dx = np.linspace(-0.03, 0.03, 13)
    dz = np.linspace(0.0, 0.03, 7)
    gx, gz = np.meshgrid(dx, dz, indexing="ij")
    offsets = np.stack([gx, np.zeros_like(gx), gz], axis=-1)               # (13, 7, 3)
    box = feet[None, None] + offsets[:, :, None, :]
    assert box.shape == (13, 7, spec.n_legs, 3)
    K.check_reachable(spec, box)
    q = K.q_from_foot_body(spec, box)
    assert np.all(np.degrees(K.joint_margin_rad(spec.leg, q)) > 10.0)
    # and a sideways shift of the body (the displacement factor) of +-20 mm as well
    K.check_reachable(spec, box + np.array([0.0, 0.02, 0.0]))
    K.check_reachable(spec, box - np.array([0.0, 0.02, 0.0]))


def test_check_reachable_rejects_a_too_long_stroke_naming_leg_and_excess():
    spec = get_robot("quadruped")
    feet = spec.neutral_feet_body()
    path = feet[None] + np.array([[-0.2, 0.0, 0.0], [0.0, 0.0, 0.0], [0.2, 0.0, 0.0]])[:, None, :]
    with pytest.raises(K.WorkspaceError, match=r"leg (LF|RF|LH|RH): stroke .* outside the workspace by "
                                                 r"[0-9.]+ mm") as info:
        K.check_reachable(spec, path, what="stroke")
    assert info.value.miss_m > 0
    assert "sample (" in str(info.value)


def test_jacobian_matches_finite_differences():
    leg = get_robot("hexapod").leg
    rng = np.random.default_rng(7)
    q = sample_q(leg, 50, rng)
    jac = K.jacobian_hip(leg, q)
    h = 1e-6
    for j in range(3):
        dq = np.zeros(3)
        dq[j] = h
        fd = (K.fk_hip(leg, q + dq) - K.fk_hip(leg, q - dq)) / (2 * h)
        assert np.allclose(jac[:, :, j], fd, atol=1e-8)


def test_knee_without_a_matching_tibia_range_is_refused():
    leg = get_robot("quadruped").leg
    with pytest.raises(CpgaitError, match="knee = 'down' needs tibia angles > 0"):
        K.ik_hip(leg, [0.15, 0.0, -0.05], knee="down")
