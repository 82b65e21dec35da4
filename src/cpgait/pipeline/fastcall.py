"""Calling a compiled kernel with arguments whose types do not change, without numba's dispatcher.

numba's dispatcher works out the types of every argument on every call before it picks the
compiled version. For the step loop's namedtuples of some hundred arrays that costs more than the
work of a few kinematic control steps (docs/benchmarks.md). A walk's stages keep their types for
its whole life: the namedtuples are immutable, and a stage that changes is a new namedtuple. So the
compiled version is looked up once for a set of argument types (:func:`entry_point`), and called
through its entry point (the wrapper that unboxes the arguments): what makes a robot's
:class:`cpgait.pipeline.robot.Robot` from its named tuples. With ``NUMBA_DISABLE_JIT=1`` the
kernel is plain Python and is called as it is. A kernel of plain arrays and numbers gains nothing:
the dispatcher types those in C.
"""

from __future__ import annotations

import numpy as np

#: kernel -> {argument fingerprint: entry point} (:func:`entry_point`).
_ENTRIES: dict = {}


def _fingerprint(x, typeof):
    """A hashable key of ``x`` that two values share exactly when numba types them alike: an
    ndarray's dtype, dimensions, layout flags and writeability (what numba's ``typeof`` reads), a
    tuple's class and its members' keys, a Python float, bool or int of under 32 bits (float64,
    boolean, intp) its class, and anything else its numba type itself (``typeof``)."""
    if type(x) is np.ndarray:
        f = x.flags
        return (x.dtype, x.dtype.isalignedstruct, x.ndim, f.c_contiguous, f.f_contiguous, f.writeable)
    if isinstance(x, tuple):
        return (type(x), tuple([_fingerprint(v, typeof) for v in x]))
    tx = type(x)
    if tx is float or tx is bool or (tx is int and x.bit_length() < 32):   # float64, boolean, intp
        return tx
    t = typeof(x)
    if t is None:
        raise TypeError(f"numba cannot type {type(x).__name__}")
    return t


def types_key(args: tuple):
    """A hashable key that two argument tuples share exactly when numba types them alike (each
    value's :func:`_fingerprint`), or None for a value numba types its own way."""
    try:
        from numba.core.typing.typeof import Purpose, typeof
        return tuple([_fingerprint(a, lambda v: typeof(v, Purpose.argument)) for a in args])
    except (ImportError, AttributeError, TypeError, ValueError):   # (a numba without these internals: no key)
        return None


def entry_point(kernel, args: tuple, key=False):
    """The compiled version of ``kernel`` (a numba dispatcher) for the types of ``args``, as a
    callable taking the same arguments (compiled, or loaded from the cache, on first use); the
    kernel itself when numba's JIT is disabled.

    numba's ``typeof`` of a namedtuple of some hundred arrays costs milliseconds (it builds and
    interns a type per array), paid whenever a walk's stage is rebuilt (an environment's action
    changing the gait); the arguments' :func:`_fingerprint` is a fraction of that, so the entry
    point found for a set of types is kept under their fingerprint and typeof runs once per set.
    ``key``: the arguments' :func:`types_key` where the caller has it already.

    The look-up reads numba's dispatcher internals (``typeof_pyval``, ``overloads``, the compile
    result's ``entry_point``; tested with numba 0.68); where a numba release lacks them the kernel
    itself is returned, so a walk runs the same, through numba's own dispatch."""
    if not hasattr(kernel, "overloads"):   # NUMBA_DISABLE_JIT: a plain function
        return kernel
    if key is False:   # not given: worked out here
        key = types_key(args)
    known = _ENTRIES.setdefault(kernel, {})
    if key is not None and key in known:
        return known[key]
    try:
        sig = tuple(kernel.typeof_pyval(a) for a in args)
        found = kernel.overloads.get(sig)
        call = found.entry_point if found is not None else kernel.compile(sig)
    except AttributeError:   # a numba whose dispatcher lacks these internals: its own dispatch, slower, the same result
        call = kernel
    if key is not None:
        known[key] = call
    return call
