"""Options of the stage kernels, which only the compiled step loop (:mod:`cpgait.pipeline.step`)
calls, never Python: numba builds no CPython or C wrapper for them, which for a kernel taking named
tuples of tens of arrays is a large part of its cold compile (docs/benchmarks.md#cold-start-issue-23).
Such a kernel cannot be called from Python."""

#: ``@njit(**STAGE)``: cached, without the CPython and C wrappers.
STAGE = dict(cache=True, no_cpython_wrapper=True, no_cfunc_wrapper=True)
