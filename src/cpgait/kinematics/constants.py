"""The constants of the leg kinematics: tolerances, the topology codes and the settings of the
damped least-squares IK (the compiled kernels read them as compile-time constants)."""

from __future__ import annotations

import numpy as np


LIMIT_TOL_RAD = 1e-9
"""Joint angles this far outside a limit still count as inside (round-off of IK)."""

REACH_TOL_M = 1e-12
"""Reach tolerance [m] before a target counts as beyond the femur-tibia reach."""

_MISS_TOL_M = 1e-9
_TWO_PI = 2.0 * np.pi
_AXIS_TOL_M = 1e-12   # a boundary candidate this far behind the coxa axis still counts (round-off)

TOPOLOGIES = ("yaw-pitch-pitch", "roll-pitch-pitch", "generic")
"""Leg topologies; the index is the code the compiled kernels dispatch on (``LegFrames.topology``)."""

GENERIC = 2
"""The code of the ``generic`` topology: any 3-hinge chain, FK by rotations, IK by damped least squares."""

DLS_MAX_ITER = 8
"""Iteration cap of the damped least-squares IK in the step loop (warm-started from the last step's angles)."""

DLS_COLD_ITER = 100
"""Iteration cap of the damped least-squares IK started from a leg's seed angles (the numpy API)."""

DLS_TOL_M = 1e-10
"""The damped least-squares IK stops once the foot is this close to its target [m]."""

DLS_DAMPING = 1e-3
"""Initial damping of the damped least-squares IK, relative to the diagonal of J^T J (Marquardt);
divided by 5 after every step that lowers the error, multiplied by 10 after one that does not."""
