"""The optimal sway (a linear program over one cycle), the sway reference, the start perturbation
and the paired gains of Table 2."""

import math

import numpy as np
import pytest
from scipy import stats

from cpgait.errors import CpgaitError
from cpgait.experiments.table2 import DEFAULT_TARGET_PCT, gain_target
from cpgait.experiments.tables import paired_change
from cpgait.pipeline.config import WalkConfig
from cpgait.perturb import phase_offsets, pose_offset
from cpgait.pipeline.walk import run_walk
from cpgait.stability import geometry
from cpgait.stability.sway import optimal_sway

SQUARE = np.array([[0.1, 0.1], [0.1, -0.1], [-0.1, 0.1], [-0.1, -0.1]])


def test_a_free_sway_reaches_the_bound_and_a_fixed_one_the_margin_of_the_com():
    rng = np.random.default_rng(3)
    feet = SQUARE[None] + rng.uniform(-0.03, 0.03, (6, 4, 2))
    stance = np.ones((6, 4), bool)
    stance[2, 1] = stance[4, 3] = False
    com = np.array([0.02, -0.01])
    best = geometry.best_margin_series(feet, stance)[0]
    free = optimal_sway(feet, stance, com, (0.0, 0.0), 1.0, 0.0)
    assert free.margin == pytest.approx(best, abs=1e-9)            # any point at any instant: the bound
    fixed = optimal_sway(feet, stance, com, (0.0, 0.0), 1e-12, 0.0)
    assert fixed.margin == pytest.approx(geometry.ssm_series(np.broadcast_to(com, (6, 2)), feet, stance), abs=1e-9)


def test_the_sway_respects_its_range_and_slew_and_gains_with_them():
    # two alternating triangles: the COM must move between their centres
    feet = np.repeat(SQUARE[None], 40, axis=0)
    stance = np.ones((40, 4), bool)
    stance[:20, 0] = False
    stance[20:, 3] = False
    means = []
    for limit, slew in ((0.01, 0.001), (0.03, 0.002), (0.1, 0.01)):
        plan = optimal_sway(feet, stance, (0.0, 0.0), (0.0, 0.0), limit, slew)
        assert np.abs(plan.df).max() <= limit + 1e-9
        assert np.abs(np.diff(plan.df, axis=0, append=plan.df[:1])).max() <= slew + 1e-9   # closed cycle
        means.append(plan.mean_margin)
    assert means[0] < means[1] < means[2] <= geometry.best_margin_series(feet, stance)[0].mean() + 1e-9


def test_optimal_sway_refuses_bad_shapes():
    with pytest.raises(CpgaitError, match="must be"):
        optimal_sway(np.zeros((1, 4, 2)), np.ones((1, 4), bool), (0, 0), (0, 0), 0.01, 0.0)


def test_the_sway_reference_reaches_its_plan_on_the_kinematic_walker():
    none = run_walk(WalkConfig(beta=0.85, pcrg="none", duration_s=8.0)).metrics
    sway = run_walk(WalkConfig(beta=0.85, pcrg="sway", duration_s=8.0)).metrics
    assert sway["ssm_mean_mm"] > none["ssm_mean_mm"] + 5.0
    assert sway["ssm_min_mm"] > 0.0 and sway["speed_mps"] == pytest.approx(none["speed_mps"], rel=0.02)


def test_start_perturbations_are_seeded_and_bounded():
    a, b = phase_offsets(1, 6, 0.02), phase_offsets(2, 6, 0.02)
    assert np.array_equal(a, phase_offsets(1, 6, 0.02)) and not np.array_equal(a, b)
    assert np.abs(a).max() <= 0.02 and not phase_offsets(1, 6, 0.0).any()
    dx, dy, dyaw = pose_offset(5, 5.0, 2.0)
    assert abs(dx) <= 5e-3 and abs(dy) <= 5e-3 and abs(dyaw) <= math.radians(2.0)
    assert pose_offset(5, 0.0, 0.0) == (0.0, 0.0, 0.0)


def test_phase_jitter_changes_the_walk_and_is_refused_where_it_cannot_act():
    base = run_walk(WalkConfig(pcrg="none", duration_s=2.0)).arrays["phase"]
    jit = run_walk(WalkConfig(pcrg="none", duration_s=2.0, phase_jitter=0.02, seed=3)).arrays["phase"]
    d = np.abs((jit[0] - base[0] + 0.5) % 1.0 - 0.5)
    assert 0.0 < d.max() <= 0.02 + 1e-9
    with pytest.raises(CpgaitError, match="mujoco"):
        WalkConfig(pose_jitter_mm=5.0)


def test_paired_change_is_the_t_interval_of_the_per_repeat_changes():
    base, vals = [10.0, 12.0, 11.0, 9.0, 10.5], [11.0, 13.5, 12.0, 10.0, 11.2]
    g = paired_change(vals, base)
    ch = 100 * (np.array(vals) / np.array(base) - 1)
    lo, hi = stats.t.interval(0.95, len(ch) - 1, loc=ch.mean(), scale=stats.sem(ch))
    assert (g["mean"], g["lo"], g["hi"], g["n"]) == pytest.approx((ch.mean(), lo, hi, 5))
    assert paired_change([1.0, None], [2.0, 0.0]) == {"mean": -50.0, "lo": -50.0, "hi": -50.0, "std": None, "n": 1}
    assert paired_change([None], [1.0]) is None


def test_gain_targets_follow_the_chapter_then_the_bound():
    pub = {("row", "none"): 20.0, ("row", "ac"): 30.0}
    chapter = ("bfp", "ac", "cc")
    assert gain_target(pub, "row", "ac", 200.0, chapter) == pytest.approx(50.0)
    assert gain_target(pub, "row", "bfp", 200.0, chapter) == DEFAULT_TARGET_PCT
    assert gain_target(pub, "row", "ac", 30.0, chapter) == pytest.approx(15.0)   # the bound's gain is lower: half
    assert gain_target(pub, "row", "sway", 200.0, chapter) == pytest.approx(50.0)  # ours: the row's largest
