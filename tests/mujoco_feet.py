"""MuJoCo's own foot positions for the import tests (only the tests use it)."""

from __future__ import annotations

import numpy as np


def home_feet_body(model_path, base: str, sites) -> np.ndarray:
    """The foot ``sites`` [m, frame of body ``base``] ``(n, 3)`` of the model's ``home`` keyframe."""
    import mujoco
    m = mujoco.MjModel.from_xml_path(str(model_path))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    mujoco.mj_kinematics(m, d)
    b = m.body(base).id
    return np.array([d.xmat[b].reshape(3, 3).T @ (d.site_xpos[m.site(s).id] - d.xpos[b]) for s in sites])
