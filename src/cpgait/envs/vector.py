"""Many robots in one process: ``num_envs`` :class:`~cpgait.envs.walker.CpgaitEnv` stepped by one
call, their step loops at once on a thread pool.

``gymnasium.make_vec("cpgait/QuadrupedKinematic-v0", num_envs=16)`` makes one (the registered ids'
``vector_entry_point``; ``vectorization_mode="sync"`` or ``"async"`` still give Gymnasium's own).
A :meth:`CpgaitVectorEnv.step` applies each robot's action, runs every robot's control steps on
``threads`` threads, then gathers
the observations into one ``(num_envs, obs_dim)`` array and the rewards, ``terminated`` and
``truncated`` into ``(num_envs,)`` arrays; ``info`` holds each key of the robots' infos as an array
with its ``_key`` mask (Gymnasium's vector convention).

The robots are split into ``threads`` groups of consecutive indices, each stepped on a thread of
its own: the compiled step loop releases the GIL, so the groups run in parallel on the machine's
cores, without the worker processes and the pickling of ``"async"`` (by default one thread per
:data:`ROBOTS_PER_THREAD` robots, up to the cores). On the kinematic walker a group is one call of
the batched controller (:class:`~cpgait.envs.batch.RobotBatch`: its robots' control steps and
observations in one compiled call); in MuJoCo each robot's walk runs its own chunk.

A robot whose episode ended (fell, or ``max_episode_steps`` policy steps) resets at the next step,
whose action it ignores: reward 0, its ``reset`` observation (Gymnasium's ``NEXT_STEP`` autoreset).
``reset(seed=s)`` seeds robot ``i`` with ``s + i`` (or ``seed[i]`` of a list).
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .batch import RobotBatch
from .walker import CpgaitEnv, _bad

#: The most robots one vector may hold (each has its own walk, trace and, in MuJoCo, simulator).
MAX_NUM_ENVS = 4096
#: Robots each thread steps at least, by default: handing the GIL between threads costs about a
#: kinematic robot's policy step, so two kinematic robots run faster on one thread than on two, and
#: eight faster on two (docs/benchmarks.md).
ROBOTS_PER_THREAD = 4


class CpgaitVectorEnv(VectorEnv):
    """``num_envs`` robots of the same keywords (:class:`~cpgait.envs.walker.CpgaitEnv`'s) stepped
    together (module docstring); ``max_episode_steps`` truncates each episode (None: never);
    ``threads``: the pool's size (default: the cores, but at least :data:`ROBOTS_PER_THREAD`
    robots a thread)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, *, max_episode_steps: int | None = None, threads: int | None = None,
                 **kwargs):
        if not isinstance(num_envs, (int, np.integer)) or not 1 <= num_envs <= MAX_NUM_ENVS:
            raise _bad("num_envs", num_envs, f"must be an integer in [1, {MAX_NUM_ENVS}]")
        if threads is not None and (not isinstance(threads, (int, np.integer)) or threads < 1):
            raise _bad("threads", threads, "must be an integer >= 1")
        if "horizon" in kwargs:
            raise _bad("horizon", kwargs["horizon"], "a vector truncates by max_episode_steps")
        if kwargs.get("render_mode") is not None:
            raise _bad("render_mode", kwargs["render_mode"], "a vector of robots does not render")
        self.num_envs = int(num_envs)
        try:
            self.envs = [CpgaitEnv(horizon=max_episode_steps, **kwargs) for _ in range(self.num_envs)]
        except ValueError as exc:   # the vector's own name for the episode length
            msg = str(exc)
            raise ValueError("max_episode_steps" + msg[len("horizon"):] if msg.startswith("horizon=") else msg) from None
        first = self.envs[0]
        self.single_action_space, self.single_observation_space = first.action_space, first.observation_space
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.obs_names = first.obs_names
        self.threads = int(threads) if threads is not None else \
            max(1, min(os.cpu_count() or 1, self.num_envs // ROBOTS_PER_THREAD))
        share = -(-self.num_envs // self.threads)   # each thread's robots (indices), in order
        self._groups = [range(i, min(i + share, self.num_envs)) for i in range(0, self.num_envs, share)]
        #: what steps each group: the batched controller (the kinematic walker), or walk by walk
        self._steppers = [(RobotBatch if first.batched else _WalkByWalk)([self.envs[i] for i in g])
                          for g in self._groups]
        self._pool = ThreadPoolExecutor(len(self._groups), thread_name_prefix="cpgait-env") \
            if len(self._groups) > 1 else None
        self._obs = np.zeros((self.num_envs,) + self.single_observation_space.shape, dtype=np.float32)
        self._rewards = np.zeros(self.num_envs)
        self._terminated = np.zeros(self.num_envs, dtype=bool)
        self._truncated = np.zeros(self.num_envs, dtype=bool)
        self._autoreset = np.zeros(self.num_envs, dtype=bool)

    def reset(self, *, seed: int | list | None = None, options: dict | None = None):
        if seed is None or isinstance(seed, (int, np.integer)):
            seeds = [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise _bad("seed", seed, f"must be None, an integer or a list of {self.num_envs} seeds")
        infos = []
        for i, (env, s) in enumerate(zip(self.envs, seeds)):
            self._obs[i], info = env.reset(seed=s, options=options)
            infos.append(info)
        self._autoreset[:] = False
        return self._obs.copy(), self._gathered(infos)

    def step(self, actions):
        actions = np.asarray(actions)
        if actions.shape != self.action_space.shape:
            raise _bad("actions", f"array of shape {actions.shape}", f"expected shape {self.action_space.shape}")
        resets = self._autoreset.copy()
        for i, env in enumerate(self.envs):
            if not resets[i]:
                env._begin(actions[i])
        steps = [(stepper, ~resets[g.start:g.stop]) for g, stepper in zip(self._groups, self._steppers)]
        if self._pool is None:
            _advance(steps[0])
        else:
            list(self._pool.map(_advance, steps))
        infos = []
        for i, env in enumerate(self.envs):
            if resets[i]:
                self._obs[i], info = env.reset()
                self._rewards[i], self._terminated[i], self._truncated[i] = 0.0, False, False
            else:
                self._obs[i], self._rewards[i], self._terminated[i], self._truncated[i], info = env._finish()
            infos.append(info)
        self._autoreset = self._terminated | self._truncated
        return (self._obs.copy(), self._rewards.copy(), self._terminated.copy(), self._truncated.copy(),
                self._gathered(infos))

    def _gathered(self, infos: list[dict]) -> dict:
        """The robots' infos in Gymnasium's vector form: each key an array over the robots with its
        ``_key`` mask. When every robot has the same keys of floats (every step that no robot ends
        by falling), one array holds them all, a column a key; otherwise robot by robot
        (``VectorEnv._add_info``, nested dicts too)."""
        keys = tuple(infos[0])
        if all(tuple(info) == keys for info in infos):
            rows = [list(info.values()) for info in infos]
            if all(type(v) is float for row in rows for v in row):
                values = np.array(rows)
                mask = np.ones(self.num_envs, dtype=np.bool_)
                out = {}
                for j, key in enumerate(keys):
                    out[key] = values[:, j]
                    out["_" + key] = mask.copy()
                return out
        out = {}
        for i, info in enumerate(infos):
            out = self._add_info(out, info, i)
        return out

    def close_extras(self, **kwargs):
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
        self._steppers = []   # the batches' references to the walks' arrays go with them
        for env in self.envs:
            env.close()


class _WalkByWalk:
    """A group of MuJoCo robots: each walk runs its own chunk (``Walk.run_to``, through the env)."""

    def __init__(self, envs):
        self.envs = envs

    def run(self, active: np.ndarray) -> None:
        for env, on in zip(self.envs, active):
            if on:
                env._advance()


def _advance(work) -> None:
    """One group's control steps: ``(stepper, active)``, its robots that step (bool)."""
    stepper, active = work
    stepper.run(active)
