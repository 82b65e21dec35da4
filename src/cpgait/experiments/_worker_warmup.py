"""Imported once in the sweep pool's forkserver (never by users): import cpgait and run a tiny walk,
so that every forked worker starts with the numba kernels already loaded from the on-disk cache
(~1 s per worker otherwise, paid again in each worker's first trial).

Only single-threaded kernels run here (a batch of one), so no threading layer is started before
the fork. Any failure is ignored: the workers then load the kernels themselves.
"""

try:
    from ..walk import run_walk
    from ..walk_config import WalkConfig

    run_walk(WalkConfig(duration_s=0.05))
except Exception:   # a warm-up is an optimisation, never a reason to fail
    pass
