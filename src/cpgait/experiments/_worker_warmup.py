"""Imported once in the sweep pool's forkserver (never by users): tie the forkserver's life to the
sweep's (:func:`~cpgait.experiments.executors.die_with_parent`), import cpgait and run tiny walks,
so that every forked worker starts with the numba kernels already loaded from the on-disk cache
(~1 s per worker otherwise, paid again in each worker's first trial).

Only single-threaded kernels are meant to run here (a batch of one), but compiling on a cold
cache can still start numba's threading layer, and GNU OpenMP aborts the children of a process that
used it ("fork() called from a process already using GNU OpenMP"). So the forkserver, and the
workers it forks, use a fork-safe layer (TBB where installed, else numba's workqueue); workers run
one robot per trial, on the serial kernels, so this costs them nothing. Any failure is ignored:
the workers then load the kernels themselves.
"""

import os
import sys

os.environ["NUMBA_THREADING_LAYER"] = "forksafe"
if "numba" in sys.modules:  # numba read its environment already: set the layer before first use
    sys.modules["numba"].config.THREADING_LAYER = "forksafe"

try:   # the forkserver ends with the sweep that started it (SIGKILL included), and with it the workers
    from .executors import die_with_parent
    die_with_parent()
except Exception:   # an optimisation of clean-up, never a reason to fail
    pass

try:
    from ..pipeline.walk import run_walk
    from ..pipeline.config import WalkConfig, resolve

    run_walk(resolve(WalkConfig(duration_s=0.05)))
    run_walk(resolve(WalkConfig(backend="mujoco", pcrg="bfp", duration_s=0.06, settle_s=0.0)))  # the compiled loop
except Exception:   # a warm-up is an optimisation, never a reason to fail
    pass
