"""Gymnasium environments: a policy sets the CPG's parameters, the compiled step loop walks
(:class:`~cpgait.envs.walker.CpgaitEnv`; ``docs/envs.md``).

Importing this package registers, with :func:`gymnasium.register`:

==================================  =========  ======
id                                  backend    robot
==================================  =========  ======
``cpgait/Quadruped-v0``             mujoco     quadruped
``cpgait/Hexapod-v0``               mujoco     hexapod
``cpgait/QuadrupedKinematic-v0``    kinematic  quadruped
``cpgait/HexapodKinematic-v0``      kinematic  hexapod
==================================  =========  ======

each with ``max_episode_steps`` :data:`MAX_EPISODE_STEPS` (policy steps), and
:class:`~cpgait.envs.vector.CpgaitVectorEnv` as its ``vector_entry_point``: ``gymnasium.make_vec(id,
num_envs=n)`` steps ``n`` robots in one process, on a thread pool (on the kinematic walker each
thread's robots in one call of the batched controller, :mod:`cpgait.envs.batch`). Only this package
imports gymnasium (the ``rl`` extra: ``pip install cpgait[rl]``).
"""

from __future__ import annotations

import gymnasium

from .vector import CpgaitVectorEnv
from .walker import CpgaitEnv

#: Policy steps per episode of the registered ids (20 s of walking at the default 10 Hz policy).
MAX_EPISODE_STEPS = 200

#: id -> the keywords of its :class:`CpgaitEnv`.
ENV_IDS = {
    "cpgait/Quadruped-v0": {"robot": "quadruped", "backend": "mujoco"},
    "cpgait/Hexapod-v0": {"robot": "hexapod", "backend": "mujoco"},
    "cpgait/QuadrupedKinematic-v0": {"robot": "quadruped", "backend": "kinematic"},
    "cpgait/HexapodKinematic-v0": {"robot": "hexapod", "backend": "kinematic"},
}

for _id, _kw in ENV_IDS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(_id, entry_point="cpgait.envs.walker:CpgaitEnv", max_episode_steps=MAX_EPISODE_STEPS,
                           kwargs=dict(_kw), vector_entry_point="cpgait.envs.vector:CpgaitVectorEnv")

__all__ = ["CpgaitEnv", "CpgaitVectorEnv", "ENV_IDS", "MAX_EPISODE_STEPS"]
