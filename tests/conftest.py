"""Set-up shared by every test module.

Under pytest-xdist (the README's test command runs ``-n 2``) each worker process keeps numba's
compiled kernels in a cache of its own, ``.numba-cache/<worker>/`` in the repository (ignored by
git), through ``NUMBA_CACHE_DIR``, which the CLI processes and sweep pools a test starts inherit:
numba's cache is not safe against two processes compiling the same kernel at once (numba issues
4807 and 10128: a cache so written makes later loads segfault), and two workers starting on a cold
cache would do just that. Set before any test module imports numba.
"""

import os
from pathlib import Path

_WORKER = os.environ.get("PYTEST_XDIST_WORKER")
if _WORKER and "NUMBA_CACHE_DIR" not in os.environ:
    os.environ["NUMBA_CACHE_DIR"] = str(Path(__file__).resolve().parent.parent / ".numba-cache" / _WORKER)
