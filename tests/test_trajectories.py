"""Properties of the parametric foot paths (cpgait.spatial.trajectories)."""

from __future__ import annotations

import numpy as np
import pytest

from cpgait.errors import CpgaitError
from cpgait.spatial.trajectories import (
    SHAPES,
    FootPath,
    foot_offset,
    foot_targets_body,
    max_reach,
    support_speed,
)

STROKE, HEIGHT = 0.06, 0.025
PATHS = [FootPath(s, STROKE, HEIGHT) for s in SHAPES]
NEUTRAL = np.array([[0.15, 0.12, -0.08], [0.15, -0.12, -0.08], [-0.15, 0.12, -0.08], [-0.15, -0.12, -0.08]])


def _compand(x, beta):
    """Eq. 4.1, written out independently of cpgait.companding."""
    return np.where(x <= beta, x / (2 * beta), x / (2 * (1 - beta)) + 0.5 * (1 - beta / (1 - beta)))


@pytest.mark.parametrize("path", PATHS, ids=SHAPES)
def test_support_is_a_straight_constant_speed_line_on_the_ground(path):
    c = np.linspace(0.0, 0.5, 201, endpoint=False)
    p = foot_offset(path, c)
    assert np.all(p[:, 1:] == 0.0)                       # y = 0, z = 0: on the ground
    dx = np.diff(p[:, 0])
    np.testing.assert_allclose(dx, dx[0], rtol=1e-9)      # constant speed
    assert dx[0] < 0                                      # backward
    np.testing.assert_allclose(p[0, 0], STROKE / 2)
    np.testing.assert_allclose(foot_offset(path, 0.5)[0], -STROKE / 2, atol=1e-12)


@pytest.mark.parametrize("path", PATHS, ids=SHAPES)
def test_path_is_continuous_and_closed(path):
    n = 20000
    c = np.linspace(0.0, 1.0, n + 1)                      # includes c = 1
    p = foot_offset(path, c)
    np.testing.assert_allclose(p[-1], p[0], atol=1e-12)   # closed
    # continuity: no step larger than the path length per sample times a small factor
    length = np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))
    steps = np.linalg.norm(np.diff(p, axis=0), axis=1)
    assert steps.max() < 5 * length / n
    # approaching the support/transfer boundary from both sides
    eps = 1e-9
    np.testing.assert_allclose(foot_offset(path, 0.5 - eps), foot_offset(path, 0.5), atol=1e-7)
    np.testing.assert_allclose(foot_offset(path, 1 - eps), foot_offset(path, 0.0), atol=1e-7)


@pytest.mark.parametrize("path", PATHS, ids=SHAPES)
def test_max_height_is_step_height_and_transfer_is_in_the_air(path):
    c = np.linspace(0.5, 1.0, 4001)[1:-1]
    z = foot_offset(path, c)[:, 2]
    assert np.all(z > 0)
    np.testing.assert_allclose(z.max(), HEIGHT, rtol=1e-6)
    assert max_reach(path) >= STROKE / 2 - 1e-12


@pytest.mark.parametrize("path", [p for p in PATHS if p.shape != "bezier"], ids=lambda p: p.shape)
def test_polygonal_transfer_is_traversed_at_constant_speed(path):
    c = np.linspace(0.5, 1.0, 5001)
    steps = np.linalg.norm(np.diff(foot_offset(path, c), axis=0), axis=1)
    # samples straddling a sharp corner, or on a rounded arc, give chords slightly shorter than
    # the arc length per step (relative chord error on an arc ~ (step / r)^2 / 24 < 1e-5 here)
    assert np.median(steps) == pytest.approx(steps.max(), rel=1e-5)
    assert np.mean(np.abs(steps - steps.max()) < 1e-5 * steps.max()) > 0.99


def test_rounded_lies_between_triangle_and_rectangle_and_is_inside_the_rectangle():
    rect = FootPath("rectangle", STROKE, HEIGHT)
    r = 0.01
    rounded = FootPath("rounded", STROKE, HEIGHT, corner_radius_m=r)
    p = foot_offset(rounded, np.linspace(0.5, 1.0, 3001))
    assert np.all(np.abs(p[:, 0]) <= STROKE / 2 + 1e-12)
    assert np.all(p[:, 2] <= HEIGHT + 1e-12)
    # points in a corner region lie on the quarter circle of radius r
    corner = (p[:, 0] > STROKE / 2 - r) & (p[:, 2] > HEIGHT - r)
    assert corner.any()
    dist = np.hypot(p[corner, 0] - (STROKE / 2 - r), p[corner, 2] - (HEIGHT - r))
    np.testing.assert_allclose(dist, r, rtol=1e-9)
    # the rounded path is strictly shorter than the rectangle's transfer
    lr = np.sum(np.linalg.norm(np.diff(foot_offset(rect, np.linspace(0.5, 1, 3001)), axis=0), axis=1))
    lo = np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))
    assert lo < lr


@pytest.mark.parametrize("beta", [0.5, 0.75, 0.85])
def test_bezier_has_zero_ground_velocity_at_lift_off_and_touch_down(beta):
    """Walk in time with companding: horizontal world foot velocity -> 0 at the transfer's ends,
    where the foot moves vertically (up at lift-off, down at touch-down)."""
    path = FootPath("bezier", STROKE, HEIGHT)
    f = 1.0
    v_body = support_speed(path, f, beta)

    def world(t):
        x = np.mod(f * t, 1.0)
        return foot_offset(path, _compand(x, beta), beta=beta) + np.stack(
            [v_body * t, 0 * t, 0 * t], axis=-1)

    dt = 1e-6
    v_support = (world(0.3 * beta + dt) - world(0.3 * beta)) / dt
    np.testing.assert_allclose(v_support, 0.0, atol=1e-6)       # support foot is still in the world
    v_scale = v_body
    for t_end, side in ((beta, +1), (1.0, -1)):                # lift-off (start of transfer), touch-down
        t0 = t_end + side * 1e-7
        v = (world(t0 + side * dt) - world(t0)) / (side * dt)
        assert np.linalg.norm(v[:2]) < 1e-3 * v_scale          # no horizontal motion in the world:
        assert side * v[2] > v_scale                           # the foot lifts / lands vertically
    # in the middle of the swing the foot does move in the world
    tm = beta + 0.5 * (1 - beta)
    assert np.linalg.norm((world(tm + dt) - world(tm)) / dt) > v_scale


def test_bezier_with_wrong_beta_does_not_match():
    """The matching condition really depends on beta (guards against a test that cannot fail)."""
    path = FootPath("bezier", STROKE, HEIGHT)
    beta = 0.8
    v_body = support_speed(path, 1.0, beta)
    dt = 1e-6
    t0 = beta + 1e-7
    c0, c1 = _compand(np.array([t0, t0 + dt]), beta)
    p = foot_offset(path, np.array([c0, c1]), beta=0.5)
    v = (p[1] - p[0]) / dt + np.array([v_body, 0, 0])
    assert np.linalg.norm(v) > 0.1 * v_body


def test_support_speed():
    path = FootPath("triangle", 0.05, 0.02)
    assert support_speed(path, 2.0, 0.75) == pytest.approx(0.05 * 2.0 / 0.75)
    with pytest.raises(CpgaitError, match="beta"):
        support_speed(path, 1.0, 1.0)
    with pytest.raises(CpgaitError, match="frequency_hz"):
        support_speed(path, 0.0, 0.5)


@pytest.mark.parametrize("path", PATHS, ids=SHAPES)
def test_targets_are_neutral_plus_offset_and_df_shifts_exactly(path):
    rng = np.random.default_rng(3)
    c = rng.random((50, 4))
    base = foot_targets_body(path, c, NEUTRAL)
    assert base.shape == (50, 4, 3)
    np.testing.assert_allclose(base, NEUTRAL + foot_offset(path, c), atol=1e-15)
    df = rng.normal(scale=0.01, size=(50, 2))
    shifted = foot_targets_body(path, c, NEUTRAL, df_xy=df)
    np.testing.assert_allclose(shifted[..., :2] - base[..., :2], np.broadcast_to(df[:, None, :], (50, 4, 2)),
                               atol=1e-15)
    np.testing.assert_array_equal(shifted[..., 2], base[..., 2])
    # a single df for all steps broadcasts
    one = foot_targets_body(path, c, NEUTRAL, df_xy=[0.01, -0.02])
    np.testing.assert_allclose(one - base, np.broadcast_to([0.01, -0.02, 0.0], base.shape), atol=1e-15)


@pytest.mark.parametrize("turn", [0.3, -0.6, 1.0])
def test_turning_support_feet_move_on_circles_about_a_common_centre(turn):
    path = FootPath("rectangle", STROKE, HEIGHT)
    c = np.linspace(0.0, 0.5, 101)[:, None] * np.ones((1, 4))
    p = foot_targets_body(path, c, NEUTRAL, turn_rate=turn)[..., :2]       # (101, 4, 2)
    rho = np.max(np.hypot(NEUTRAL[:, 0], NEUTRAL[:, 1]))
    centre = np.array([0.0, (1 - abs(turn)) * rho / turn])
    radius = np.linalg.norm(p - centre, axis=-1)                          # (101, 4)
    np.testing.assert_allclose(radius, np.broadcast_to(radius[0], radius.shape), rtol=1e-9)              # circles about the centre
    # mid-support is the neutral position
    np.testing.assert_allclose(p[50], NEUTRAL[:, :2], atol=1e-12)
    # every foot sweeps the same angle (a rigid body), in the sense opposite to the body's yaw
    ang = np.unwrap(np.arctan2(p[..., 1] - centre[1], p[..., 0] - centre[0]), axis=0)
    sweep = ang[-1] - ang[0]
    np.testing.assert_allclose(sweep, -turn * STROKE / rho, rtol=1e-9)
    # no foot's support arc is longer than the stroke
    arc = np.abs(sweep) * radius[0]
    assert np.all(arc <= STROKE + 1e-12)
    # the swing ends where the support starts (closed path)
    q0 = foot_targets_body(path, np.zeros(4), NEUTRAL, turn_rate=turn)
    q1 = foot_targets_body(path, np.full(4, 1 - 1e-10), NEUTRAL, turn_rate=turn)
    np.testing.assert_allclose(q1, q0, atol=1e-9)


def test_small_turn_rate_approaches_straight():
    path = FootPath("triangle", STROKE, HEIGHT)
    c = np.random.default_rng(0).random((20, 4))
    straight = foot_targets_body(path, c, NEUTRAL)
    bent = foot_targets_body(path, c, NEUTRAL, turn_rate=1e-9)
    np.testing.assert_allclose(bent, straight, atol=1e-9)
    assert not np.allclose(foot_targets_body(path, c, NEUTRAL, turn_rate=0.2), straight, atol=1e-4)
    # per-step turn rate array
    tr = np.linspace(-0.5, 0.5, 20)
    out = foot_targets_body(path, c, NEUTRAL, turn_rate=tr)
    np.testing.assert_allclose(out[7], foot_targets_body(path, c[7], NEUTRAL, turn_rate=tr[7]))


@pytest.mark.parametrize("kwargs, field", [
    (dict(shape="hexagon", stroke_m=0.05, step_height_m=0.02), "shape"),
    (dict(shape="triangle", stroke_m=0.0, step_height_m=0.02), "stroke_m"),
    (dict(shape="triangle", stroke_m=0.05, step_height_m=-1.0), "step_height_m"),
    (dict(shape="triangle", stroke_m=float("nan"), step_height_m=0.02), "stroke_m"),
    (dict(shape="rounded", stroke_m=0.05, step_height_m=0.02, corner_radius_m=0.03), "corner_radius_m"),
    (dict(shape="rounded", stroke_m=0.05, step_height_m=0.02, corner_radius_m=0.0), "corner_radius_m"),
    (dict(shape="rectangle", stroke_m=0.05, step_height_m=0.02, corner_radius_m=0.01), "corner_radius_m"),
])
def test_footpath_validation_names_the_field(kwargs, field):
    with pytest.raises(CpgaitError, match=field):
        FootPath(**kwargs)


def test_unknown_shape_lists_the_known_ones():
    with pytest.raises(CpgaitError) as err:
        FootPath("oval", 0.05, 0.02)
    for s in SHAPES:
        assert s in str(err.value)


def test_bad_inputs_of_the_target_functions():
    path = FootPath("triangle", STROKE, HEIGHT)
    with pytest.raises(CpgaitError, match="cphase"):
        foot_offset(path, [0.1, np.nan])
    with pytest.raises(CpgaitError, match="neutral_body"):
        foot_targets_body(path, np.zeros(4), NEUTRAL[:3])
    with pytest.raises(CpgaitError, match="df_xy"):
        foot_targets_body(path, np.zeros(4), NEUTRAL, df_xy=[0.1, 0.2, 0.3])
    with pytest.raises(CpgaitError, match="turn_rate"):
        foot_targets_body(path, np.zeros(4), NEUTRAL, turn_rate=1.5)
    with pytest.raises(CpgaitError, match="turn_rate"):
        foot_targets_body(path, np.zeros((5, 4)), NEUTRAL, turn_rate=np.zeros(3))
    with pytest.raises(CpgaitError, match="beta"):
        foot_offset(path, 0.2, beta=0.0)


def test_dataclass_is_frozen():
    path = FootPath("rounded", STROKE, HEIGHT)
    assert path.corner_radius_m == pytest.approx(0.25 * min(STROKE, HEIGHT))
    with pytest.raises(Exception):
        path.stroke_m = 1.0  # type: ignore[misc]


def test_bezier_clears_the_ground_early_in_the_transfer():
    """The height profile rises fast: a quarter of the step height after 5 % of the transfer (the
    loaded robot sinks a few mm: a slower rise scuffs the ground, issue 12)."""
    path = FootPath("bezier", STROKE, HEIGHT)
    for s in (0.05, 0.95):
        z = foot_offset(path, 0.5 + 0.5 * s, beta=0.75)[2]
        assert z > 0.25 * HEIGHT
    z = foot_offset(path, np.linspace(0.5, 1.0, 1001, endpoint=False), beta=0.75)[:, 2]
    assert z.max() == pytest.approx(HEIGHT, rel=1e-6) and z.min() >= 0.0
