"""The compiled kinematic plant (``kinematic_start / apply / sense``) and centre of mass against the
numpy implementation they replaced (tests/kinematics_oracle.py), step by step over random walks."""

from __future__ import annotations

import numpy as np
import pytest

from cpgait import kinematics as K
from cpgait.backends import kinematic as KB
from cpgait.robots import get_robot
from cpgait.robots.mass import MassModel, com_body, link_centres_hip, mass_model
from kinematics_oracle import OKinematicBackend, o_com_body, o_link_centres_hip, o_rigid_fit_2d

FIELDS = ("q", "feet_world", "contact", "body_pose", "com_world")


def rot(yaw):
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s], [s, c]])


def random_walk_q(spec, n_steps, rng):
    """Joint angles ``(n_steps, N, 3)`` of a random walk: feet on the ground (z = -stance height)
    move by a common small rigid motion plus slip noise, lifted feet wander around the neutral
    stance. Steps 0-59 have every foot down, 60-79 one foot, 80-89 none, then legs lift and land at
    random."""
    n = spec.n_legs
    neutral = spec.neutral_feet_body()
    h = spec.stance_height_m
    feet = neutral.copy()
    down = np.ones(n, dtype=bool)
    out = np.empty((n_steps, n, 3))
    for k in range(n_steps):
        if k == 60:
            down[:] = False
            down[rng.integers(n)] = True
        elif k == 80:
            down[:] = False
        elif k >= 90:
            down ^= rng.random(n) < 0.1
        motion = rot(rng.normal(scale=0.01))
        shift = rng.normal(scale=0.002, size=2)
        xy = (feet[:, :2] - neutral[:, :2]) @ motion.T + shift + rng.normal(scale=1e-4, size=(n, 2))
        xy = np.clip(xy, -0.03, 0.03)
        feet[:, :2] = np.where(down[:, None], neutral[:, :2] + xy, neutral[:, :2] + rng.normal(scale=0.02, size=(n, 2)))
        feet[:, 2] = np.where(down, -h, -h + rng.uniform(0.005, 0.03, size=n))
        out[k] = K.q_from_foot_body(spec, feet, clamp=True)[0]
    return out


def _sensed(state, consts, n):
    """What the kinematic plant senses now, by the oracle's names (:func:`kinematic_sense` into fresh arrays)."""
    out = {"feet_world": np.empty((n, 3)), "contact": np.empty(n, dtype=np.bool_), "body_pose": np.empty(6),
           "com_world": np.empty(3), "q": np.empty((n, 3))}
    KB.kinematic_sense(state, consts, *(out[f] for f in ("feet_world", "contact", "body_pose", "com_world", "q")))
    return out


@pytest.mark.parametrize("name,tol", [("quadruped", 1e-6), ("hexapod", 1e-6), ("hexapod", 1e-3),
                                      ("octopod", 1e-6)])
def test_plant_equals_the_numpy_walker_over_500_steps(name, tol):
    spec = get_robot(name)
    rng = np.random.default_rng(21)
    qs = random_walk_q(spec, 501, rng)
    old = OKinematicBackend(spec, 0.02, tol)
    consts, state = KB.kinematic_consts(spec, tol), KB.kinematic_state(spec.n_legs)
    assert isinstance(consts.mass, MassModel) and consts.frames is K.leg_frames(spec)
    old.start(qs[0])
    KB.kinematic_start(qs[0], state, consts)
    n_fit = n_single = 0
    worst = max_yaw = max_xy = 0.0
    for k in range(501):
        if k:
            old.apply(qs[k])
            KB.kinematic_apply(qs[k], state, consts)
        a, b = old.read(), _sensed(state, consts, spec.n_legs)
        np.testing.assert_array_equal(b["contact"], a["contact"])
        for f in FIELDS:
            np.testing.assert_allclose(b[f], a[f], rtol=0, atol=1e-12, err_msg=f"{f} at step {k}")
            worst = max(worst, float(np.max(np.abs(b[f].astype(float) - a[f]))))
        held = int(np.count_nonzero(b["contact"]))
        n_fit += held >= 2
        n_single += held == 1
        max_yaw = max(max_yaw, abs(b["body_pose"][5]))
        max_xy = max(max_xy, float(np.linalg.norm(b["body_pose"][:2])))
    assert n_fit > 100 and n_single > 5
    assert max_yaw > 1e-2 and max_xy > 1e-2  # the body moved
    assert worst < 1e-13
    np.testing.assert_array_equal(state.feet_body, K.foot_body_from_q(spec, qs[-1]))


@pytest.mark.parametrize("k_pts", [1, 2, 3, 5, 7, 8, 9, 12, 17])
def test_rigid_fit_equals_the_numpy_fit(k_pts):
    rng = np.random.default_rng(23 + k_pts)
    for _ in range(50):
        src = rng.normal(scale=0.2, size=(k_pts, 2))
        dst = src @ rot(rng.normal()).T + rng.normal(size=2) + rng.normal(scale=1e-3, size=(k_pts, 2))
        yaw, t = KB.rigid_fit_2d(src, dst)
        yaw_o, t_o = o_rigid_fit_2d(src, dst)
        assert yaw == pytest.approx(yaw_o, abs=1e-14)
        np.testing.assert_allclose(t, t_o, rtol=0, atol=1e-14)


@pytest.mark.parametrize("name", ["quadruped", "hexapod", "octopod"])
def test_centre_of_mass_equals_the_numpy_formula(name):
    spec = get_robot(name)
    rng = np.random.default_rng(24)
    q = spec.neutral_q() + rng.normal(scale=0.3, size=(4, 50, spec.n_legs, 3))
    np.testing.assert_allclose(com_body(spec, q), o_com_body(spec, q), rtol=0, atol=1e-15)
    np.testing.assert_allclose(link_centres_hip(spec, q), o_link_centres_hip(spec, q), rtol=0, atol=1e-15)
    assert com_body(spec, q[0, 0]).shape == (3,)
    m = mass_model(spec)
    assert m is mass_model(spec) and m.total_mass == spec.total_mass_kg
    # an independent check: all the mass at the body origin and the link centres, summed by hand
    centres = K.body_from_hip(spec, np.moveaxis(link_centres_hip(spec, q[0, 0]), 1, 0))  # (3 links, N, 3)
    by_hand = np.einsum("lnk,l->k", centres, m.link_mass) / spec.total_mass_kg
    np.testing.assert_allclose(com_body(spec, q[0, 0]), by_hand, rtol=0, atol=1e-15)
