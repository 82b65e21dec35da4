"""The PD servos of an imported robot follow each control period's reference as a trajectory
(issue 25): the reference ramps from the last period's to this one at the velocity that takes, and
the velocity enters the derivative term; the built-ins' servos hold each reference (their damping
is the motor's own)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from cpgait.backends.mujoco import kernel as K                      # noqa: E402
import cpgait                                                       # noqa: E402
from cpgait.pipeline.walk import make_backend                       # noqa: E402
from cpgait.cli import main                                         # noqa: E402
from cpgait.robots import get_robot, load_robot_toml               # noqa: E402

MODELS = Path(__file__).parent / "models"


def _servo_ctrl(be, q):
    """The model's ctrl of the leg servos, in cpgait angles (leg order)."""
    mp = be._mp
    return np.array([be.data.ctrl[mp.actuator[i, k]] for i in range(mp.actuator.shape[0]) for k in range(3)]) \
        * mp.joint_sign + mp.joint_offset


def _step_response(be, q_start, dq):
    """Start at ``q_start`` (N, 3), command ``q_start + dq`` for one period; the ctrl after its
    first and last physics step."""
    be.start(q_start)
    q_ref = q_start.ravel() + dq
    mp = be._mp
    K.control_period(mp, 1, 0, q_ref, be.sense)
    first = _servo_ctrl(be, q_ref)
    K.control_period(mp, mp.n_substeps - 1, 1, q_ref, be.sense)
    return first, _servo_ctrl(be, q_ref), q_ref


@pytest.mark.physics
def test_an_imported_robots_pd_servo_follows_the_reference_as_a_trajectory(tmp_path):
    out = tmp_path / "dog.toml"
    assert main(["robots", "--import", str(MODELS / "dog12.xml"), "--out", str(out), "--no-check-walk"]) == 0
    robot = load_robot_toml(out)
    cfg = cpgait.resolve(cpgait.WalkConfig(robot=str(out), backend="mujoco"))
    be = make_backend(cfg, robot)
    try:
        m, mp = be.model, be._mp
        servos = mp.actuator.ravel()
        kp, kv = m.actuator_gainprm[servos, 0], -m.actuator_biasprm[servos, 2]
        assert np.all(kv > 0) and mp.ref_lead == pytest.approx(kv / kp)
        q0 = cpgait.build(cfg).state.q_ref.reshape(robot.n_legs, 3).copy()
        dq = np.full(q0.size, 0.01)                         # [rad] a step of every reference
        first, last, q_ref = _step_response(be, q0, dq)
        v = dq / mp.dt
        n = mp.n_substeps
        assert first == pytest.approx(q0.ravel() + dq / n + mp.ref_lead * v, abs=1e-9)    # 1/n of the way
        assert last == pytest.approx(q_ref + mp.ref_lead * v, abs=1e-9)                  # all of it at the end
        assert mp.q_last == pytest.approx(q_ref)            # the next period starts from here
    finally:
        be.close()


@pytest.mark.physics
def test_a_builtin_servo_holds_each_reference_over_its_period():
    robot = get_robot("quadruped")
    cfg = cpgait.resolve(cpgait.WalkConfig(backend="mujoco"))
    be = make_backend(cfg, robot)
    try:
        assert np.all(be._mp.ref_lead == 0.0)
        q0 = cpgait.build(cfg).state.q_ref.reshape(robot.n_legs, 3).copy()
        first, last, q_ref = _step_response(be, q0, np.full(q0.size, 0.01))
        assert first == pytest.approx(q_ref, abs=1e-12) and last == pytest.approx(q_ref, abs=1e-12)
    finally:
        be.close()
