"""A user's model file (MJCF or URDF) read with MuJoCo, never edited: the kinematic tree as plain
numbers (:class:`ModelTree`) for :mod:`cpgait.robots.imported` to find the legs in.

MuJoCo compiles URDF itself. For a URDF, the compiler keeps the bodies of fixed joints
(``fusestatic`` off: a foot link stays a body named as the link); MuJoCo's URDF reader drops the
``<visual>`` elements, so a URDF robot is drawn by its collision geometry. These are settings of
the compiled copy in memory, the file is only read.

**Absent meshes and textures** (a model published without its mesh files, a URDF's ``package://`` paths, a
format MuJoCo does not read such as COLLADA ``.dae``): a mesh that only visual geoms use (neither
``contype`` nor ``conaffinity`` set) is dropped from the copy, with its geoms, and said in one note
(:attr:`ModelTree.notes`); a ``package://`` mesh is looked for where ROS would find its package
(:func:`resolve_package_uri`); a mesh that a collision geom uses is refused, naming the file, because
the feet and the body would then not touch the ground as the model says. An absent texture image
is dropped (its materials keep their colour), with a note.

Errors (one line, naming the file): a file MuJoCo cannot read or compile (not a model, a URDF with
zero masses: MuJoCo's own first line of the reason is quoted), an absent collision mesh.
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
    ``geom_pos (G, 3)``, ``geom_local (G, 3)`` [m] the geom's centre in its body's frame,
    ``geom_collides (G,)`` bool (``contype`` or ``conaffinity`` set), ``geom_sphere_radius (G,)``
    [m] (0 for other shapes), ``geom_box_half (G, 3)`` [m] half sizes of boxes (0 for other shapes);
    ``home``: joint name -> angle [rad] of the ``home`` keyframe's hinges, or None; ``actuated``:
    joint name -> 'position' | 'motor' | 'other' for the joints the model's actuators drive;
    ``notes``: one-line notes of what the copy in memory left out (absent visual meshes).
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
    geom_local: np.ndarray
    geom_collides: np.ndarray
    geom_sphere_radius: np.ndarray
    geom_box_half: np.ndarray
    home: dict | None
    actuated: dict
    notes: tuple = ()


def _is_urdf(path: Path) -> bool:
    if path.suffix.lower() == ".urdf":
        return True
    try:
        head = path.read_text(encoding="utf-8", errors="replace")[:2000]
    except OSError:
        return False
    return "<robot" in head and "<mujoco" not in head


def load_spec(path, notes: list | None = None) -> mujoco.MjSpec:
    """The :class:`mujoco.MjSpec` of a model file (MJCF or URDF), URDF with fixed-joint bodies kept,
    absent visual meshes dropped (module docstring; their note appended to ``notes``). Raises a
    one-line :class:`CpgaitError` naming the file."""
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
        visual = _urdf_visual_meshes(p)
        if visual:
            _note(notes, f"model file {str(p)!r}: {len(visual)} visual mesh(es) not drawn ({_listed(visual)}): "
                         f"MuJoCo's URDF reader drops visuals; the collision geometry is drawn")
    _drop_absent_meshes(spec, p, notes)
    _drop_absent_textures(spec, p, notes)
    return spec


def _note(notes: list | None, text: str) -> None:
    if notes is not None and text not in notes:
        notes.append(text)


def _listed(names, shown: int = 3) -> str:
    """The first ``shown`` of the distinct ``names``, sorted, and '...' for the rest."""
    names = sorted(set(names))
    return ", ".join(names[:shown]) + (", ..." if len(names) > shown else "")


def _urdf_visual_meshes(path: Path) -> list[str]:
    """The distinct mesh file names of a URDF's ``<visual>`` elements."""
    import xml.etree.ElementTree as ET
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):
        return []
    names = [m.get("filename", "") for v in root.iter("visual") for m in v.iter("mesh")]
    return sorted(set(n for n in names if n))


def resolve_package_uri(uri: str, model_path: Path) -> Path | None:
    """The file of a ROS ``package://NAME/rest`` URI: ``rest`` in the folder of package ``NAME``,
    found above the model file (the model inside its package, or beside it in a workspace's
    ``src/``), then on ``ROS_PACKAGE_PATH`` and under ``AMENT_PREFIX_PATH``'s ``share/``; None if it
    is in none of them."""
    import os
    name, _, rest = uri[len("package://"):].partition("/")
    roots = []
    for up in Path(model_path).resolve().parents:
        roots += [up] if up.name == name else []
        roots.append(up / name)
    for var, sub in (("ROS_PACKAGE_PATH", ""), ("AMENT_PREFIX_PATH", "share")):
        for d in filter(None, os.environ.get(var, "").split(os.pathsep)):
            roots.append(Path(d) / sub / name)
    for root in roots:
        f = root / rest
        if f.is_file():
            return f
    return None


def _mesh_path(spec: mujoco.MjSpec, path: Path, file: str) -> Path | None:
    """Where MuJoCo looks for a mesh ``file`` of the model at ``path``; None for a path it cannot
    open (a URDF ``package://`` URI, a format it does not read)."""
    if "://" in file or Path(file).suffix.lower() not in (".stl", ".obj", ".msh", ".ply"):
        return None
    f = Path(file)
    if f.is_absolute():
        return f
    return path.parent / (spec.meshdir or spec.compiler.meshdir or "") / f


def _drop_absent_textures(spec: mujoco.MjSpec, path: Path, notes: list | None) -> None:
    """Remove the textures whose image files are absent from ``spec`` (the materials that use them
    keep their colour); one note."""
    absent = []
    for tex in list(spec.textures):
        if tex.file:
            f = Path(tex.file)
            where = f if f.is_absolute() else path.parent / (spec.texturedir or "") / f
            if not where.is_file():
                absent.append(tex)
    if not absent:
        return
    names = {t.name for t in absent}
    for mat in spec.materials:
        refs = list(mat.textures)
        if any(r in names for r in refs):
            mat.textures = ["" if r in names else r for r in refs]
    _note(notes, f"model file {str(path)!r}: {len(absent)} texture(s) absent, drawn plain "
                 f"({_listed(t.file for t in absent)})")
    for tex in absent:
        spec.delete(tex)


def _drop_absent_meshes(spec: mujoco.MjSpec, path: Path, notes: list | None) -> None:
    """Remove the meshes whose files are absent (and the visual geoms that use them) from ``spec``;
    refuse one that a collision geom uses (module docstring)."""
    absent = {}
    for mesh in spec.meshes:
        if not mesh.file:
            continue
        if mesh.file.startswith("package://"):   # a ROS package's file: where the package is, if it is here
            found = resolve_package_uri(mesh.file, path)
            if found is not None:
                mesh.file = str(found)
        where = _mesh_path(spec, path, mesh.file)
        if where is None or not where.is_file():
            absent[mesh.name] = mesh.file
    if not absent:
        return
    dropped = []
    for g in list(spec.geoms):
        if g.type == mujoco.mjtGeom.mjGEOM_MESH and g.meshname in absent:
            if g.contype or g.conaffinity:
                body = g.parent.name
                raise CpgaitError(f"model file {str(path)!r}: collision mesh {absent[g.meshname]!r} (a geom of body "
                                  f"{body!r}) is absent or in a format MuJoCo does not read; put the file beside "
                                  f"the model, or give that body a primitive collision geom")
            dropped.append(g)
    for g in dropped:
        spec.delete(g)
    for mesh in list(spec.meshes):
        if mesh.name in absent:
            spec.delete(mesh)
    _note(notes, f"model file {str(path)!r}: {len(absent)} visual mesh(es) absent, not drawn "
                 f"({_listed(absent.values())})")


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
    notes: list = []
    m = compile_spec(load_spec(path, notes), path)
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
        geom_pos=d.geom_xpos.copy(), geom_local=m.geom_pos.copy(),
        geom_collides=(m.geom_contype != 0) | (m.geom_conaffinity != 0), geom_sphere_radius=radius.astype(float),
        geom_box_half=box.astype(float),
        home=home, actuated=_actuated(m), notes=tuple(notes),
    )
