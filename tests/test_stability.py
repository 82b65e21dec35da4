"""Stability geometry against an independent polygon library (shapely) and its own invariants."""

from __future__ import annotations

import numpy as np
import pytest

shapely = pytest.importorskip("shapely")
from shapely.geometry import LineString, MultiPoint, Point, Polygon  # noqa: E402

from cpgait.stability import geometry as st  # noqa: E402
from cpgait.errors import CpgaitError  # noqa: E402

N_CASES = 200


def _signed_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _random_cases(seed: int = 1):
    """Yield (feet (n, 2), shapely hull Polygon, query point (2,)) for random 3..8-foot sets."""
    rng = np.random.default_rng(seed)
    for _ in range(N_CASES):
        n = int(rng.integers(3, 9))
        centre = rng.uniform(-2.0, 2.0, size=2)
        feet = centre + rng.normal(scale=rng.uniform(0.05, 0.3), size=(n, 2))
        hull = MultiPoint([tuple(p) for p in feet]).convex_hull
        lo, hi = feet.min(axis=0), feet.max(axis=0)
        pad = 0.3 * (hi - lo)
        point = rng.uniform(lo - pad, hi + pad)
        yield feet, hull, point


def _shapely_ssm(hull: Polygon, point) -> float:
    pt = Point(*point)
    return hull.exterior.distance(pt) if hull.contains(pt) else -hull.distance(pt)


# ---------------------------------------------------------------------------------------------
# support polygon and SSM against shapely

def test_support_polygon_matches_shapely_convex_hull():
    for feet, hull, _ in _random_cases():
        poly = st.support_polygon(feet, np.ones(len(feet), bool))
        ref = np.array(hull.exterior.coords)[:-1]
        assert len(poly) == len(ref)
        assert _signed_area(poly) > 0.0                                  # counter-clockwise
        assert _signed_area(poly) == pytest.approx(hull.area, rel=1e-9)
        # same vertex set
        d = np.linalg.norm(poly[:, None, :] - ref[None, :, :], axis=-1)
        assert np.all(d.min(axis=1) < 1e-12)


def test_support_polygon_uses_only_feet_in_support():
    rng = np.random.default_rng(2)
    for _ in range(50):
        feet = rng.normal(size=(6, 2))
        mask = rng.random(6) < 0.6
        mask[:3] = True
        poly = st.support_polygon(feet, mask)
        ref = MultiPoint([tuple(p) for p in feet[mask]]).convex_hull
        assert Polygon(poly).symmetric_difference(ref).area < 1e-12 if len(poly) >= 3 else True
        for v in poly:   # every vertex is one of the support feet
            assert np.min(np.linalg.norm(feet[mask] - v, axis=1)) < 1e-15


def test_ssm_matches_shapely_distance_inside_and_outside():
    n_in = n_out = 0
    for feet, hull, point in _random_cases():
        poly = st.support_polygon(feet, np.ones(len(feet), bool))
        got = st.static_stability_margin(point, poly)
        want = _shapely_ssm(hull, point)
        assert got == pytest.approx(want, abs=1e-12)
        n_in += want > 0
        n_out += want < 0
        # either orientation of the input polygon
        assert st.static_stability_margin(point, poly[::-1]) == pytest.approx(got, abs=1e-12)
    assert n_in > 30 and n_out > 30                                       # both branches exercised


def test_ssm_series_equals_single_step_including_degenerate_rows():
    rng = np.random.default_rng(3)
    T, n = 400, 6
    feet = rng.normal(scale=0.2, size=(T, n, 2))
    mask = rng.random((T, n)) < 0.6
    mask[:10] = False                                   # rows with 0 feet
    mask[10:20] = False
    mask[10:20, 2] = True                               # 1 foot
    mask[20:30] = False
    mask[20:30, [1, 4]] = True                          # 2 feet
    feet[30:40, :, 1] = 0.5 * feet[30:40, :, 0] + 0.1   # all feet collinear
    feet[40:50, :, 0] = 0.05                            # all feet on a vertical line
    feet[50:60, 1] = feet[50:60, 0]                     # coincident feet
    mask[50:60, :2] = True
    feet[60:70, 2:4, 0] = feet[60:70, 0:1, 0]           # ties for the lowest x
    feet[70:80, :3] = [[0.0, 0.0], [0.2, 0.0], [0.1, 0.0]]   # a collinear vertex on an edge
    feet[70:80, 3] = [0.1, 0.2]
    mask[70:80, :4] = True
    points = rng.normal(scale=0.2, size=(T, 2))
    series = st.ssm_series(points, feet, mask)
    single = np.array([st.static_stability_margin(points[t], st.support_polygon(feet[t], mask[t]))
                       for t in range(T)])
    np.testing.assert_allclose(series, single, rtol=0, atol=1e-12)
    assert np.all(np.isfinite(series))
    assert np.all(series[:10] == st.NO_SUPPORT_SSM_M)
    assert np.all(series[10:40] <= 0.0)
    # leading axes other than (T,) and a single step
    np.testing.assert_allclose(st.ssm_series(points.reshape(20, 20, 2), feet.reshape(20, 20, n, 2),
                                             mask.reshape(20, 20, n)), series.reshape(20, 20), atol=1e-12)
    assert st.ssm_series(points[50], feet[50], mask[50]) == pytest.approx(single[50], abs=1e-12)


def test_ssm_is_invariant_under_rigid_motion():
    rng = np.random.default_rng(4)
    feet = rng.normal(scale=0.2, size=(200, 6, 2))
    mask = rng.random((200, 6)) < 0.7
    pts = rng.normal(scale=0.2, size=(200, 2))
    base = st.ssm_series(pts, feet, mask)
    a = 0.7
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    shift = np.array([1000.0, -250.0])                 # far from the origin: no loss of precision
    moved = st.ssm_series(pts @ rot.T + shift, feet @ rot.T + shift, mask)
    np.testing.assert_allclose(moved, base, atol=1e-9)


# ---------------------------------------------------------------------------------------------
# degenerate support: documented values

def test_three_collinear_feet_give_the_segment_and_minus_its_distance():
    feet = np.array([[0.0, 0.0], [0.1, 0.0], [0.3, 0.0], [5.0, 5.0]])
    mask = np.array([True, True, True, False])
    poly = st.support_polygon(feet, mask)
    assert poly.shape == (2, 2)
    assert {tuple(v) for v in poly} == {(0.0, 0.0), (0.3, 0.0)}
    assert st.static_stability_margin([0.2, 0.05], poly) == pytest.approx(-0.05)
    assert st.static_stability_margin([0.4, 0.0], poly) == pytest.approx(-0.1)   # on the line, past the end
    assert st.static_stability_margin([0.15, 0.0], poly) == 0.0                    # on the segment
    # a collinear polygon passed in directly behaves the same
    assert st.static_stability_margin([0.2, 0.05], feet[:3]) == pytest.approx(-0.05)
    np.testing.assert_allclose(st.area_centroid(feet[:3]), [0.15, 0.0])
    np.testing.assert_allclose(st.contour_centroid(poly), [0.15, 0.0])


def test_two_feet_one_foot_no_foot():
    feet = np.array([[0.0, 0.0], [0.2, 0.2], [1.0, -1.0], [3.0, 3.0]])
    two = st.support_polygon(feet, [True, True, False, False])
    assert two.shape == (2, 2)
    assert st.static_stability_margin([0.2, 0.0], two) == pytest.approx(-np.sqrt(0.02))
    one = st.support_polygon(feet, [False, False, True, False])
    np.testing.assert_array_equal(one, [[1.0, -1.0]])
    assert st.static_stability_margin([1.3, -0.6], one) == pytest.approx(-0.5)
    none = st.support_polygon(feet, [False] * 4)
    assert none.shape == (0, 2)
    assert st.static_stability_margin([0.0, 0.0], none) == st.NO_SUPPORT_SSM_M
    assert st.static_stability_margin([0.0, 0.0], none, no_support=-0.25) == -0.25
    # coincident feet are one foot
    dup = st.support_polygon(np.array([[0.1, 0.1]] * 3), [True] * 3)
    assert dup.shape == (1, 2)
    np.testing.assert_allclose(st.area_centroid(two), [0.1, 0.1])
    np.testing.assert_allclose(st.area_centroid(one), [1.0, -1.0])
    np.testing.assert_allclose(st.contour_centroid(one), [1.0, -1.0])


# ---------------------------------------------------------------------------------------------
# longitudinal margin

def test_longitudinal_margin_matches_shapely_chord():
    for feet, hull, point in _random_cases(seed=5):
        poly = st.support_polygon(feet, np.ones(len(feet), bool))
        got = st.longitudinal_stability_margin(point, poly)
        lo, hi = hull.bounds[0] - 1.0, hull.bounds[2] + 1.0
        chord = hull.intersection(LineString([(lo, point[1]), (hi, point[1])]))
        if chord.is_empty:
            want = -hull.distance(Point(*point))
        else:
            x0, _, x1, _ = chord.bounds
            want = min(point[0] - x0, x1 - point[0])
        assert got == pytest.approx(want, abs=1e-12)
        # never larger than the SSM in magnitude when inside: the x direction is one of all directions
        ssm = st.static_stability_margin(point, poly)
        if ssm > 0:
            assert got >= ssm - 1e-12


def test_longitudinal_margin_of_a_square():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert st.longitudinal_stability_margin([0.3, 0.5], square) == pytest.approx(0.3)
    assert st.longitudinal_stability_margin([1.2, 0.5], square) == pytest.approx(-0.2)
    assert st.longitudinal_stability_margin([0.5, 1.0], square) == pytest.approx(0.5)  # along the top edge
    assert st.longitudinal_stability_margin([0.5, 1.5], square) == pytest.approx(-0.5)  # line misses


# ---------------------------------------------------------------------------------------------
# PCRG: BFP, AC, CC

def test_area_and_contour_centroid_match_shapely_and_lie_inside():
    for feet, hull, _ in _random_cases(seed=6):
        poly = st.support_polygon(feet, np.ones(len(feet), bool))
        ac = st.area_centroid(poly)
        cc = st.contour_centroid(poly)
        np.testing.assert_allclose(ac, np.array(hull.centroid.coords[0]), atol=1e-12)
        np.testing.assert_allclose(cc, np.array(hull.exterior.centroid.coords[0]), atol=1e-12)
        assert st.static_stability_margin(ac, poly) > 0.0
        assert st.static_stability_margin(cc, poly) > 0.0
        np.testing.assert_allclose(st.area_centroid(poly[::-1]), ac, atol=1e-12)


def test_bfp_lies_in_the_hull_of_the_loaded_feet():
    rng = np.random.default_rng(7)
    for _ in range(N_CASES):
        n = int(rng.integers(2, 9))
        feet = rng.normal(scale=0.2, size=(n, 2))
        forces = rng.uniform(0.0, 10.0, n) * (rng.random(n) < 0.7)
        if not np.any(forces > 0):
            forces[0] = 1.0
        bfp = st.balanced_forces_point(feet, forces)
        loaded = MultiPoint([tuple(p) for p in feet[forces > 0]]).convex_hull
        assert loaded.distance(Point(*bfp)) < 1e-12
        # the COP is the same mechanism
        np.testing.assert_array_equal(st.centre_of_pressure(feet, forces), bfp)
        # zero-force legs do not matter wherever they are
        moved = feet.copy()
        moved[forces == 0] += 100.0
        np.testing.assert_allclose(st.balanced_forces_point(moved, forces), bfp, atol=1e-12)


def test_bfp_equal_forces_is_the_mean_and_all_zero_falls_back_to_the_mean():
    feet = np.array([[0.0, 0.0], [0.4, 0.0], [0.4, 0.2], [0.0, 0.2]])
    np.testing.assert_allclose(st.balanced_forces_point(feet, [3.0] * 4), [0.2, 0.1])
    np.testing.assert_allclose(st.balanced_forces_point(feet, [0.0] * 4), [0.2, 0.1])
    # a force twice as large pulls the point twice as far
    np.testing.assert_allclose(st.balanced_forces_point(feet, [2.0, 1.0, 0.0, 0.0]), [0.4 / 3, 0.0])
    # negative (noise) readings count as zero
    np.testing.assert_allclose(st.balanced_forces_point(feet, [1.0, -0.5, 0.0, 0.0]), [0.0, 0.0])


def test_pcrg_reference_uses_legs_with_positive_reference_force():
    rng = np.random.default_rng(8)
    for _ in range(50):
        feet = rng.normal(scale=0.2, size=(6, 2))
        ref = rng.uniform(1.0, 5.0, 6)
        ref[rng.permutation(6)[:2]] = 0.0
        poly = st.support_polygon(feet, ref > 0)
        np.testing.assert_allclose(st.pcrg_reference("ac", feet, ref), st.area_centroid(poly), atol=1e-14)
        np.testing.assert_allclose(st.pcrg_reference("cc", feet, ref), st.contour_centroid(poly), atol=1e-14)
        np.testing.assert_allclose(st.pcrg_reference("bfp", feet, ref),
                                   st.balanced_forces_point(feet, ref), atol=1e-14)
        # in_support removes legs as a zero force does
        mask = np.ones(6, bool)
        mask[np.argmax(ref)] = False
        for kind in ("bfp", "ac", "cc"):
            np.testing.assert_allclose(st.pcrg_reference(kind, feet, ref, in_support=mask),
                                       st.pcrg_reference(kind, feet, np.where(mask, ref, 0.0)), atol=1e-14)


def test_pcrg_reference_batch_equals_single_step():
    rng = np.random.default_rng(9)
    B = 300
    feet = rng.normal(scale=0.2, size=(B, 6, 2)) + rng.uniform(-5, 5, size=(B, 1, 2))
    ref = rng.uniform(0.5, 5.0, (B, 6)) * (rng.random((B, 6)) < 0.6)
    ref[:5] = 0.0                                             # fallback rows
    ref[5:10] = 0.0
    ref[5:10, 0] = 1.0                                        # one loaded leg
    ref[10:15] = 0.0
    ref[10:15, [0, 3]] = 1.0                                  # two loaded legs
    feet[15:20, :, 1] = 2.0 * feet[15:20, :, 0]               # collinear feet
    feet[20:25, 2] = feet[20:25, 1]                           # coincident feet
    for kind in ("bfp", "ac", "cc"):
        batch = st.pcrg_reference_batch(kind, feet, ref)
        single = np.array([st.pcrg_reference(kind, feet[b], ref[b]) for b in range(B)])
        np.testing.assert_allclose(batch, single, atol=1e-12)


def test_pcrg_kinds_and_errors():
    assert st.PCRG_KINDS == ("bfp", "ac", "cc", "sway", "none")
    feet = np.zeros((4, 2))
    with pytest.raises(CpgaitError, match="bfp, ac, cc"):
        st.pcrg_reference("centroid", feet, np.ones(4))
    with pytest.raises(CpgaitError, match="none"):
        st.pcrg_reference("none", feet, np.ones(4))
    with pytest.raises(CpgaitError, match="ref_forces"):
        st.pcrg_reference("ac", feet, np.ones(3))
    with pytest.raises(CpgaitError, match="feet_xy"):
        st.support_polygon(np.zeros((4, 3)), np.ones(4, bool))
    with pytest.raises(CpgaitError, match="in_support"):
        st.ssm_series(np.zeros((5, 2)), np.zeros((5, 4, 2)), np.ones((5, 3), bool))
    with pytest.raises(CpgaitError, match="point_xy"):
        st.static_stability_margin([0.0, np.nan], feet)
    with pytest.raises(CpgaitError, match="polygon"):
        st.area_centroid(np.zeros((0, 2)))


def test_vectorised_paths_agree_on_grid_feet_full_of_ties():
    """Feet on a 3 x 3 grid: many coincident, collinear and tied configurations."""
    rng = np.random.default_rng(10)
    T = 2000
    feet = 0.1 * rng.integers(0, 3, size=(T, 6, 2)).astype(float)
    mask = rng.random((T, 6)) < 0.7
    points = 0.1 * rng.integers(-1, 4, size=(T, 2)).astype(float)
    series = st.ssm_series(points, feet, mask)
    single = np.array([st.static_stability_margin(points[t], st.support_polygon(feet[t], mask[t]))
                       for t in range(T)])
    np.testing.assert_allclose(series, single, atol=1e-12)
    for t in range(0, T, 4):   # and against shapely, degenerate hulls included
        if not mask[t].any():
            assert single[t] == st.NO_SUPPORT_SSM_M
            continue
        hull = MultiPoint([tuple(p) for p in feet[t][mask[t]]]).convex_hull
        pt = points[t]
        want = _shapely_ssm(hull, pt) if isinstance(hull, Polygon) else -hull.distance(Point(*pt))
        assert single[t] == pytest.approx(want, abs=1e-12)
    forces = mask * rng.uniform(1.0, 2.0, (T, 6))
    for kind in ("ac", "cc"):
        batch = st.pcrg_reference_batch(kind, feet, forces)
        one = np.array([st.pcrg_reference(kind, feet[t], forces[t]) for t in range(T)])
        np.testing.assert_allclose(batch, one, atol=1e-12)


def test_best_margin_is_the_linear_programs_optimum_and_no_point_beats_it():
    """The largest inscribed circle against scipy's LP (max r s.t. each edge is >= r away), on random supports."""
    from scipy.optimize import linprog
    rng = np.random.default_rng(5)
    for feet, hull, q in _random_cases(seed=4):
        poly = st.support_polygon(feet, np.ones(len(feet), bool))
        if len(poly) < 3:
            continue
        r, centre = st.best_margin(poly[::-1])   # either orientation
        # edges of the CCW hull as a_i . p <= c_i, the distance inside c_i - a_i . p
        e = np.roll(poly, -1, axis=0) - poly
        normals = np.c_[e[:, 1], -e[:, 0]] / np.linalg.norm(e, axis=1)[:, None]   # outward
        lp = linprog([0, 0, -1], A_ub=np.c_[normals, np.ones(len(poly))], b_ub=np.sum(normals * poly, axis=1),
                     bounds=[(None, None), (None, None), (0, None)])
        assert lp.success
        assert r == pytest.approx(lp.x[2], abs=1e-10)
        assert st.static_stability_margin(centre, poly) == pytest.approx(r, abs=1e-10)
        assert Point(*centre).distance(hull.exterior) == pytest.approx(r, abs=1e-10)   # shapely agrees
        for p in np.r_[[q, st.area_centroid(poly)], rng.uniform(feet.min(0), feet.max(0), size=(20, 2))]:
            assert st.static_stability_margin(p, poly) <= r + 1e-12


def test_best_margin_of_known_shapes_and_degenerate_supports():
    assert st.best_margin([[0, 0], [4, 0], [0, 3]])[0] == pytest.approx(1.0)   # 3-4-5 triangle: inradius 1
    r, c = st.best_margin([[0, 0], [0.41, 0], [0.41, 0.36], [0, 0.36]])      # a rectangle: half its width
    assert r == pytest.approx(0.18) and c[1] == pytest.approx(0.18)
    assert st.best_margin([[1, 2], [3, 2]]) == (0.0, pytest.approx(np.array([2.0, 2.0])))
    assert st.best_margin([[1, 2]])[0] == 0.0
    assert st.best_margin(np.zeros((0, 2)))[0] == st.NO_SUPPORT_SSM_M
    assert st.best_margin(np.zeros((0, 2)), no_support=-5.0)[0] == -5.0


def test_best_margin_series_equals_single_steps():
    rng = np.random.default_rng(9)
    feet = rng.normal(scale=0.2, size=(300, 6, 2))
    mask = rng.random((300, 6)) < 0.7   # 0..6 feet down: every case, rows of different hull sizes in a row
    r, c = st.best_margin_series(feet.reshape(30, 10, 6, 2), mask.reshape(30, 10, 6))
    assert r.shape == (30, 10) and c.shape == (30, 10, 2)
    for t in range(300):
        r1, c1 = st.best_margin(st.support_polygon(feet[t], mask[t]))
        assert r.reshape(-1)[t] == pytest.approx(r1, abs=1e-12)
        np.testing.assert_allclose(c.reshape(-1, 2)[t], c1, atol=1e-12)
    with pytest.raises(CpgaitError, match="in_support"):
        st.best_margin_series(feet, mask[:, :5])
