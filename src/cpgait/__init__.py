"""cpgait: Central Pattern Generator gaits for legged robots.

The package follows the chapter's split of walking into a temporal subsystem (when each leg
moves: :mod:`cpgait.temporal`, :mod:`cpgait.gaits`, :mod:`cpgait.companding`) and a spatial
subsystem (where each foot goes: :mod:`cpgait.spatial`, :mod:`cpgait.kinematics`).
"""

__version__ = "0.1.0"


def optimize(space, out_dir, **kwargs):
    """Find the best gait parameters by CMA-ES: :func:`cpgait.experiments.optimize.optimize`
    (``space`` a search-file path, its dict or a parsed :class:`~cpgait.experiments.optimize.Space`;
    the keyword arguments ``budget``, ``workers``, ``backend``, ``address``, ``seed``, ``popsize``,
    ``progress``). Returns the summary record; the outputs are in ``out_dir``."""
    from .experiments.optimize import optimize as _optimize
    return _optimize(space, out_dir, **kwargs)
