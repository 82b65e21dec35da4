"""The contact metrics of a walk (cpgait.pipeline.metrics_contact) and the planned loads of the
servo-compliance feedforward (cpgait.spatial.compliance): definitions on hand-made traces, statics
against an independent solution."""

from itertools import combinations

import numpy as np
import pytest

from cpgait.errors import CpgaitError
from cpgait.pipeline import metrics_contact as M
from cpgait.spatial.compliance import planned_loads
from cpgait.stability.geometry import CONTACT_THRESHOLD_N, loaded_centre_of_pressure

SQUARE = np.array([[0.1, 0.1], [0.1, -0.1], [-0.1, 0.1], [-0.1, -0.1]])   # LF RF LH RH


def _trace():
    # 10 steps, 2 legs; leg 0 in stance for steps 0-5, leg 1 for steps 4-9
    stance = np.zeros((10, 2), dtype=bool)
    stance[:6, 0] = True
    stance[4:, 1] = True
    force = np.where(stance, 5.0, 0.0)
    force[5, 0] = 0.2          # a stance foot unloaded (1 of 12 stance samples)
    force[6, 0] = 3.0          # a swing foot dragging (1 of 8 swing samples)
    force[7, 0] = 0.5          # exactly the threshold: not loaded
    return stance, force


def test_definitions_on_a_hand_made_trace():
    stance, force = _trace()
    assert M.swing_contact_fraction(stance, force) == pytest.approx(1 / 8)
    assert M.stance_unloaded_fraction(stance, force) == pytest.approx(1 / 12)
    # step 5: leg 0 planned down but unloaded -> 1 of 10 steps short of planned support
    assert M.support_deficit_fraction(stance, force) == pytest.approx(1 / 10)
    rows = np.arange(10) >= 6
    assert M.swing_contact_fraction(stance, force, rows=rows) == pytest.approx(1 / 4)
    assert M.stance_unloaded_fraction(stance, force, rows=rows) == 0.0
    m = M.contact_metrics(stance, force)
    assert m["contact_threshold_n"] == CONTACT_THRESHOLD_N == 0.5


def test_an_extra_loaded_swing_foot_does_not_make_up_for_an_unloaded_stance_foot():
    stance = np.array([[True, True, False]])
    force = np.array([[5.0, 0.0, 5.0]])
    assert M.support_deficit_fraction(stance, force) == 1.0


def test_empty_denominators_give_nan_and_bad_shapes_raise():
    stance = np.ones((4, 3), dtype=bool)
    assert np.isnan(M.swing_contact_fraction(stance, np.ones((4, 3))))
    with pytest.raises(CpgaitError, match="force has shape"):
        M.stance_unloaded_fraction(stance, np.ones((4, 2)))
    with pytest.raises(CpgaitError, match="rows has shape"):
        M.stance_unloaded_fraction(stance, np.ones((4, 3)), rows=np.ones(3, dtype=bool))


def test_swing_contact_by_progress_locates_the_scuff():
    stance = np.ones((40, 1), dtype=bool)
    stance[10:20, 0] = False           # one transfer of 10 steps
    force = np.where(stance, 5.0, 0.0)
    force[19, 0] = 2.0                 # lands a step early
    by = M.swing_contact_by_progress(stance, force, bins=10)
    np.testing.assert_allclose(by, [0] * 9 + [1])


def test_statics_loads_are_the_barycentric_coordinates():
    tri = SQUARE[[0, 1, 2]]
    f = M.statics_loads(np.array([0.0, 0.0]), tri, 10.0)
    np.testing.assert_allclose(f.sum(), 10.0)
    np.testing.assert_allclose(f @ tri, [0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(f, [0.0, 5.0, 5.0], atol=1e-12)   # the COM on the RF-LH diagonal
    f = M.statics_loads(np.array([0.05, 0.0]), tri, 10.0)         # inside: every foot loaded
    assert np.all(f > 0)
    f = M.statics_loads(np.array([-0.05, -0.05]), tri, 10.0)      # outside: a negative load
    assert f.min() < 0
    assert np.all(np.isnan(M.statics_loads(np.zeros(2), np.array([[0, 0], [1, 0], [2, 0.0]]), 1.0)))


def _lp_min_unloaded(c, p, w, thr):
    """Independent answer: the largest set of feet that can all carry > thr (scipy LP)."""
    from scipy.optimize import linprog
    n = len(p)
    a = np.vstack([np.ones(n), p[:, 0], p[:, 1]])
    b = w * np.array([1.0, c[0], c[1]])
    for k in range(n, -1, -1):
        for sub in combinations(range(n), k):
            lo = np.zeros(n)
            lo[list(sub)] = thr + 1e-6 * w
            if linprog(np.zeros(n), A_eq=a, b_eq=b, bounds=list(zip(lo, [None] * n)), method="highs").status == 0:
                return n - k
    return None


def test_four_foot_statics_matches_a_linear_programme():
    rng = np.random.default_rng(3)
    for trial in range(60):
        p = SQUARE + rng.normal(scale=0.02, size=(4, 2))
        c = rng.normal(scale=0.04, size=2)
        thr = [0.5, 2.0, 4.0][trial % 3]
        expected = _lp_min_unloaded(c, p, 16.0, thr)
        if expected is None:
            continue
        got = M.statics_min_unloaded(c, p, 16.0, thr)
        assert int(got.sum()) == expected


def test_five_and_six_foot_statics_match_a_linear_programme():
    """Five or more feet: the least-norm shortcut (every foot loaded) and the programme agree with
    the independent LP, on supports that load every foot and on ones that cannot."""
    rng = np.random.default_rng(5)
    hexagon = 0.12 * np.array([[np.cos(a), np.sin(a)] for a in np.linspace(0, 2 * np.pi, 7)[:-1]])
    all_loaded = 0
    for trial in range(60):
        n = 5 + trial % 2
        p = hexagon[:n] + rng.normal(scale=0.015, size=(n, 2))
        c = rng.normal(scale=[0.02, 0.06][trial % 4 // 2], size=2)
        thr = [0.5, 2.0, 3.5][trial % 3]
        expected = _lp_min_unloaded(c, p, 16.0, thr)
        if expected is None:
            continue
        got = M.statics_min_unloaded(c, p, 16.0, thr)
        assert int(got.sum()) == expected, (trial, c, thr)
        all_loaded += expected == 0
    assert 10 < all_loaded < 55   # supports that load every foot, and ones that cannot


def test_statics_unloaded_fraction_of_a_crawl_with_the_com_on_a_diagonal():
    # three feet, COM on the RF-LH diagonal: the third foot (LF) carries nothing
    stance = np.array([[True, True, True, False]] * 4)
    feet = np.broadcast_to(SQUARE, (4, 4, 2))
    com = np.zeros((4, 2))
    un = M.statics_unloaded(stance, com, feet, 16.0)
    np.testing.assert_array_equal(un[0], [True, False, False, False])
    assert M.statics_unloaded_fraction(stance, com, feet, 16.0) == pytest.approx(1 / 3)
    # four feet around the COM: a distribution loads all of them
    stance4 = np.ones((4, 4), dtype=bool)
    assert M.statics_unloaded_fraction(stance4, com, feet, 16.0) == 0.0


def test_planned_loads_balance_the_weight_and_follow_the_ramps():
    feet = np.column_stack([SQUARE, np.full(4, -0.09)])
    w = 16.0
    # four feet, equal reference forces: the symmetric distribution
    f = planned_loads(feet, np.full(4, 4.0), w)
    np.testing.assert_allclose(f, 4.0)
    # one foot ramping out: its load falls with its reference, the statics still balance
    for r in (3.0, 1.0, 0.1):
        ref = np.array([r, 4.0, 4.0, 4.0])
        f = planned_loads(feet, ref, w)
        np.testing.assert_allclose(f.sum(), w)
        np.testing.assert_allclose(f @ SQUARE, [0.0, 0.0], atol=1e-9)
    f_small = planned_loads(feet, np.array([0.01, 4.0, 4.0, 4.0]), w)
    assert f_small[0] < 0.05
    # three feet: determinate, whatever the reference forces
    f3 = planned_loads(feet, np.array([1.0, 5.0, 2.0, 0.0]), w)
    np.testing.assert_allclose(f3, [0.0, 8.0, 8.0, 0.0], atol=1e-9)
    # fewer than three feet: the reference forces themselves
    np.testing.assert_allclose(planned_loads(feet, np.array([8.0, 0.0, 0.0, 8.0]), w), [8.0, 0, 0, 8.0])


def test_loaded_centre_of_pressure_ignores_feet_under_the_threshold():
    feet = SQUARE
    forces = np.array([8.0, 0.0, 0.4, 8.0])       # LH at 0.4 N is not a support foot
    cop = loaded_centre_of_pressure(feet, forces, np.zeros(2))
    np.testing.assert_allclose(cop, [0.0, 0.0], atol=1e-12)   # on the LF-RH segment, not pulled to LH
    np.testing.assert_allclose(loaded_centre_of_pressure(feet, np.zeros(4), np.array([1.0, 2.0])), [1.0, 2.0])


# ---- the servo-compliance feedforward in the controller, and the walk it gives --------------------

def test_leg_compliance_resolves_per_backend():
    from cpgait.pipeline.config import WalkConfig, resolve
    from cpgait.spatial.compliance import MUJOCO_LEG_COMPLIANCE_MM_N
    assert WalkConfig().leg_compliance_mm_n is None                          # chosen by resolve()
    assert resolve(WalkConfig(backend="kinematic")).leg_compliance_mm_n == 0.0      # ideal servos
    assert resolve(WalkConfig(backend="mujoco")).leg_compliance_mm_n == MUJOCO_LEG_COMPLIANCE_MM_N
    assert resolve(WalkConfig(backend="mujoco", leg_compliance_mm_n=0.0)).leg_compliance_mm_n == 0.0
    assert resolve(WalkConfig(leg_compliance_mm_n=0.3)).leg_compliance_mm_n == 0.3
    with pytest.raises(CpgaitError, match="leg.compliance"):
        WalkConfig(backend="mujoco", leg_compliance_mm_n=-1.0)


def test_the_compliance_stage_lowers_each_support_foot_by_its_planned_deflection():
    """The step loop's references: each planned-support foot c x its planned load (from the
    planned feet and reference forces) below the plan; the plan itself (feet, q) unchanged."""
    from cpgait.kinematics import foot_body_from_q
    from cpgait.pipeline.build import build
    from cpgait.pipeline.config import WalkConfig, resolve
    from cpgait.pipeline.walk import Walk
    c = 0.4e-3
    walks = [Walk(build(resolve(WalkConfig(leg_compliance_mm_n=v, duration_s=1.0, pcrg="none")))) for v in (0.0, c * 1e3)]
    for w in walks:
        w.start()
    robot = walks[0].built.robot
    weight = robot.total_mass_kg * 9.81
    for k in range(30):
        q_ideal, q_comp = (w.step_once(k, 0.0) for w in walks)
        a, b = walks[0].built.state, walks[1].built.state
        np.testing.assert_array_equal(a.feet, b.feet)                       # the plan is the same
        feet, ref = a.feet[0], a.ref[0]
        np.testing.assert_allclose(foot_body_from_q(robot, q_ideal), feet, atol=1e-9)
        loads = planned_loads(feet, ref, weight)
        low = foot_body_from_q(robot, q_comp)
        np.testing.assert_allclose(low[:, 2] - feet[:, 2], -c * loads, atol=1e-9)
        np.testing.assert_allclose(low[:, :2], feet[:, :2], atol=1e-9)
        stance = a.cphase[0] < 0.5
        assert np.all(loads[~stance] == 0.0)                                 # feet in transfer keep their path
        np.testing.assert_allclose(loads.sum(), weight, rtol=1e-9)


@pytest.mark.physics
@pytest.mark.parametrize("kw", [dict(), dict(beta=0.85, pcrg="ac"), dict(robot="hexapod", gait="tripod", pcrg="bfp")],
                         ids=["crawl", "beta 0.85 AC", "hexapod tripod BFP"])
def test_the_physics_robot_walks_the_commanded_gait(kw):
    """Issue 12's targets, on a short walk: swing feet carry no load (<= 2 % of transfer time),
    support feet are unloaded at most 5 points more often than the plan's statics predicts, the
    body at the planned height within 1.5 mm, the margin from one definition of support >= 0."""
    from cpgait.pipeline.config import WalkConfig
    from cpgait.pipeline.walk import run_walk
    m = run_walk(WalkConfig(backend="mujoco", duration_s=8.0, **kw)).metrics
    assert not m["fell"]
    assert m["swing_contact_fraction"] <= 0.02
    assert m["stance_unloaded_fraction"] <= m["statics_unloaded_fraction"] + 0.05
    assert abs(m["body_height_error_mm"]) < 1.5
    assert m["ssm_negative_fraction"] == 0.0          # the COP of the loaded feet never leaves their hull
