"""cpgait: Central Pattern Generator gaits for legged robots.

The package follows the chapter's split of walking into a temporal subsystem (when each leg
moves: :mod:`cpgait.temporal`, :mod:`cpgait.gaits`, :mod:`cpgait.companding`) and a spatial
subsystem (where each foot goes: :mod:`cpgait.spatial`, :mod:`cpgait.kinematics`).

The library's front door (each name is imported on first use, so ``import cpgait`` stays light)::

    import cpgait
    result = cpgait.walk(robot="hexapod", gait="tripod", backend="mujoco", duration_s=10)
    result.metrics["speed_mps"], result.arrays["feet_world"]     # docs/output.md
    cpgait.robot("quadruped").leg_names                          # a robot: built-in, or a TOML path
    walk = cpgait.Walk(cpgait.build(cfg), cpgait.make_backend(cfg, cpgait.get_robot(cfg.robot)))  # step by step
    cpgait.write_walk_bag("runs/bag", result)                   # a ROS 2 bag (the ros extra)
"""

__version__ = "0.1.0"

from . import _numba_cache as _cache   # noqa: E402  (before any compiled function loads its cache)

_cache.refresh()

#: Public name -> the module that defines it.
_EXPORTS = {
    "WalkConfig": "cpgait.pipeline.config", "resolve": "cpgait.pipeline.config",
    "run_walk": "cpgait.pipeline.walk", "Walk": "cpgait.pipeline.walk", "WalkResult": "cpgait.pipeline.walk",
    "make_backend": "cpgait.pipeline.walk", "build": "cpgait.pipeline.build",
    "get_robot": "cpgait.robots", "load_robot_toml": "cpgait.robots",
    "get_gait": "cpgait.gaits", "gait_names": "cpgait.gaits",
    "run_sweep": "cpgait.experiments.sweep", "expand_grid": "cpgait.experiments.sweep",
    "write_walk_bag": "cpgait.ros.bag",
    "CpgaitError": "cpgait.errors",
}

__all__ = sorted([*_EXPORTS, "walk", "robot", "optimize", "__version__"])


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'cpgait' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return __all__


def walk(config=None, **fields):
    """Run one walk and return its :class:`~cpgait.pipeline.walk.WalkResult` (``.metrics``,
    ``.arrays``): ``config`` a :class:`~cpgait.pipeline.config.WalkConfig`, a configuration file
    (a TOML or a run's metrics.json) or None, and any field of the configuration as a keyword in its
    unit (``robot="hexapod"``, ``duration_s=10``, ``backend="mujoco"``; ``cpgait walk --help``
    lists them); nothing is written."""
    from .pipeline.config import FIELDS, WalkConfig, from_dict, read_config_file, resolve
    from .pipeline.walk import run_walk
    if isinstance(config, WalkConfig):
        base = {spec.name: getattr(config, spec.name) for spec in FIELDS}
    else:
        base = read_config_file(config) if config is not None else {}
    return run_walk(resolve(from_dict({**base, **fields})))


def robot(name: str):
    """A robot by name (``quadruped``, ``hexapod``, ...) or robot TOML path: its
    :class:`~cpgait.robots.spec.RobotSpec` (legs, geometry, masses, servos)."""
    from .robots import get_robot
    return get_robot(name)


def optimize(space, out_dir, **kwargs):
    """Find the best gait parameters by CMA-ES, or with lists of objectives the Pareto front by NSGA-II
    (the ``pareto`` extra): :func:`cpgait.experiments.optimize.optimize`
    (``space`` a search-file path, its dict or a parsed :class:`~cpgait.experiments.search_space.Space`;
    the keyword arguments ``budget``, ``workers``, ``backend``, ``address``, ``seed``, ``popsize``,
    ``progress``). Returns the summary record; the outputs are in ``out_dir``."""
    from .experiments.optimize import optimize as _optimize
    return _optimize(space, out_dir, **kwargs)
