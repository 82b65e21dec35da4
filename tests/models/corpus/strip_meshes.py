"""Refresh one corpus entry from an upstream git checkout, leaving meshes and textures out.

Usage::

    python tests/models/corpus/strip_meshes.py CHECKOUT MODEL NAME

    # e.g.
    git clone https://github.com/google-deepmind/mujoco_menagerie /tmp/menagerie
    python tests/models/corpus/strip_meshes.py /tmp/menagerie unitree_go2/go2.xml menagerie_go2
    git clone https://github.com/unitreerobotics/unitree_ros /tmp/unitree_ros
    python tests/models/corpus/strip_meshes.py /tmp/unitree_ros \
        robots/a1_description/urdf/a1.urdf unitree_a1_urdf

``MODEL`` is the model file's path inside ``CHECKOUT``; ``NAME`` the folder under
``tests/models/corpus/``.  Copied byte for byte (the model text is never edited):

* the model file, plus any MJCF ``<include file=...>`` it pulls in;
* the licence: the first ``LICENSE*``/``COPYING*`` found from the model's folder up to the
  checkout root, saved as ``LICENSE``;
* ``README.md`` and ``package.xml`` of the model's folder or of the ROS package above it.

Mesh, texture, height-field and skin files (MJCF ``file=`` of ``mesh``/``texture``/``hfield``/
``skin``, URDF ``<mesh filename=...>``) are *not* copied; they are listed, with the checkout's
commit, so that ``SOURCES.md`` can be updated by hand.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

CORPUS = Path(__file__).resolve().parent
ASSET_TAGS = {"mesh", "texture", "hfield", "skin"}


def _includes_and_assets(path: Path):
    """(included xml files, referenced asset file names) of one model file."""
    includes, assets = [], []
    for el in ET.parse(path).getroot().iter():
        ref = el.get("file") if el.tag in ASSET_TAGS | {"include"} else None
        ref = ref or (el.get("filename") if el.tag == "mesh" else None)
        if ref:
            (includes if el.tag == "include" else assets).append(ref)
    return includes, assets


def _find_up(start: Path, root: Path, patterns) -> Path | None:
    for d in [start, *start.parents]:
        for pat in patterns:
            hits = sorted(p for p in d.glob(pat) if p.is_file())
            if hits:
                return hits[0]
        if d == root:
            return None
    return None


def refresh(checkout: Path, model: str, name: str) -> Path:
    checkout = checkout.resolve()
    src = (checkout / model).resolve()
    dest = CORPUS / name
    dest.mkdir(parents=True, exist_ok=True)
    todo, left_out = [src], []
    while todo:  # the model and its <include>d files, same relative layout
        f = todo.pop()
        out = dest / f.relative_to(src.parent)
        out.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(f, out)
        inc, assets = _includes_and_assets(f)
        todo += [(f.parent / i).resolve() for i in inc]
        left_out += assets
    lic = _find_up(src.parent, checkout, ["LICENSE*", "LICENCE*", "COPYING*"])
    if lic:
        shutil.copyfile(lic, dest / "LICENSE")
    for extra in ("README.md", "package.xml"):
        hit = next((d / extra for d in (src.parent, src.parent.parent) if (d / extra).is_file()), None)
        if hit:
            shutil.copyfile(hit, dest / extra)
    try:
        commit = subprocess.run(["git", "-C", str(checkout), "rev-parse", "HEAD"],
                                capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"
    print(f"{name}: {model} @ {commit}")
    print(f"  licence: {lic.relative_to(checkout) if lic else 'NOT FOUND'}")
    print(f"  left out {len(left_out)} mesh/texture references: {sorted(set(left_out))}")
    return dest


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    refresh(Path(sys.argv[1]), sys.argv[2], sys.argv[3])
