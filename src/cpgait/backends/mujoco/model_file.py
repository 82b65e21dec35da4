"""A user's model file (MJCF or URDF) read with MuJoCo, never edited: the kinematic tree as plain
numbers (:class:`ModelTree`) for :mod:`cpgait.robots.imported` to find the legs in.

MuJoCo compiles URDF itself. For a URDF, the compiler keeps the bodies of fixed joints
(``fusestatic`` off: a foot link stays a body named as the link) and the visual geometry; these
are settings of the compiled copy in memory, the file is only read.

Errors (one line, naming the file): a file MuJoCo cannot read or compile (not a model, a missing
mesh, a URDF with zero masses: MuJoCo's own first line of the reason is quoted).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from ...errors import CpgaitError, one_line

_KINDS = {int(mujoco.mjtJoint.mjJNT_FREE): "free", int(mujoco.mjtJoint.mjJNT_BALL): "ball",
          int(mujoco.mjtJoint.mjJNT_SLIDE): "slide", int(mujoco.mjtJoint.mjJNT_HINGE): "hinge"}


@dataclass(frozen=True)
class ModelTree:
    """The kinematic tree of a compiled model at its reference pose (``qpos0``, every hinge at 0),
    world frame, SI units.

    ``body_name (B,)``, ``body_parent (B,)`` (index, world = 0 is its own parent), ``body_pos (B, 3)``
    [m], ``body_rot (B, 3, 3)`` (body -> world), ``body_mass (B,)`` [kg]; ``joint_name``,
    ``joint_kind`` ('hinge' | 'slide' | 'ball' | 'free'), ``joint_body (J,)``, ``joint_anchor (J, 3)``
    [m], ``joint_axis (J, 3)`` (unit), ``joint_range (J, 2)`` [rad] (NaN where unlimited);
    ``site_name``, ``site_body``, ``site_pos (S, 3)``; ``geom_name`` (may be ''), ``geom_body``,
    ``geom_pos (G, 3)``, ``geom_sphere_radius (G,)`` [m] (0 for other shapes), ``geom_box_half (G, 3)``
    [m] half sizes of boxes (0 for other shapes); ``home``: joint name ->
    angle [rad] of the ``home`` keyframe's hinges, or None; ``actuated``: joint name -> 'position'
    | 'motor' | 'other' for the joints the model's actuators drive.
    """

    path: str
    body_name: tuple
    body_parent: np.ndarray
    body_pos: np.ndarray
    body_rot: np.ndarray
    body_mass: np.ndarray
    joint_name: tuple
    joint_kind: tuple
    joint_body: np.ndarray
    joint_anchor: np.ndarray
    joint_axis: np.ndarray
    joint_range: np.ndarray
    site_name: tuple
    site_body: np.ndarray
    site_pos: np.ndarray
    geom_name: tuple
    geom_body: np.ndarray
    geom_pos: np.ndarray
    geom_sphere_radius: np.ndarray
    geom_box_half: np.ndarray
    home: dict | None
    actuated: dict


def _is_urdf(path: Path) -> bool:
    if path.suffix.lower() == ".urdf":
        return True
    try:
        head = path.read_text(encoding="utf-8", errors="replace")[:2000]
    except OSError:
        return False
    return "<robot" in head and "<mujoco" not in head


def load_spec(path) -> mujoco.MjSpec:
    """The :class:`mujoco.MjSpec` of a model file (MJCF or URDF), URDF with fixed-joint bodies and
    visuals kept (module docstring). Raises a one-line :class:`CpgaitError` naming the file."""
    p = Path(path)
    if not p.is_file():
        raise CpgaitError(f"model file {str(p)!r} does not exist")
    try:
        spec = mujoco.MjSpec.from_file(str(p))
    except (ValueError, RuntimeError) as exc:
        raise CpgaitError(f"model file {str(p)!r}: MuJoCo cannot read it as MJCF or URDF: "
                          f"{_first_line(exc)}") from None
    if _is_urdf(p):
        spec.compiler.fusestatic = False
        spec.compiler.discardvisual = False
    return spec


def _first_line(exc) -> str:
    text = str(exc).strip().splitlines()
    line = one_line(text[0] if text else type(exc).__name__)
    return line[len("Error: "):] if line.startswith("Error: ") else line


def compile_spec(spec: mujoco.MjSpec, path) -> mujoco.MjModel:
    """Compile ``spec`` read from ``path``; MuJoCo's refusal as a one-line :class:`CpgaitError`."""
    try:
        return spec.compile()
    except (ValueError, RuntimeError) as exc:
        raise CpgaitError(f"model file {str(path)!r}: MuJoCo cannot compile it: {_first_line(exc)}") from None


def _actuated(m: mujoco.MjModel) -> dict:
    out = {}
    for a in range(m.nu):
        if m.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT:
            continue
        name = m.joint(int(m.actuator_trnid[a, 0])).name
        gain, bias = m.actuator_gainprm[a], m.actuator_biasprm[a]
        if m.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE and bias[1] < 0 and gain[0] > 0:
            out[name] = "position"
        elif m.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_NONE:
            out[name] = "motor"
        else:
            out[name] = "other"
    return out


def read_tree(path) -> ModelTree:
    """Load the model file at ``path`` and return its :class:`ModelTree`."""
    m = compile_spec(load_spec(path), path)
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    home = None
    key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home")
    if key >= 0:
        home = {m.joint(j).name: float(m.key_qpos[key, m.jnt_qposadr[j]])
                for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE}
    rng = np.where(m.jnt_limited[:, None].astype(bool), m.jnt_range, np.nan)
    radius = np.where(m.geom_type == mujoco.mjtGeom.mjGEOM_SPHERE, m.geom_size[:, 0], 0.0)
    box = np.where((m.geom_type == mujoco.mjtGeom.mjGEOM_BOX)[:, None], m.geom_size, 0.0)
    return ModelTree(
        path=str(path),
        body_name=tuple(m.body(b).name for b in range(m.nbody)),
        body_parent=m.body_parentid.copy(), body_pos=d.xpos.copy(), body_rot=d.xmat.reshape(-1, 3, 3).copy(),
        body_mass=m.body_mass.copy(),
        joint_name=tuple(m.joint(j).name for j in range(m.njnt)),
        joint_kind=tuple(_KINDS[int(t)] for t in m.jnt_type), joint_body=m.jnt_bodyid.copy(),
        joint_anchor=d.xanchor.copy(), joint_axis=d.xaxis.copy(), joint_range=rng.astype(float),
        site_name=tuple(m.site(s).name for s in range(m.nsite)), site_body=m.site_bodyid.copy(),
        site_pos=d.site_xpos.copy(),
        geom_name=tuple(m.geom(g).name for g in range(m.ngeom)), geom_body=m.geom_bodyid.copy(),
        geom_pos=d.geom_xpos.copy(), geom_sphere_radius=radius.astype(float),
        geom_box_half=box.astype(float),
        home=home, actuated=_actuated(m),
    )
