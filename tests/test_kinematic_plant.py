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


@pytest.mark.parametrize("name,tol", [("quadruped", 1e-6), ("hexapod", 1e-6), ("hexapod", 1e-3),
                                      ("octopod", 1e-6)])
def test_plant_equals_the_numpy_walker_over_500_steps(name, tol):
    spec = get_robot(name)
    rng = np.random.default_rng(21)
    qs = random_walk_q(spec, 501, rng)
    old, new = OKinematicBackend(spec, 0.02, tol), KB.KinematicBackend(spec, 0.02, tol)
    old.start(qs[0])
    new.start(qs[0])
    n_fit = n_single = 0
    worst = max_yaw = max_xy = 0.0
    for k in range(501):
        if k:
            old.apply(qs[k])
            new.apply(qs[k])
        a, b = old.read(), new.read()
        assert b.t == pytest.approx(a["t"], abs=1e-12)
        np.testing.assert_array_equal(b.contact, a["contact"])
        for f in FIELDS:
            np.testing.assert_allclose(getattr(b, f), a[f], rtol=0, atol=1e-12, err_msg=f"{f} at step {k}")
            worst = max(worst, float(np.max(np.abs(getattr(b, f).astype(float) - a[f]))))
        held = int(np.count_nonzero(b.contact))
        n_fit += held >= 2
        n_single += held == 1
        max_yaw = max(max_yaw, abs(b.body_pose[5]))
        max_xy = max(max_xy, float(np.linalg.norm(b.body_pose[:2])))
    assert n_fit > 100 and n_single > 5
    assert max_yaw > 1e-2 and max_xy > 1e-2  # the body moved
    assert worst < 1e-13


def test_the_kernels_on_caller_owned_arrays_are_the_backend():
    spec = get_robot("hexapod")
    qs = random_walk_q(spec, 120, np.random.default_rng(22))
    backend = KB.KinematicBackend(spec, 0.01)
    consts, state = KB.kinematic_consts(spec), KB.kinematic_state(spec.n_legs)
    assert isinstance(consts.mass, MassModel) and consts.frames is K.leg_frames(spec)
    n = spec.n_legs
    feet, contact, pose, com, q = np.empty((n, 3)), np.empty(n, dtype=bool), np.empty(6), np.empty(3), np.empty((n, 3))
    backend.start(qs[0])
    KB.kinematic_start(qs[0], state, consts)
    for k in range(1, 120):
        backend.apply(qs[k])
        KB.kinematic_apply(qs[k], state, consts)
        KB.kinematic_sense(state, consts, feet, contact, pose, com, q)
        s = backend.read()
        for f, v in (("feet_world", feet), ("contact", contact), ("body_pose", pose), ("com_world", com), ("q", q)):
            np.testing.assert_array_equal(getattr(s, f), v)
    np.testing.assert_array_equal(state.feet_body, K.foot_body_from_q(spec, qs[-1]))


def test_read_returns_fresh_arrays_and_refuses_wrong_shapes():
    spec = get_robot("quadruped")
    backend = KB.KinematicBackend(spec, 0.02)
    backend.start(spec.neutral_q())
    s1 = backend.read()
    s1.q[:] = 0.0
    s1.feet_world[:] = 0.0
    s2 = backend.read()
    np.testing.assert_array_equal(s2.q, spec.neutral_q())
    assert s2.contact.all() and s2.contact.dtype == bool
    with pytest.raises(ValueError, match=r"q_ref.*\(\.\.\., 4, 3\)"):
        backend.apply(np.zeros((6, 3)))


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
