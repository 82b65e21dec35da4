"""Calling a compiled kernel with arguments whose types do not change, without numba's dispatcher.

numba's dispatcher works out the types of every argument on every call before it picks the
compiled version. For the step loop's namedtuples of some hundred arrays that costs more than the
work of a few kinematic control steps (docs/benchmarks.md). A walk's stages keep their types for
its whole life: the namedtuples are immutable, and a stage that changes is a new namedtuple. So the
compiled version is looked up once for a set of argument objects (:class:`FixedCall`), and called
through its entry point (the wrapper that unboxes the arguments) until one of those objects is
replaced. With ``NUMBA_DISABLE_JIT=1`` the kernel is plain Python and is called as it is. A kernel
of plain arrays and numbers gains nothing: the dispatcher types those in C.
"""

from __future__ import annotations


def entry_point(kernel, args: tuple):
    """The compiled version of ``kernel`` (a numba dispatcher) for the types of ``args``, as a
    callable taking the same arguments (compiled, or loaded from the cache, on first use); the
    kernel itself when numba's JIT is disabled."""
    if not hasattr(kernel, "overloads"):   # NUMBA_DISABLE_JIT: a plain function
        return kernel
    sig = tuple(kernel.typeof_pyval(a) for a in args)
    found = kernel.overloads.get(sig)
    return found.entry_point if found is not None else kernel.compile(sig)


class FixedCall:
    """``kernel(*args)`` for arguments whose objects in positions ``fixed`` (indices) stay the
    same from call to call: the entry point is looked up again only when one of them is another
    object (by identity). The other arguments must keep their types (ints, floats)."""

    def __init__(self, kernel, fixed: tuple[int, ...]):
        self.kernel, self.fixed = kernel, tuple(fixed)
        self._objects: tuple = ()
        self._call = None

    def __call__(self, *args):
        call = self._call
        for i, known in zip(self.fixed, self._objects):
            if args[i] is not known:
                call = None
                break
        if call is None:
            self._call = call = entry_point(self.kernel, args)
            self._objects = tuple(args[i] for i in self.fixed)
        return call(*args)
