"""The "How to add" recipes of docs/architecture.md, carried out.

Each recipe is a patch under ``tests/recipes/`` that adds a dummy kind exactly as the recipe says.
A test copies ``src/cpgait`` to a temporary folder, applies the patch there (``git apply``),
checks that the patch edits the files the recipe's numbered steps name and as many as the recipe
claims (at most 3 where issue 26 asks it), and walks the patched copy in a subprocess as plain
Python (``NUMBA_DISABLE_JIT=1``: no compile, a few control steps) with the dummy kind selected by
its name, checking the number the dummy defines against the default's.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
RECIPES = Path(__file__).resolve().parent / "recipes"
ARCHITECTURE = ROOT / "docs" / "architecture.md"

#: Most files a recipe may edit (issue 26: a plant, a temporal source, a loop term and a PCRG kind each
#: in 3 files or fewer; the spatial stage is held to it too).
MOST_FILES = 3

#: The short walk every recipe runs (the kinematic crawl, a few control steps).
SHORT = {"duration_s": 0.1}

#: Run walks of the patched copy and save the named arrays of each (plain Python, no compile).
_WALKS = """
import json, sys
import numpy as np
import cpgait
walks, names, out = json.loads(sys.argv[1]), json.loads(sys.argv[2]), sys.argv[3]
saved = {}
for j, fields in enumerate(walks):
    r = cpgait.walk(**fields)
    for name in names:
        if name in r.arrays:
            saved[f"{j}/{name}"] = r.arrays[name]
np.savez(out, **saved)
"""


def recipe(title: str) -> str:
    """The text of the section ``## How to add <title>`` of docs/architecture.md."""
    text = ARCHITECTURE.read_text()
    m = re.search(rf"^## How to add {re.escape(title)}\n(.*?)(?=^## )", text, re.S | re.M)
    assert m, f"docs/architecture.md has no section 'How to add {title}'"
    return m.group(1)


def claimed(section: str) -> tuple[str, int, list[str]]:
    """The recipe's patch, its claimed file count and the file each numbered step edits."""
    m = re.search(r"\*\*(\d+) files?\*\*, carried out by `tests/recipes/([\w.]+\.patch)`", section)
    assert m, "the recipe says how many files it edits and which patch carries it out"
    steps = re.findall(r"^\d+\. `cpgait/([\w/]+\.py)`", section, re.M)
    return m.group(2), int(m.group(1)), steps


def apply_recipe(title: str, tmp_path: Path, copy: bool = True) -> Path:
    """Copy ``src/cpgait`` under ``tmp_path`` (``copy`` False: the copy is there), apply the
    recipe's patch there, check the files it touches against the recipe's text; returns the copy's
    ``src`` folder."""
    patch, count, steps = claimed(recipe(title))
    env = {**os.environ, "GIT_CEILING_DIRECTORIES": str(tmp_path.parent)}
    if copy:
        shutil.copytree(ROOT / "src" / "cpgait", tmp_path / "src" / "cpgait",
                        ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        subprocess.run(["git", "init", "-q"], cwd=tmp_path, check=True, env=env)
    numstat = subprocess.run(["git", "apply", "--numstat", str(RECIPES / patch)], cwd=tmp_path, check=True,
                             capture_output=True, text=True, env=env).stdout
    touched = sorted({line.split("\t")[2].removeprefix("src/cpgait/") for line in numstat.splitlines()})
    done = subprocess.run(["git", "apply", str(RECIPES / patch)], cwd=tmp_path, capture_output=True, text=True,
                          env=env)
    assert done.returncode == 0, f"{patch} no longer applies: update it with the recipe ({done.stderr.strip()})"
    assert touched == sorted(set(steps)), f"{patch} edits {touched}; the recipe's steps name {sorted(set(steps))}"
    assert len(touched) == count, f"{patch} edits {len(touched)} files; the recipe says {count}"
    assert count <= MOST_FILES, f"the recipe edits {count} files; at most {MOST_FILES} are the target"
    return tmp_path / "src"


def walks(src: Path, tmp_path: Path, runs: list[dict], names: list[str], jit: bool = False) -> list[dict]:
    """The arrays ``names`` of one walk per field set in ``runs`` (each over :data:`SHORT`; those
    the walk records), run on the copy at ``src`` in one subprocess: as plain Python, or compiled
    (``jit``)."""
    out = tmp_path / "walks.npz"
    env = {**os.environ, "PYTHONPATH": str(src)}
    if not jit:
        env["NUMBA_DISABLE_JIT"] = "1"
    done = subprocess.run([sys.executable, "-c", _WALKS, json.dumps([{**SHORT, **r} for r in runs]),
                           json.dumps(names), str(out)], env=env, capture_output=True, text=True,
                          timeout=900 if jit else 120)
    assert done.returncode == 0, done.stderr[-3000:]
    with np.load(out) as z:
        return [{n: z[f"{j}/{n}"] for n in names if f"{j}/{n}" in z} for j in range(len(runs))]


def to_world(xy: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Body-frame points (T, 2) in the world at the body poses (T, 6)."""
    c, s = np.cos(pose[:, 5]), np.sin(pose[:, 5])
    return np.stack([c * xy[:, 0] - s * xy[:, 1] + pose[:, 0], s * xy[:, 0] + c * xy[:, 1] + pose[:, 1]], axis=1)


def test_pcrg_kind(tmp_path):
    """``--pcrg mean``: the loop's reference is the mean of every planned foot."""
    src = apply_recipe("a PCRG kind", tmp_path)
    mean, bfp = walks(src, tmp_path, [{"pcrg": "mean", "ref_window_s": 0.0}, {"pcrg": "bfp", "ref_window_s": 0.0}],
                      ["pcrg", "feet_body", "body_pose"])
    want = to_world(mean["feet_body"][:, :, :2].mean(axis=1), mean["body_pose"])
    np.testing.assert_allclose(mean["pcrg"], want, rtol=0, atol=1e-12)
    assert np.abs(bfp["pcrg"] - to_world(bfp["feet_body"][:, :, :2].mean(axis=1), bfp["body_pose"])).max() > 1e-3


def test_temporal_source(tmp_path):
    """``--temporal half``: each leg's phase turns at half the stepping frequency."""
    src = apply_recipe("a temporal source", tmp_path)
    half, acpo = walks(src, tmp_path, [{"temporal": "half", "frequency_hz": 0.5}, {"frequency_hz": 0.5}],
                       ["t", "phase"])
    step = np.diff(half["phase"], axis=0) % 1.0
    dt = np.broadcast_to(np.diff(half["t"])[:, None], step.shape)
    np.testing.assert_allclose(step, 0.25 * dt, rtol=0, atol=1e-12)
    assert (np.abs(np.diff(acpo["phase"], axis=0) % 1.0 - 0.25 * dt) > 0.1 * dt).all()


#: A loop whose next DF is its P term alone (kp 1): no integral, feedforward, slew limit, COP filter or preview.
P_LOOP = {"pi_kp": 1.0, "pi_ki": 0.0, "feedforward": 0.0, "df_rate_mm_s": 0.0, "cop_filter_s": 0.0,
          "ref_window_s": 0.0, "df_limit_mm": 30.0}


def test_loop_term(tmp_path):
    """``--deadband-mm 33``: the P loop's next DF is its COP error on each axis less 33 mm, and 0
    within 33 mm."""
    src = apply_recipe("a stability-loop term", tmp_path)
    names = ["df", "com_world", "pcrg", "body_pose"]
    band, plain = walks(src, tmp_path, [{**P_LOOP, "deadband_mm": 33.0}, P_LOOP], names)
    for a, d in ((band, 33e-3), (plain, 0.0)):   # the COP (the COM here) less the reference, in the body frame
        c, s = np.cos(a["body_pose"][:-1, 5]), np.sin(a["body_pose"][:-1, 5])
        w = a["com_world"][:-1, :2] - a["pcrg"][:-1]
        e = np.stack([c * w[:, 0] + s * w[:, 1], -s * w[:, 0] + c * w[:, 1]], axis=1)
        np.testing.assert_allclose(a["df"][1:], np.clip(np.sign(e) * np.maximum(np.abs(e) - d, 0.0), -0.03, 0.03),
                                   rtol=0, atol=1e-12)
        if d > 0.0:   # errors on both sides of the band
            assert (np.abs(e) < d).any() and (np.abs(e) > d).any()


def test_plant(tmp_path):
    """``--backend stand``: the body stays at the origin, lifted 0.1 m above the walker's stance
    height, with no foot on the ground; the kinematic walker walks on."""
    src = apply_recipe("a plant", tmp_path)
    stand, walker = walks(src, tmp_path, [{"backend": "stand"}, {}], ["body_pose", "contact", "force"])
    np.testing.assert_array_equal(stand["body_pose"][:, :2], 0.0)
    np.testing.assert_allclose(stand["body_pose"][:, 2], walker["body_pose"][:, 2] + 0.1, rtol=0, atol=1e-12)
    assert not stand["contact"].any() and stand["contact"].shape == walker["contact"].shape
    assert stand["force"].shape == walker["contact"].shape and "force" not in walker   # the physics arrays on
    assert walker["body_pose"][-1, 0] > 1e-3 and walker["contact"].any()


def test_spatial_stage(tmp_path):
    """``--spatial neutral``: every foot stays at its neutral point moved by DF; the parametric
    stage's feet follow their path."""
    from cpgait.robots import get_robot

    src = apply_recipe("a spatial stage", tmp_path)
    fields = {"df_mm": (5.0, -3.0), "pcrg": "none"}
    neutral, parametric = walks(src, tmp_path, [{**fields, "spatial": "neutral"}, fields], ["feet_body", "body_pose"])
    want = get_robot("quadruped").neutral_feet_body() + np.array([5e-3, -3e-3, 0.0])
    np.testing.assert_allclose(neutral["feet_body"], np.broadcast_to(want, neutral["feet_body"].shape), rtol=0,
                               atol=1e-12)
    np.testing.assert_array_equal(neutral["body_pose"][:, :2], 0.0)   # the ideal walker does not move
    assert np.abs(parametric["feet_body"] - want).max() > 1e-3


def test_every_registry_entry_names_its_maker():
    """The backends' and the spatial stages' registry entries name callables that exist."""
    from cpgait._lazy import named
    from cpgait.backends.plants import BACKEND_KINDS
    from cpgait.spatial import SPATIAL_CODES, SPATIAL_STAGES

    assert set(SPATIAL_STAGES) == set(SPATIAL_CODES)
    for path in [*SPATIAL_STAGES.values(), *(k.make for k in BACKEND_KINDS.values() if k.make is not None)]:
        assert callable(named(path)), path


#: Every recipe with a walk of its dummy kind.
DUMMIES = {"a PCRG kind": {"pcrg": "mean"}, "a stability-loop term": {"deadband_mm": 33.0},
           "a temporal source": {"temporal": "half"}, "a spatial stage": {"spatial": "neutral"},
           "a plant": {"backend": "stand"}}


@pytest.mark.skipif(os.environ.get("CPGAIT_RECIPES_JIT") != "1",
                    reason="a cold compile of the patched step loop (about 2 min): CPGAIT_RECIPES_JIT=1 runs it")
def test_the_recipes_compile(tmp_path):
    """Every patch applied to one copy (they edit different files), one compiled walk per dummy kind:
    numba types what plain Python does not check. Each dummy's walk is the plain-Python one."""
    for k, title in enumerate(DUMMIES):
        src = apply_recipe(title, tmp_path, copy=k == 0)
    names = ["phase", "feet_body", "body_pose", "df"]
    runs = list(DUMMIES.values())
    for compiled, plain in zip(walks(src, tmp_path, runs, names, jit=True), walks(src, tmp_path, runs, names)):
        for name in names:
            np.testing.assert_allclose(compiled[name], plain[name], rtol=0, atol=1e-9)
