"""The pressure-centre reference generators of section 5.1 (PCRG), one registry and one kernel.

:data:`PCRG_CODES` maps every kind to the code the compiled step loop passes; :func:`pcrg_point`
is each kind's implementation (the public, validated forms are
:func:`cpgait.stability.geometry.pcrg_reference` and ``pcrg_reference_batch``):

========  ====  =====================================================================================
kind      code  reference
========  ====  =====================================================================================
``none``  0     no force control: DF stays where it started
``bfp``   1     balanced forces point, Eq. 5.1: the feet weighted by their reference forces
``ac``    2     area centroid, Eq. 5.2, of the hull of the feet with a reference force > 0
``cc``    3     contour centroid, Eq. 5.3 (errata: the closed contour integral), of that hull
``sway``  4     cpgait's own, not the chapter's: the optimal planned sway (:mod:`cpgait.stability.sway`),
                the point of the DF = 0 feet where the centre of mass should stand at this phase of
                the cycle, from a linear program over the whole planned cycle (:func:`sway_point`)
========  ====  =====================================================================================

A new kind is one entry in :data:`PCRG_CODES` and one branch in :func:`pcrg_point` (or, for a
reference that needs more than the feet of this step, as ``sway``, in the step loop's feedback).

**The sway reference.** The centre of pressure of a statically walking robot follows its centre of
mass, and a centre of mass cannot jump: a reference that is best for the support of this instant
(as the BFP, AC, CC and the bound are) jumps at every lift-off and touch-down, and a loop with a
speed limit arrives late. ``sway`` plans instead, once per gait (and again at a gait or frequency
change), the DF trajectory over the whole cycle that keeps the largest mean margin of the planned
centre of mass inside the planned supports under the loop's DF range and slew-rate limit (the
body's speed limit): it moves the body towards the support that comes next before it comes, as far
and as fast as the loop may. The step loop reads it by leg 0's phase; the loop then applies it in
full (its planned DF is the feedforward) and its PI corrects the measured centre of pressure.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._geometry_kernel import _area_centroid, _contour_centroid, _hull

PCRG_NONE, PCRG_BFP, PCRG_AC, PCRG_CC, PCRG_SWAY = 0, 1, 2, 3, 4

#: Every PCRG kind and its code.
PCRG_CODES = {"none": PCRG_NONE, "bfp": PCRG_BFP, "ac": PCRG_AC, "cc": PCRG_CC, "sway": PCRG_SWAY}

#: The chapter's references (section 5.1); the others are cpgait's own.
CHAPTER_PCRG = ("bfp", "ac", "cc")

#: The kinds, references first (the CLI's choices).
PCRG_KINDS: tuple[str, ...] = tuple(sorted(PCRG_CODES, key=lambda k: (k == "none", PCRG_CODES[k])))


@njit(cache=True)
def pcrg_point(kind, feet, ref_f):
    """PCRG reference ``(x, y)`` [m] from feet ``(N, 3)`` (x, y used) and reference forces ``(N,)``
    (the geometry of :func:`cpgait.stability.geometry.pcrg_reference`); ``kind`` a code of
    :data:`PCRG_CODES` other than none (an unknown code raises)."""
    n = ref_f.shape[0]
    if kind == PCRG_BFP:
        total = 0.0
        for i in range(n):
            total += max(ref_f[i], 0.0)
        rx = ry = 0.0
        for i in range(n):
            w = max(ref_f[i], 0.0) / total if total > 0.0 else 1.0 / n
            rx += w * feet[i, 0]
            ry += w * feet[i, 1]
        return rx, ry
    px = np.empty(n)
    py = np.empty(n)
    m = np.int64(0)   # not the literal 0, for which numba would compile a _hull of its own
    for i in range(n):
        if ref_f[i] > 0.0:
            px[m], py[m] = feet[i, 0], feet[i, 1]
            m += 1
    if m == 0:
        for i in range(n):
            px[i], py[i] = feet[i, 0], feet[i, 1]
        m = n
    hx, hy, h = _hull(px, py, m)
    if kind == PCRG_AC:
        return _area_centroid(hx, hy, h)
    if kind == PCRG_CC:
        return _contour_centroid(hx, hy, h)
    raise ValueError("unknown PCRG code")


@njit(cache=True)
def sway_point(table, phase):
    """The ``sway`` reference ``(x, y)`` [m, body, at DF = 0] at leg 0's raw ``phase`` [cycle]: the
    periodic table (M, 2) of :func:`cpgait.pipeline.build.sway_table`, linearly interpolated."""
    m = table.shape[0]
    u = (phase % 1.0) * m
    i = int(u)
    f = u - i
    i = i % m
    j = (i + 1) % m
    return table[i, 0] + f * (table[j, 0] - table[i, 0]), table[i, 1] + f * (table[j, 1] - table[i, 1])


@njit(cache=True)
def pcrg_rows(kind, feet, ref_f, out):
    """PCRG references ``out`` (R, 2) [m] of feet (R, N, >= 2) and reference forces (R, N)."""
    for r in range(ref_f.shape[0]):
        out[r, 0], out[r, 1] = pcrg_point(kind, feet[r], ref_f[r])
