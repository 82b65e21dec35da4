"""How the kinematics' kernels are compiled (numba's options) and the arrays they are compiled for."""

from __future__ import annotations

import numpy as np


# The per-leg functions that take the legs' constants (``frames``, ``c``: named tuples of arrays) are
# inlined into their callers (``inline="always"``): a call would cost the reference counts of every
# array, more than the arithmetic. The arithmetic on scalars is a plain compiled call, which LLVM
# inlines itself: numba's inlining types and lowers every copy again, and inlining those too cost a
# third more of the step loop's cold compile for no run-time gain (docs/benchmarks.md#cold-start-issue-23).
_INLINE = dict(cache=True, inline="always")
_LEG = dict(cache=True)


def _arrays(*arrays):
    # not flagged read-only: numba types a read-only array through a slow path on every call
    return [np.ascontiguousarray(a) for a in arrays]


def _rows(arr, width: int) -> np.ndarray:
    """``arr (..., width)`` as a C-contiguous float ``(m, width)`` array."""
    return np.ascontiguousarray(arr, dtype=float).reshape(-1, width)
