"""Robots from a user's model file: find the legs in its kinematic tree, order them, express each
leg in cpgait's leg convention, and write the robot TOML (numpy only; the tree comes from
:func:`cpgait.backends.mujoco.model_file.read_tree`).

**Legs.** Below the base body (``--base``, default: the body with the free joint, else the world's
only child) every subtree that holds joints is followed down its one jointed branch to its end. A
chain of exactly three hinges is a leg; its foot is the site of the last hinge's body (or of the
bodies welded below it) farthest from that hinge, else the centre of the geom there farthest from
it. Chains of other lengths, branching chains and chains with slide or ball joints are refused,
each by a one-line error that lists what was found and says how to name the legs explicitly
(``--legs LF=j1,j2,j3:foot,...``; the foot a site, body or geom name).

**Order.** Left legs (y > 0 at the first joint, base frame) and right legs are paired front to
back (largest x first), as :func:`cpgait.legs.leg_names`. The base frame is taken as cpgait's body
frame: x forward, y left, z up.

**Topologies** (at the model's reference pose, every hinge at 0), each with the closed-form IK of
:mod:`cpgait.kinematics`:

* ``yaw-pitch-pitch``: the first axis vertical (coxa yaw), the other two horizontal and normal to
  the vertical plane of the leg (insect, reptile, cpgait's own legs). Hip frame: z up, x along the
  leg at coxa angle 0 (the ``home`` keyframe's coxa angle where there is one, else the model's 0).
* ``roll-pitch-pitch``: the first axis along the body x (hip abduction), the other two normal to the
  plane of that axis and the leg (mammal). Hip frame: z forward (the roll axis), x straight down,
  y left. ``knee = "down"`` (q3 > 0) bends the knee back, ``"up"`` forward.

In both the femur joint lies on the leg's own x axis (``coxa_m`` out from the first axis, in the
plane the other two joints swing in) and the knee and foot in that plane. Each model joint relates
to cpgait's angle by ``q_cpgait = sign * q_model + offset``.

* ``generic``: any other 3-hinge chain (a tilted coxa axis, other axes, an offset out of the leg's
  plane); when one leg is generic, all are. Hip frame: origin on the first axis nearest the second
  joint, z up, x along the horizontal direction to the foot at the home keyframe (else at the
  model's 0). The chain (axes, links) is written per leg in that frame, ``offset`` 0 and ``sign``
  turning each axis towards hip +z (coxa) or -y (femur, tibia) where it has a component along it;
  ``seed_deg`` is the neutral stance solved by the damped least squares.

**Neutral stance**: the ``home`` keyframe's, when the model has one, else ``stance_height_m`` and
``foot_reach_m`` (defaults: yaw legs 0.8 L3 and L1 + L2, the feet beside the hips; roll legs
0.8 (L1 + L2 + L3) and 0, the feet under the hips; generic legs the feet of the model's 0 where
they are more than a quarter of the leg's length below the hips, else as yaw legs).

**Masses**: each link the mass of its body (the tibia with the bodies welded below it), averaged
over the legs; the body the rest. cpgait's centre-of-mass model puts each at the middle of its link.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import kinematics
from ..errors import CpgaitError
from ..kinematics import closed_form, generic
from ..legs import JOINTS, leg_names

AXIS_TOL = 1e-6          # |cos| tolerance for parallel / normal axes
OFFSET_TOL_M = 1e-5      # an offset out of the leg plane smaller than this is none
SAME_TOL_M = 1e-5        # legs whose lengths differ by less are the same leg
HOME_TOL_M = 2e-3        # home-keyframe feet within this of one stance height / reach
_HOW = "name the legs with --legs LF=j1,j2,j3:foot,RF=...,"


@dataclass(frozen=True)
class Chain:
    """One leg found in the tree: ``joints`` (3 names, base to foot), ``foot`` (site, body or geom
    name), base-frame ``anchors (3, 3)`` [m], ``axes (3, 3)``, ``foot_m (3,)`` [m], ``ranges (3, 2)``
    [rad] (NaN: unlimited), ``masses (3,)`` [kg] of the three links, ``foot_radius_m``;
    ``foot_local (3,)`` [m] the foot in the frame of body ``foot`` where the foot is an unnamed geom
    (else None: ``foot`` names a site or geom, or a body whose origin is the foot)."""

    joints: tuple
    foot: str
    anchors: np.ndarray
    axes: np.ndarray
    foot_m: np.ndarray
    ranges: np.ndarray
    masses: np.ndarray
    foot_radius_m: float
    foot_local: np.ndarray | None = None


@dataclass(frozen=True)
class LegFit:
    """A chain in cpgait's convention: ``topology``, ``mount (3,)`` [m], ``yaw`` [rad], ``lengths
    (3,)`` [m], ``lo``, ``hi (3,)`` [rad] in cpgait angles, ``sign``, ``offset (3,)`` (``q_cpgait =
    sign q_model + offset``), ``home_q (3,)`` [rad] cpgait angles of the home keyframe (or None);
    a generic leg's ``axes``, ``links (3, 3)`` [m] in its hip frame (:class:`~cpgait.kinematics.LegFrames`)."""

    topology: str
    mount: np.ndarray
    yaw: float
    lengths: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    sign: np.ndarray
    offset: np.ndarray
    home_q: np.ndarray | None
    axes: np.ndarray | None = None
    links: np.ndarray | None = None


def _fail(path, msg: str):
    raise CpgaitError(f"model file {str(path)!r}: {msg}")


# ---- the tree --------------------------------------------------------------------------------

def find_base(tree, base: str | None) -> int:
    """Index of the base body: the body that carries the free joint (or that MuJoCo welds to the
    world, a URDF's root) of the robot. ``base`` by name, else the body with the free joint, else the
    world's only child. A named body welded below that top body (a URDF's ``trunk`` under an empty
    ``base`` link) names its top body: the free joint can only be there."""
    if base is not None:
        if base not in tree.body_name or base == tree.body_name[0]:
            _fail(tree.path, f"--base {base!r}: no such body; bodies: {', '.join(tree.body_name[1:])}")
        b = tree.body_name.index(base)
        while tree.body_parent[b] != 0:
            own = [tree.joint_name[j] for j in _joints_of(tree, [b])]
            if own:
                _fail(tree.path, f"--base {base!r}: body {tree.body_name[b]!r} on its way to the world has joints "
                                 f"({', '.join(own)}); the base is welded to the robot's top body")
            b = int(tree.body_parent[b])
        return b
    free = sorted({int(tree.joint_body[j]) for j, k in enumerate(tree.joint_kind) if k == "free"})
    if len(free) == 1:
        return free[0]
    tops = [b for b in range(1, len(tree.body_name)) if tree.body_parent[b] == 0]
    if not free and len(tops) == 1:
        return tops[0]
    found = [tree.body_name[b] for b in (free or tops)]
    _fail(tree.path, f"cannot tell the base body: {len(found)} candidates ({', '.join(found)}); "
                     f"name it with --base BODY")


def leg_root(tree, base: int) -> list[int]:
    """The bodies welded to ``base`` down to the one the legs branch from: ``[base, ..., root]``.
    Follows, from the base, the only child whose subtree has joints while that child has no joint
    of its own (a URDF's empty ``base`` link fixed to ``trunk``, a ``base_link`` with a welded
    ``chassis``)."""
    chain = [base]
    while True:
        b = chain[-1]
        jointed = [c for c in _children(tree, b) if _joints_of(tree, _subtree(tree, c))]
        if len(jointed) != 1 or _joints_of(tree, [jointed[0]]):
            return chain
        chain.append(jointed[0])


def _children(tree, b):
    return [c for c in range(1, len(tree.body_name)) if tree.body_parent[c] == b and c != b]


def _subtree(tree, b):
    out, todo = [], [b]
    while todo:
        x = todo.pop()
        out.append(x)
        todo.extend(_children(tree, x))
    return out


def _joints_of(tree, bodies):
    return [j for j in range(len(tree.joint_name)) if tree.joint_body[j] in bodies]


def _follow(tree, top):
    """The joints of the one jointed branch from body ``top`` down, and the last jointed body;
    raises on a branch with joints in two children."""
    joints, last, b = [], top, top
    while True:
        own = _joints_of(tree, [b])
        if own:
            joints.extend(own)
            last = b
        jointed = [c for c in _children(tree, b) if _joints_of(tree, _subtree(tree, c))]
        if not jointed:
            return joints, last
        if len(jointed) > 1:
            _fail(tree.path, f"the chain below body {tree.body_name[top]!r} branches at body "
                             f"{tree.body_name[b]!r} (into {', '.join(tree.body_name[c] for c in jointed)}); "
                             f"a leg is one chain of 3 hinges: {_HOW}")
        b = jointed[0]


def _to_base(tree, base):
    p0, rot = tree.body_pos[base], tree.body_rot[base]

    def point(p):
        return rot.T @ (np.asarray(p, dtype=float) - p0)

    def axis(a):
        return rot.T @ np.asarray(a, dtype=float)

    return point, axis


def _foot_of(tree, last, anchor, name=None):
    """``(foot name, world position, sphere radius, position in the named body's frame or None)`` of
    the chain ending at body ``last``: the site named ``name``, else the site of the last body (or of
    the bodies welded below it) farthest from the last hinge's ``anchor``, else the collision geom
    there that reaches farthest from it (its centre's distance plus, for a sphere, its radius: the
    foot sphere, not a link capsule's end); a foot geom needs no name: an unnamed one is recorded as
    its body and its centre in that body's frame."""
    bodies = _subtree(tree, last)
    if name is not None:
        for names, where, pos in ((tree.site_name, tree.site_body, tree.site_pos),
                                  (tree.body_name, range(len(tree.body_name)), tree.body_pos),
                                  (tree.geom_name, tree.geom_body, tree.geom_pos)):
            if name in names:
                k = names.index(name)
                if where[k] not in bodies:
                    _fail(tree.path, f"foot {name!r} is not on the leg's last body "
                                     f"{tree.body_name[last]!r} or the bodies fixed below it")
                return name, pos[k], _radius_at(tree, bodies, pos[k]), None
        _fail(tree.path, f"foot {name!r}: no site, body or geom of that name")
    sites = [s for s in range(len(tree.site_name)) if tree.site_body[s] in bodies]
    if sites:
        s = max(sites, key=lambda k: np.linalg.norm(tree.site_pos[k] - anchor))
        return tree.site_name[s], tree.site_pos[s], _radius_at(tree, bodies, tree.site_pos[s]), None
    geoms = [g for g in range(len(tree.geom_name)) if tree.geom_body[g] in bodies]
    colliding = [g for g in geoms if tree.geom_collides[g]]
    if not geoms:
        _fail(tree.path, f"the chain ending at body {tree.body_name[last]!r} has no site or geom for a foot; "
                         f"{_HOW} the foot a site")
    g = max(colliding or geoms, key=lambda k: np.linalg.norm(tree.geom_pos[k] - anchor) + tree.geom_sphere_radius[k])
    radius = float(tree.geom_sphere_radius[g])
    if tree.geom_name[g]:
        return tree.geom_name[g], tree.geom_pos[g], radius, None
    body = int(tree.geom_body[g])
    return tree.body_name[body], tree.geom_pos[g], radius, np.asarray(tree.geom_local[g], dtype=float)


def _radius_at(tree, bodies, pos):
    for g in range(len(tree.geom_name)):
        if tree.geom_body[g] in bodies and np.linalg.norm(tree.geom_pos[g] - pos) < 1e-6:
            return float(tree.geom_sphere_radius[g])
    return 0.0


def _chain(tree, base, joints, last, foot=None) -> Chain:
    point, axis = _to_base(tree, base)
    for j in joints:
        if tree.joint_kind[j] != "hinge":
            _fail(tree.path, f"joint {tree.joint_name[j]!r} is a {tree.joint_kind[j]} joint; legs must be "
                             f"chains of hinges")
    name, foot_w, radius, local = _foot_of(tree, last, tree.joint_anchor[joints[-1]], foot)
    masses = []
    for k, j in enumerate(joints):
        b = int(tree.joint_body[j])
        body_set = _subtree(tree, b) if k == 2 else [b]
        masses.append(float(sum(tree.body_mass[x] for x in body_set)))
    return Chain(tuple(tree.joint_name[j] for j in joints), name,
                 np.array([point(tree.joint_anchor[j]) for j in joints]),
                 np.array([axis(tree.joint_axis[j]) for j in joints]), point(foot_w),
                 np.array([tree.joint_range[j] for j in joints]), np.array(masses), radius, local)


def detect_chains(tree, base: int) -> list[Chain]:
    """The legs below body ``base`` (module docstring), unordered; raises listing what was found."""
    found, bad = [], []
    for top in _children(tree, leg_root(tree, base)[-1]):
        joints, last = _follow(tree, top)
        if not joints:
            continue
        names = [tree.joint_name[j] for j in joints]
        kinds = {tree.joint_kind[j] for j in joints}
        if kinds != {"hinge"}:
            other = next(tree.joint_name[j] for j in joints if tree.joint_kind[j] != "hinge")
            bad.append(f"{tree.body_name[top]} ({', '.join(names)}): joint {other!r} is not a hinge, "
                       f"legs must be hinge chains")
        elif len(joints) != 3:
            more = "more than three joints per leg are refused" if len(joints) > 3 else "a leg needs 3"
            bad.append(f"{tree.body_name[top]} ({', '.join(names)}): {len(joints)} hinge joints, {more}")
        else:
            found.append(_chain(tree, base, joints, last))
    if bad:
        legs = f"; 3-hinge legs found: {len(found)}" if found else ""
        _fail(tree.path, f"not every chain below base {tree.body_name[base]!r} is a leg of 3 hinges: "
                         f"{'; '.join(bad)}{legs}; {_HOW} to use only those")
    if not found:
        _fail(tree.path, f"no legs found: no chain of 3 hinge joints below base body {tree.body_name[base]!r} "
                         f"(bodies: {', '.join(tree.body_name[1:]) or 'none'}); check --base")
    return found


_LEG_RE = re.compile(r"\s*([A-Za-z0-9]+)\s*=\s*([^:=]+?)\s*:\s*([^,=]+?)\s*(?:,|$)")


def parse_legs(text: str) -> list[tuple[str, tuple[str, str, str], str]]:
    """``--legs LF=j1,j2,j3:foot,RF=...`` -> ``[(leg, (j1, j2, j3), foot), ...]``."""
    out, pos = [], 0
    while pos < len(text):
        m = _LEG_RE.match(text, pos)
        if not m:
            raise CpgaitError(f"--legs {text!r}: cannot read it from {text[pos:]!r}; "
                              f"LEG=joint1,joint2,joint3:foot,... is required (e.g. LF=hip,thigh,knee:LF_foot)")
        joints = tuple(j.strip() for j in m.group(2).split(","))
        if len(joints) != 3 or not all(joints):
            raise CpgaitError(f"--legs {text!r}: leg {m.group(1)} names {len(joints)} joints; 3 "
                              f"(coxa, femur, tibia, base to foot) are required")
        out.append((m.group(1), joints, m.group(3)))
        pos = m.end()
    return out


def explicit_chains(tree, base: int, legs) -> dict[str, Chain]:
    """The chains named by :func:`parse_legs` (each checked to be the whole hinge chain from the
    base to its foot)."""
    out = {}
    for leg, joints, foot in legs:
        idx = []
        for j in joints:
            if j not in tree.joint_name:
                _fail(tree.path, f"--legs {leg}: no joint {j!r}; joints: {', '.join(tree.joint_name)}")
            idx.append(tree.joint_name.index(j))
        last = int(tree.joint_body[idx[-1]])
        path, b = [], last
        while b != base and b != 0:
            path.extend(_joints_of(tree, [b])[::-1])
            b = int(tree.body_parent[b])
        if b != base:
            _fail(tree.path, f"--legs {leg}: joint {joints[-1]!r} is not below base {tree.body_name[base]!r}")
        if path[::-1] != idx:
            chain = ", ".join(tree.joint_name[j] for j in path[::-1])
            _fail(tree.path, f"--legs {leg}: the joints from the base to {joints[-1]!r} are ({chain}), not "
                             f"({', '.join(joints)}); a leg is the whole chain of 3 hinges")
        out[leg] = _chain(tree, base, idx, last, foot)
    return out


def order_chains(path, chains: list[Chain]) -> dict[str, Chain]:
    """Name the chains as :func:`cpgait.legs.leg_names`: left (y > 0) and right paired front to back."""
    left = sorted((c for c in chains if c.anchors[0, 1] > 0), key=lambda c: -c.anchors[0, 0])
    right = sorted((c for c in chains if c.anchors[0, 1] < 0), key=lambda c: -c.anchors[0, 0])
    listing = ", ".join(f"{c.joints[0]} at ({1e3 * c.anchors[0, 0]:.0f}, {1e3 * c.anchors[0, 1]:.0f}) mm"
                        for c in chains)
    if len(left) != len(right) or len(left) + len(right) != len(chains) or len(chains) < 4:
        _fail(path, f"{len(chains)} legs found ({listing}): {len(left)} left, {len(right)} right; an even "
                    f"number >= 4, half on each side (y > 0 left), is required, or {_HOW}")
    for side in (left, right):
        for a, b in zip(side, side[1:]):
            if a.anchors[0, 0] - b.anchors[0, 0] < 1e-4:
                _fail(path, f"legs {a.joints[0]!r} and {b.joints[0]!r} are at the same x; cannot tell front "
                            f"from back: {_HOW}")
    names = leg_names(len(chains))
    return {names[2 * k + s]: side[k] for k in range(len(left)) for s, side in enumerate((left, right))}


# ---- one leg in cpgait's convention ------------------------------------------------------------

def _unit(v):
    return v / np.linalg.norm(v)


def _angle_about(a, b, axis):
    """Signed angle [rad] turning unit vector ``a`` onto ``b`` about ``axis``."""
    return math.atan2(float(np.dot(np.cross(a, b), axis)), float(np.dot(a, b)))


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def fit_leg(path, leg: str, chain: Chain, home: dict | None, *, generic: bool = False) -> LegFit:
    """Express ``chain`` in cpgait's leg convention (module docstring): a closed-form topology where
    it is one (and ``generic`` is false), else ``generic``."""
    fit = None if generic else _closed_fit(chain, home)
    return fit if fit is not None else _generic_fit(chain, home)


def _generic_fit(chain: Chain, home: dict | None) -> LegFit:
    """``chain`` as a generic leg: hip origin on the first axis nearest the second joint, hip x
    along the horizontal direction to the foot at the home keyframe (else the model's 0), z up; the
    axes and links in that frame, each axis turned so that a positive angle turns about hip +z
    (coxa) or -y (femur, tibia) where the axis has a component along it, else about the first of
    the base's x, y (coxa) or y, x, z (femur, tibia) it has one along (mirrored legs alike);
    ``offset`` 0."""
    axes = np.array([_unit(a) for a in chain.axes])
    p1, p2, p3 = chain.anchors
    mount = p1 + ((p2 - p1) @ axes[0]) * axes[0]
    links = np.array([p2 - mount, p3 - p2, chain.foot_m - p3])
    h = None if home is None else np.array([home.get(j, 0.0) for j in chain.joints])
    foot = chain.foot_m if h is None else mount + np.array(generic._chain(axes, links, *h)[0])
    reach = float(np.sum(np.linalg.norm(links, axis=1)))
    for d in (foot - mount, p2 - mount, np.array([0.0, np.sign(p1[1]), 0.0])):
        if math.hypot(d[0], d[1]) > 1e-3 * reach:
            break
    yaw = math.atan2(d[1], d[0])
    c, s = math.cos(yaw), math.sin(yaw)
    to_hip = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    ex, ey, ez = np.eye(3)
    pitch = np.array([s, -c, 0.0])                   # the hip's -y in the base frame
    refs = ((ez, ex, ey), (pitch, ey, ex, ez), (pitch, ey, ex, ez))   # then base-frame axes: mirrored legs alike
    sign = np.ones(3)
    for k in range(3):
        for ref in refs[k]:
            dot = float(axes[k] @ ref)
            if abs(dot) > AXIS_TOL:
                sign[k] = math.copysign(1.0, dot)
                break
    axes_hip, links_hip = (axes * sign[:, None]) @ to_hip.T, links @ to_hip.T
    rng = np.where(np.isnan(chain.ranges), np.array([-math.pi, math.pi]), chain.ranges)
    ends = sign[:, None] * rng
    lo = np.clip(ends.min(axis=1), -math.pi, math.pi)
    hi = np.clip(ends.max(axis=1), -math.pi, math.pi)
    home_q = None if h is None else np.array([_wrap(v) for v in sign * h])
    return LegFit("generic", mount, yaw, np.linalg.norm(links, axis=1), lo, hi, sign, np.zeros(3), home_q,
                  axes_hip, links_hip)


def _closed_fit(chain: Chain, home: dict | None) -> LegFit | None:
    """``chain`` in one of the closed-form topologies (module docstring), or None if it is none of them."""
    a1, a2, a3 = (_unit(a) for a in chain.axes)
    p1, p2, p3 = chain.anchors
    f = chain.foot_m
    ez, ex = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])
    if abs(abs(a1 @ ez) - 1) < AXIS_TOL:
        topology, c = "yaw-pitch-pitch", ez
    elif abs(abs(a1 @ ex) - 1) < AXIS_TOL:
        topology, c = "roll-pitch-pitch", ex
    else:
        return None
    mount = p1 + ((p2 - p1) @ c) * c
    arm = p2 - mount
    l1 = float(np.linalg.norm(arm))
    if l1 < OFFSET_TOL_M:      # the second joint on the first axis: no closed form
        return None
    u = arm / l1
    normal = np.cross(c, u)
    for k, a in ((1, a2), (2, a3)):
        if abs(abs(a @ normal) - 1) > AXIS_TOL:   # not turning about the normal of the leg's plane
            return None
    for p in (p3, f):
        off = float((p - mount) @ normal)
        if abs(off) > OFFSET_TOL_M:               # a lateral offset out of the leg's plane
            return None
    sign = np.array([np.sign(a1 @ c), np.sign(-(a2 @ normal)), np.sign(-(a3 @ normal))])
    femur, tibia = p3 - p2, f - p3
    th2 = math.atan2(femur @ c, femur @ u)
    th3 = _wrap(math.atan2(tibia @ c, tibia @ u) - th2)
    h = None if home is None else np.array([home.get(j, 0.0) for j in chain.joints])
    if topology == "yaw-pitch-pitch":
        d0 = u if h is None else _rotate(u, c, sign[0] * h[0])
        off1 = 0.0 if h is None else -sign[0] * h[0]
        yaw = math.atan2(d0[1], d0[0])
    else:
        d0 = -ez
        off1 = _angle_about(d0, u, c)
        yaw = 0.0
    offset = np.array([off1, th2, th3])
    rng = np.where(np.isnan(chain.ranges), np.array([-math.pi, math.pi]), chain.ranges)
    ends = sign[:, None] * rng + offset[:, None]
    lo = np.clip(ends.min(axis=1), -math.pi, math.pi)
    hi = np.clip(ends.max(axis=1), -math.pi, math.pi)
    home_q = None if h is None else np.array([_wrap(v) for v in sign * h + offset])
    lengths = np.array([l1, np.linalg.norm(femur), np.linalg.norm(tibia)])
    return LegFit(topology, mount, yaw, lengths, lo, hi, sign, offset, home_q)


def _rotate(v, axis, angle):
    """``v`` turned by ``angle`` [rad] about unit ``axis`` (Rodrigues)."""
    c, s = math.cos(angle), math.sin(angle)
    return v * c + np.cross(axis, v) * s + axis * (axis @ v) * (1 - c)


def common_leg(path, fits: dict[str, LegFit], knee: str | None) -> dict:
    """The one leg of the robot (cpgait has one :class:`LegSpec` for all legs): the lengths, which
    must agree (generic legs: the mean, each keeps its own chain), the intersection of the joint
    ranges, the knee branch: ``knee``, else the only one the tibia's limits allow (``up``: tibia
    angles < 0), else the home keyframe's, else yaw legs 'up' and roll legs 'down' (knees back). A
    ``knee`` the limits do not allow is refused."""
    first_name, first = next(iter(fits.items()))
    for name, fit in fits.items():
        if fit.topology != first.topology:
            _fail(path, f"legs {first_name} ({first.topology}) and {name} ({fit.topology}) differ; cpgait's "
                        f"legs are all of one kind")
        if first.topology != "generic" and np.max(np.abs(fit.lengths - first.lengths)) > SAME_TOL_M:
            _fail(path, f"legs {first_name} and {name} differ: links "
                        f"{', '.join(f'{1e3 * v:.1f}' for v in first.lengths)} mm vs "
                        f"{', '.join(f'{1e3 * v:.1f}' for v in fit.lengths)} mm; cpgait's legs are all alike")
    lo = np.max([f.lo for f in fits.values()], axis=0)
    hi = np.min([f.hi for f in fits.values()], axis=0)
    for j, joint in enumerate(JOINTS):
        if not lo[j] < hi[j]:
            _fail(path, f"the legs' {joint} ranges have no angle in common")
    homes = [f.home_q[2] for f in fits.values() if f.home_q is not None]
    if knee is None:
        if hi[2] <= 0.0 or lo[2] >= 0.0:   # the tibia's limits allow one branch only
            knee = "up" if hi[2] <= 0.0 else "down"
        elif homes:
            knee = "up" if np.median(homes) < 0 else "down"
        else:
            knee = "up" if first.topology == "yaw-pitch-pitch" else "down"
    elif first.topology != "generic" and (hi[2] <= 0.0 if knee == "down" else lo[2] >= 0.0):
        allowed = "up" if hi[2] <= 0.0 else "down"
        _fail(path, f"--knee {knee}: the tibia limits [{math.degrees(lo[2]):.1f}, {math.degrees(hi[2]):.1f}] deg "
                    f"(cpgait's angles) allow only knee {allowed} (tibia angles {'< 0' if allowed == 'up' else '> 0'}); "
                    f"pass --knee {allowed} or leave --knee out")
    lengths = np.mean([f.lengths for f in fits.values()], axis=0) if first.topology == "generic" else first.lengths
    return {"topology": first.topology, "lengths": lengths, "lo": lo, "hi": hi, "knee": knee}


def home_stance(path, fits: dict[str, LegFit], leg: dict) -> tuple[float, float]:
    """``(stance_height_m, foot_reach_m)`` of the home keyframe (module docstring); raises when the
    home feet do not share one height and one reach."""
    heights, reaches = [], []
    for i, (name, fit) in enumerate(fits.items()):
        x, y, z = _foot_hip(fit, leg, fit.home_q)
        side = 1.0 if i % 2 == 0 else -1.0
        if leg["topology"] != "roll-pitch-pitch":       # hip frame: x out, z up
            heights.append(-z - fit.mount[2])
            reaches.append(x)
            ahead = y
        else:                                          # hip frame: x down, y left, z forward
            heights.append(x - fit.mount[2])
            reaches.append(side * y)
            ahead = z
        if abs(ahead) > HOME_TOL_M:
            _fail(path, f"home keyframe: foot {name} is {1e3 * ahead:.1f} mm off its leg's neutral plane; cpgait's "
                        f"neutral stance has every foot in it: pass --stance-height-mm and --foot-reach-mm to "
                        f"solve the stance instead")
    for what, vals in (("height", heights), ("reach", reaches)):
        if max(vals) - min(vals) > HOME_TOL_M:
            _fail(path, f"home keyframe: the feet's stance {what}s differ ({', '.join(f'{1e3 * v:.1f}' for v in vals)} "
                        f"mm); cpgait's neutral stance has one: pass --stance-height-mm and --foot-reach-mm")
    return float(np.mean(heights)), float(np.mean(reaches))


def _foot_hip(fit: LegFit, leg: dict, q) -> tuple[float, float, float]:
    """The foot [m, hip frame] of leg ``fit`` at cpgait angles ``q (3,)`` [rad]."""
    if fit.topology == "generic":
        return generic._chain(fit.axes, fit.links, *q)[0]
    return closed_form._fk(*leg["lengths"], *q)


def default_stance(leg: dict, fits: dict[str, LegFit]) -> tuple[float, float]:
    """The preferred ``(stance_height_m, foot_reach_m)`` without a home keyframe (module docstring),
    which :func:`solve_stance` keeps where it suits the joint limits."""
    l1, l2, l3 = leg["lengths"]
    if leg["topology"] == "generic":   # the model's 0 where it stands (feet well below the hips)
        feet = np.array([_foot_hip(f, leg, np.zeros(3)) for f in fits.values()])
        height = float(np.mean([-p[2] - f.mount[2] for p, f in zip(feet, fits.values())]))
        if height > 0.25 * (l1 + l2 + l3):
            return height, float(np.mean(feet[:, 0]))
    if leg["topology"] != "roll-pitch-pitch":
        return 0.8 * l3, l1 + l2
    return 0.8 * (l1 + l2 + l3), 0.0


#: The least distance [rad] of every joint from its limits that a solved stance keeps, at the
#: neutral stance and at the ends of the robot's default stroke and step height.
STANCE_MARGIN_RAD = math.radians(10.0)


def _stance_targets(leg: dict, fits: dict[str, LegFit], height: float, reach: float) -> np.ndarray:
    """Hip-frame foot targets ``(N, 4, 3)`` [m] of the stance ``height``, ``reach``: the neutral
    foot, the ends of the robot's default stroke (along the body's x) and the foot raised by its
    default step height (:func:`cpgait.robots.similarity.leg_gait_defaults`)."""
    from .similarity import leg_gait_defaults
    g = leg_gait_defaults(leg["lengths"][1], leg["lengths"][2])
    half, lift = 0.5e-3 * g["stroke_mm"], 1e-3 * g["step_height_mm"]
    out = np.empty((len(fits), 4, 3))
    for i, fit in enumerate(fits.values()):
        side = 1.0 if i % 2 == 0 else -1.0
        if leg["topology"] == "roll-pitch-pitch":      # hip frame: x down, y left, z forward
            p = np.array([height + fit.mount[2], side * reach, 0.0])
            moves = (np.zeros(3), np.array([0.0, 0.0, half]), np.array([0.0, 0.0, -half]), np.array([-lift, 0.0, 0.0]))
        else:                                          # hip frame: x out, z up, turned by the yaw
            p = np.array([reach, 0.0, -height - fit.mount[2]])
            c, s_ = math.cos(fit.yaw), math.sin(fit.yaw)
            fwd = np.array([c, -s_, 0.0])              # the body's x in the hip frame
            moves = (np.zeros(3), half * fwd, -half * fwd, np.array([0.0, 0.0, lift]))
        out[i] = [p + d for d in moves]
    return out


def _stance_margin(leg: dict, fits: dict[str, LegFit], height: float, reach: float) -> float:
    """The least joint margin [rad] over the legs and :func:`_stance_targets` (negative: a target out
    of reach, by its miss [m] scaled to radians by the leg length)."""
    from .spec import LegSpec
    targets = _stance_targets(leg, fits, height, reach)
    lo, hi = leg["lo"], leg["hi"]
    scale = float(np.sum(leg["lengths"]))
    worst = math.inf
    if leg["topology"] != "generic":
        spec = LegSpec(*[float(v) for v in leg["lengths"]], tuple(lo), tuple(hi), leg["knee"], leg["topology"])
        q, bad = kinematics.ik_hip(spec, targets, clamp=True)
        if bad.any():
            miss = kinematics.workspace_miss_hip(spec, targets)
            return -float(miss.max()) / scale
        return float(np.min(np.minimum(q - lo, hi - q)))
    for i, fit in enumerate(fits.values()):
        start = np.zeros(3) if fit.home_q is None else fit.home_q
        for p in targets[i]:
            q1, q2, q3, bad, miss = kinematics.dls_ik(fit.axes, fit.links, *p, lo, hi, *start,
                                                       kinematics.DLS_COLD_ITER)
            if bad:
                return -miss / scale
            q = np.array([q1, q2, q3])
            worst = min(worst, float(np.min(np.minimum(q - lo, hi - q))))
    return worst


def solve_stance(path, leg: dict, fits: dict[str, LegFit]) -> tuple[float, float, str]:
    """``(stance_height_m, foot_reach_m, how)`` without a home keyframe: :func:`default_stance` where every
    joint keeps :data:`STANCE_MARGIN_RAD` from its limits at the neutral stance and at the ends of
    the default stroke and step height (:func:`_stance_margin`). Else, on a grid of heights (5 to
    95 % of femur + tibia) and reaches: of the reaches with a stance that keeps the margin, the one
    nearest the default's, and at it the middle of the heights that keep it (a posture in the middle
    of what the limits allow, not at their edge); where none keeps it, the stance of the largest
    margin. Refuses, naming the flags, when no stance on the grid reaches the feet."""
    h0, r0 = default_stance(leg, fits)
    if _stance_margin(leg, fits, h0, r0) >= STANCE_MARGIN_RAD:
        return h0, r0, "the default posture"
    l1, l2, l3 = (float(v) for v in leg["lengths"])
    span = l2 + l3
    heights = span * np.linspace(0.05, 0.95, 37)
    if leg["topology"] == "roll-pitch-pitch":
        reaches = np.linspace(0.0, 2.0 * l1 + 0.2 * span, 11)
    else:
        reaches = l1 + span * np.linspace(0.05, 0.95, 19)
    reaches = np.unique(np.append(reaches, r0))   # the default's reach among them
    margin = np.array([[_stance_margin(leg, fits, float(h), float(r)) for r in reaches] for h in heights])
    ok = margin >= STANCE_MARGIN_RAD
    if ok.any():
        cols = np.flatnonzero(ok.any(axis=0))
        j = int(cols[np.argmin(np.abs(reaches[cols] - r0))])
        rows = np.flatnonzero(ok[:, j])
        mid = 0.5 * (heights[rows[0]] + heights[rows[-1]])
        i = int(rows[np.argmin(np.abs(heights[rows] - mid))])
        return float(heights[i]), float(reaches[j]), "solved inside the joint limits"
    i, j = np.unravel_index(int(np.argmax(margin)), margin.shape)
    if margin[i, j] <= 0.0:
        _fail(path, f"no neutral stance reaches the ground inside the joint limits (tried stance heights "
                    f"{1e3 * heights[0]:.0f}-{1e3 * heights[-1]:.0f} mm, foot reaches {1e3 * reaches[0]:.0f}-"
                    f"{1e3 * reaches[-1]:.0f} mm); pass --stance-height-mm and --foot-reach-mm (a foot reachable "
                    f"at the neutral stance, e.g. --stance-height-mm {1e3 * 0.6 * span:.0f}), or --knee")
    return float(heights[i]), float(reaches[j]), "solved inside the joint limits (the largest margin)"


def _seed(fit: LegFit, leg: dict, height: float, reach: float) -> np.ndarray:
    """A generic leg's neutral-stance angles [rad]: the damped least squares (within the robot's
    limits ``leg``) from the home keyframe's angles (else the model's 0) to the foot ``reach`` out,
    ``height`` below the body origin."""
    start = np.zeros(3) if fit.home_q is None else fit.home_q
    q1, q2, q3, _bad, _miss = kinematics.dls_ik(fit.axes, fit.links, reach, 0.0, -height - fit.mount[2], leg["lo"],
                                                leg["hi"], *start, kinematics.DLS_COLD_ITER)
    return np.array([q1, q2, q3])


def robot_data(tree, base: int, named: dict[str, Chain], *, name: str, toml_dir, knee: str | None = None,
               stance_height_m: float | None = None, foot_reach_m: float | None = None,
               use_keyframe: bool = True) -> dict:
    """The robot TOML data (:mod:`cpgait.robots.toml_io`) of the legs ``named`` in ``tree`` (the
    stance of the home keyframe only with ``use_keyframe`` and no stance given)."""
    n = len(named)
    if n < 4 or n % 2:
        _fail(tree.path, f"{n} legs ({', '.join(named)}); an even number >= 4 is required")
    order = leg_names(n)
    if sorted(named) != sorted(order):
        _fail(tree.path, f"--legs names {', '.join(named)}; a {n}-legged robot's legs are {', '.join(order)}")
    named = {k: named[k] for k in order}
    use_home = use_keyframe and tree.home is not None and stance_height_m is None and foot_reach_m is None
    home = tree.home if use_home else None
    fits = {k: fit_leg(tree.path, k, c, home) for k, c in named.items()}
    if any(f.topology == "generic" for f in fits.values()):   # one kind of leg: all generic
        fits = {k: fit_leg(tree.path, k, c, home, generic=True) for k, c in named.items()}
    leg = common_leg(tree.path, fits, knee)
    if use_home:
        height, reach = home_stance(tree.path, fits, leg)
        source = "the home keyframe"
    else:
        given = stance_height_m is not None and foot_reach_m is not None
        dh, dr, source = ((stance_height_m, foot_reach_m, "given") if given else solve_stance(tree.path, leg, fits))
        height = dh if stance_height_m is None else stance_height_m
        reach = dr if foot_reach_m is None else foot_reach_m
        if not given and (stance_height_m is not None or foot_reach_m is not None):
            source += ", one value given"
    masses = np.mean([c.masses for c in named.values()], axis=0)
    leg_bodies = sum(float(c.masses.sum()) for c in named.values())
    total = float(sum(tree.body_mass[b] for b in _subtree(tree, base)))
    length, width, thickness = _body_box(tree, leg_root(tree, base), np.array([f.mount for f in fits.values()]), height)
    model_path = Path(tree.path).resolve()
    try:
        file = str(model_path.relative_to(Path(toml_dir).resolve()))
    except ValueError:
        file = str(model_path)
    radius = float(np.mean([c.foot_radius_m for c in named.values()]))
    return _rounded({
        "name": name,
        "description": f"{n}-legged robot imported from {model_path.name} ({leg['topology']} legs, "
                       f"neutral stance: {source})",
        "n_legs": n,
        "body": {"length_m": length, "width_m": width, "thickness_m": thickness, "mass_kg": total - leg_bodies},
        "stance": {"height_m": height, "foot_reach_m": reach},
        "leg": {"topology": leg["topology"], "coxa_m": float(leg["lengths"][0]), "femur_m": float(leg["lengths"][1]),
                "tibia_m": float(leg["lengths"][2]), "lower_deg": [math.degrees(v) for v in leg["lo"]],
                "upper_deg": [math.degrees(v) for v in leg["hi"]], "knee": leg["knee"],
                "coxa_mass_kg": float(masses[0]), "femur_mass_kg": float(masses[1]),
                "tibia_mass_kg": float(masses[2])},
        "mount": [{"leg": k, "xyz_m": [float(v) for v in f.mount], "yaw_deg": math.degrees(f.yaw)}
                  for k, f in fits.items()],
        "model": {"file": file, "base": tree.body_name[base], "foot_radius_m": radius,
                  "leg": [{"leg": k, "joints": list(c.joints), "foot": c.foot,
                           **({} if c.foot_local is None else {"foot_xyz_m": [float(v) for v in c.foot_local]}),
                           "sign": [int(v) for v in fits[k].sign],
                           "offset_deg": [math.degrees(v) for v in fits[k].offset],
                           **_chain_data(fits[k], leg, height, reach)} for k, c in named.items()]},
    })


def _chain_data(fit: LegFit, leg: dict, height: float, reach: float) -> dict:
    """A generic leg's chain keys of its ``[[model.leg]]`` table (none for a closed-form leg)."""
    if fit.topology != "generic":
        return {}
    return {"axes": [float(v) for v in fit.axes.ravel()], "links_m": [float(v) for v in fit.links.ravel()],
            "seed_deg": [math.degrees(v) for v in _seed(fit, leg, height, reach)]}


def _body_box(tree, bodies, mounts, height):
    """``(length, width, thickness)`` [m] of the body: the largest box geom of the base ``bodies``
    (the base and the bodies welded to it), else the mounts' extent (and a thickness of 0.4 x the
    stance height); only plots and the stance check use them."""
    boxes = [g for g in range(len(tree.geom_name)) if tree.geom_body[g] in bodies and tree.geom_box_half[g].all()]
    if boxes:
        g = max(boxes, key=lambda k: float(np.prod(tree.geom_box_half[k])))
        return tuple(float(2 * v) for v in tree.geom_box_half[g])
    return float(np.ptp(mounts[:, 0])) or 0.1, float(np.ptp(mounts[:, 1])), 0.4 * height


def _rounded(v):
    """Floats of nested data to 12 significant digits (what survives a model file's text)."""
    if isinstance(v, float):
        return float(f"{v:.12g}") + 0.0
    if isinstance(v, dict):
        return {k: _rounded(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_rounded(x) for x in v]
    return v
