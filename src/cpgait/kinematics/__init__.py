"""Forward and inverse kinematics of the 3-DOF leg (coxa yaw, femur pitch, tibia pitch).

Convention (the MuJoCo model is built to match it; a physics test compares :func:`fk_hip` with
MuJoCo's foot sites to 1e-6):

* **Hip frame** of a leg: origin on the coxa (yaw) axis at the mount point, ``x`` along the mount
  direction (where the leg points at coxa angle 0), ``z`` up, ``y = z × x``. It is the body frame
  translated to ``mount_xyz_m[i]`` and rotated about ``z`` by ``mount_yaw_rad[i]``.
* **Joint angles** ``q = (q1, q2, q3)`` [rad]: ``q1`` coxa yaw about ``z`` (positive turns the leg
  counter-clockwise seen from above), ``q2`` femur pitch (positive raises the femur, the foot goes up),
  ``q3`` tibia pitch *relative to the femur* (positive = up as well). ``q = 0`` is the leg stretched
  straight out horizontally along the hip ``x`` axis. The femur joint sits ``L1`` out along the coxa
  link at the hip's height (no vertical offset).
* **FK**, with ``L1, L2, L3`` the coxa, femur and tibia lengths::

      rho = L1 + L2 cos q2 + L3 cos(q2 + q3)      (horizontal distance coxa axis -> foot)
      z   =      L2 sin q2 + L3 sin(q2 + q3)
      foot_hip = (rho cos q1, rho sin q1, z)

* **MJCF recipe** matching this: per leg a body at ``mount_xyz_m[i]`` turned by ``mount_yaw_rad[i]``
  about z; the coxa hinge there, axis ``(0, 0, 1)``; a child body at ``(L1, 0, 0)`` with the femur
  hinge, axis ``(0, -1, 0)`` (so a positive angle raises the link); a child at ``(L2, 0, 0)`` with the
  tibia hinge, axis ``(0, -1, 0)``; the foot site at ``(L3, 0, 0)``. At ``q = 0`` every link lies along
  the hip ``x`` axis.
* **Topologies** (``LegSpec.topology``; the same joint angles, FK and IK in the hip frame, only the
  hip frame's orientation in the body frame differs, a topology code the compiled kernels dispatch
  on, :data:`TOPOLOGIES`):

  - ``yaw-pitch-pitch`` (code 0): the hip frame as above, z up; the coxa turns about the vertical.
  - ``roll-pitch-pitch`` (code 1, a mammal's leg): the coxa axis is the body's x (hip abduction),
    the femur and tibia pitch about the body's -y: hip frame ``x = -z_body`` (the leg straight down
    at ``q = 0``), ``y = y_body``, ``z = x_body``, origin at the mount (mount yaws are 0). Positive
    coxa angles swing the foot towards +y (out for a left leg); ``knee = "down"`` (``q3 > 0``) bends
    the knee back.

  - ``generic`` (code 2): any other 3-hinge chain of an imported model (a tilted coxa axis, a
    yaw-roll-pitch leg, a lateral hip offset). The hip frame is the yaw-pitch-pitch one (z up, x
    along the mount yaw); each leg's chain is its own, in ``LegFrames.axes`` / ``links`` (the joint
    axes and the offsets joint -> joint -> foot at ``q = 0``): FK by rotations about the axes
    (product of exponentials, :func:`_chain`), IK by damped least squares (:func:`dls_ik`, joint
    limits clamped every iteration), warm-started from the leg's previous angles in the step loop
    (:data:`DLS_MAX_ITER` iterations) and from its seed (the neutral stance) in the numpy API
    (:data:`DLS_COLD_ITER`). Its workspace clamp is the nearest point the solver converges to (a
    local nearest point: the chain's workspace has no closed form); the closed forms dispatch first.

* **Knee branch**: ``knee="up"`` (the chapter's reptile-like sprawled posture, Fig. 3) puts the knee
  above the line femur-joint -> foot, i.e. ``q3 < 0``; ``knee="down"`` is the mirror, ``q3 > 0``.
  The coxa angle is always ``atan2(y, x)`` (the foot in front of the coxa axis, femur not flipped over).
* **Workspace**: the points reached with the knee branch of the leg, every joint inside
  ``[lower_rad, upper_rad]`` (inclusive, up to ``LIMIT_TOL_RAD``) and the foot outboard of the coxa
  axis (``rho >= 0``: a foot behind the coxa axis would be under the body). A target outside raises
  :class:`WorkspaceError`, or with ``clamp=True`` is replaced by the exact nearest reachable point: the
  workspace is the planar region bounded by four circle arcs (femur or tibia at a limit) swept about
  the coxa axis over the coxa range, so the nearest point is found in closed form.

All functions are vectorised over leading axes; lengths are metres, angles radians. Body-frame
functions take ``(..., n_legs, 3)`` arrays, legs in the order of :func:`cpgait.legs.leg_names`.

**Compiled kernels** (numba, ``cache=True``; with ``NUMBA_DISABLE_JIT=1`` the same source runs as
plain Python). They are the one implementation: the numpy API loops them.

* :func:`fk_hip_into` ``(l1, l2, l3, q (3,), out (3,))``: FK of one leg.
* :func:`ik_hip_into` ``(px, py, pz, c, q_out (3,)) -> (bad, miss_m)``: IK of one hip-frame target
  with the exact nearest-point clamp; ``c`` is the :class:`IKConsts` of ``ik_consts(leg, knee)``.
* :func:`hip_from_body_into` / :func:`body_from_hip_into` ``(frames, i, x, y, z, out (3,))`` and
  :func:`foot_body_into` ``(frames, i, q (3,), out (3,))``: the frames of leg ``i``, ``frames`` the
  :class:`LegFrames` of ``leg_frames(robot)``.
* :func:`q_from_feet_body_into` ``(frames, c, feet_body (N, 3), q_out (N, 3), bad_out (N,),
  miss_out (N,), max_iter)``: body-frame IK of every leg of one step.
* :func:`ik_leg_into` ``(frames, i, px, py, pz, c, q (3,), max_iter) -> (bad, miss_m)``: the IK of
  leg ``i`` dispatched on its topology (the generic leg starting from ``q``'s angles);
  :func:`dls_ik` the generic leg's damped least squares.

**Modules** (every public name is also this package's: ``from cpgait.kinematics import ik_hip``):

* :mod:`.constants`: the tolerances, :data:`TOPOLOGIES` and their codes, the damped least squares'
  iteration caps and damping.
* :mod:`.limits`: a leg's lengths, the joint limits of its knee branch, :func:`joint_margin_rad`.
* :mod:`.closed_form`: :class:`IKConsts` (:func:`ik_consts`), the closed-form FK and IK with the exact
  workspace clamp (:func:`fk_hip_into`, :func:`ik_hip_into`), :func:`fk_hip`, :func:`jacobian_hip`.
* :mod:`.generic`: the generic chain, :func:`generic_chains`, :func:`dls_ik`.
* :mod:`.frames`: :class:`LegFrames` (:func:`leg_frames`, :func:`topology_code`), hip frame <-> body
  frame (:func:`hip_from_mount`, :func:`hip_from_body_into`, :func:`hip_from_body`, :func:`hip_quat`, ...).
* :mod:`.body`: FK and IK of any leg dispatched on its topology (:func:`ik_leg_into`,
  :func:`foot_body_into`, :func:`q_from_feet_body_into`, :func:`foot_body_from_q`).
* :mod:`.workspace`: the numpy IK against the workspace (:func:`ik_hip`, :func:`q_from_foot_body`,
  :class:`WorkspaceError`, :func:`check_reachable`, the misses).
"""

from __future__ import annotations

from .body import foot_body_from_q, foot_body_into, ik_leg_into, q_from_feet_body_into
from .closed_form import IKConsts, fk_hip, fk_hip_into, ik_consts, ik_hip_into, jacobian_hip
from .constants import (DLS_COLD_ITER, DLS_DAMPING, DLS_MAX_ITER, DLS_TOL_M, GENERIC, LIMIT_TOL_RAD, REACH_TOL_M,
                        TOPOLOGIES)
from .frames import (ROLL_HIP_ROTATION, LegFrames, body_from_hip, body_from_hip_into, hip_from_body,
                     hip_from_body_into, hip_from_mount, hip_quat, leg_frames, mount_from_hip, topology_code)
from .generic import dls_ik, generic_chains
from .limits import joint_margin_rad
from .workspace import (WorkspaceError, check_reachable, ik_hip, q_from_foot_body, workspace_miss_body,
                        workspace_miss_hip)

__all__ = [
    "DLS_COLD_ITER", "DLS_DAMPING", "DLS_MAX_ITER", "DLS_TOL_M", "GENERIC", "IKConsts", "LIMIT_TOL_RAD", "LegFrames",
    "REACH_TOL_M", "ROLL_HIP_ROTATION", "TOPOLOGIES", "WorkspaceError", "body_from_hip", "body_from_hip_into",
    "check_reachable", "dls_ik", "fk_hip", "fk_hip_into", "foot_body_from_q", "foot_body_into", "generic_chains",
    "hip_from_body", "hip_from_body_into", "hip_from_mount", "hip_quat", "ik_consts", "ik_hip", "ik_hip_into",
    "ik_leg_into", "jacobian_hip", "joint_margin_rad", "leg_frames", "mount_from_hip", "q_from_feet_body_into",
    "q_from_foot_body", "topology_code", "workspace_miss_body", "workspace_miss_hip",
]
