"""The leg admittance (cpgait.stability.admittance) and the reference preview (Controller.plan_ahead)."""

import numpy as np
import pytest

from cpgait.errors import CpgaitError
from cpgait.stability.admittance import ForceDistribution, internal_forces
from cpgait.pipeline.config import WalkConfig

FEET = np.array([[0.2, 0.18], [0.2, -0.18], [0.0, 0.2], [0.0, -0.2], [-0.2, 0.18], [-0.2, -0.18]])


def test_internal_forces_change_neither_total_nor_cop():
    rng = np.random.default_rng(1)
    e = rng.normal(size=6)
    n = internal_forces(e, FEET)
    assert abs(n.sum()) < 1e-12 and np.allclose(n @ FEET, 0.0, atol=1e-12)
    assert np.allclose(internal_forces(n, FEET), n)  # a projection
    # an error that only moves the COP or the total has no internal part
    assert np.allclose(internal_forces(1.0 + 3.0 * FEET[:, 0] - FEET[:, 1], FEET), 0.0, atol=1e-12)
    assert np.all(internal_forces(e[:3], FEET[:3]) == 0.0)  # three feet: statically determinate


def test_admittance_retracts_the_overloaded_foot_and_decays_in_transfer():
    fd = ForceDistribution(1e-3, 0.015, 0.05, 0.02, min_feet=5)
    stance = np.ones(6, bool)
    ref = np.full(6, 3.0)
    forces = ref.copy()
    forces[[0, 5]] += 2.0   # one diagonal overloaded, the other unloaded: an internal error
    forces[[1, 4]] -= 2.0
    dz = fd.step(np.zeros(6), stance, forces, ref, FEET)
    assert dz[0] > 0 and dz[5] > 0 and dz[1] < 0 and dz[4] < 0  # + up: the overloaded feet retract
    stance[0] = False
    dz2 = fd.step(np.array([0.01, 0, 0, 0, 0, 0.0]), stance, ref, ref, FEET)
    assert dz2[0] == pytest.approx(0.01 * np.exp(-0.02 / 0.05))
    assert np.all(fd.step(np.full(6, 1.0), stance, ref, ref, FEET) <= 0.015)  # clipped to the limit
    four = np.array([True, True, False, False, True, True])  # below min_feet: no action
    assert np.all(fd.step(np.zeros(6), four, forces, ref, FEET) == 0.0)
    with pytest.raises(CpgaitError):
        ForceDistribution(1e-3, 0.015, 0.05, 0.02, min_feet=3)


def test_walk_config_validates_the_new_fields():
    for bad in ({"ref_window_s": -0.1}, {"ref_lead_s": -1.0}, {"force_ki_mm_ns": -1.0}, {"force_decay_s": 0.0},
                {"force_min_feet": 4.5}, {"force_limit_mm": 100.0}):
        with pytest.raises(CpgaitError):
            WalkConfig(**bad)


@pytest.mark.parametrize("robot,beta", [("quadruped", 0.85), ("hexapod", 0.8)])
def test_reference_preview_is_the_plan_the_walk_then_follows(robot, beta):
    """The step loop's preview (the planned feet ahead, DF = 0) equals the feet the walk has when
    it gets there (the locked CPG), here with DF held at 0 (no PI, no feedforward)."""
    from cpgait.pipeline.build import build
    from cpgait.pipeline.config import resolve
    from cpgait.pipeline.walk import Walk
    cfg = resolve(WalkConfig(robot=robot, beta=beta, pcrg="bfp", pi_kp=0.0, pi_ki=0.0, feedforward=0.0,
                             ref_window_s=0.2, ref_lead_s=0.1, duration_s=3.0))
    w = Walk(build(cfg))
    w.start()
    k0 = 40
    w.run_to(k0 + 1)
    scr, p = w.built.scratch, w.params
    planned = scr.p_feet.copy()
    w.run_to(w.n_steps)
    feet = w.arrays()["feet_body"]
    assert np.abs(w.arrays()["df"]).max() == 0.0
    for h, ahead in enumerate(p.horizons):
        j = int(round(ahead / cfg.dt))
        assert abs(ahead - j * cfg.dt) < 1e-12
        tol = 1e-9 if j == 0 else 1e-3   # the locked CPG: within a millimetre
        assert np.abs(planned[h] - feet[k0 + j]).max() < tol, (h, j)