"""The one step loop (cpgait.pipeline.step): any chunk of steps gives the same walk, a video
renders without changing it, the plain-Python run of the same source agrees, Ctrl-C keeps what ran."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from cpgait.pipeline.build import build
from cpgait.pipeline.config import WalkConfig, resolve
from cpgait.pipeline.walk import Walk, make_backend, run_walk


def _same(a: dict, b: dict, atol: float = 0.0) -> None:
    assert set(a) == set(b)
    for name in a:
        np.testing.assert_allclose(a[name], b[name], rtol=0, atol=atol, err_msg=name)


def _stepwise(cfg: WalkConfig, chunk: int, backend=None) -> dict:
    cfg = resolve(cfg)
    b = build(cfg)
    w = Walk(b, make_backend(cfg, b.robot) if backend is None else backend)
    w.start()
    while w.k < w.n_steps:
        w.run_to(min(w.n_steps, w.k + chunk))
    if w.backend is not None:
        w.backend.close()
    return w.arrays()


@pytest.mark.parametrize("chunk", [1, 7])
def test_any_chunk_gives_the_same_kinematic_walk(chunk):
    cfg = WalkConfig(robot="hexapod", gait="wave", beta=0.8, pcrg="ac", duration_s=2.0, switch_to="tripod",
                     switch_at_s=1.0, transition_s=0.3)
    _same(_stepwise(cfg, chunk), run_walk(cfg).arrays)


def test_any_chunk_gives_the_same_mujoco_walk():
    """Not behind the physics marker: the compiled MuJoCo path in the fast suite."""
    cfg = WalkConfig(backend="mujoco", robot="quadruped", pcrg="bfp", duration_s=0.6)
    _same(_stepwise(cfg, 1), run_walk(cfg).arrays)


@pytest.mark.physics
def test_a_video_renders_between_chunks_without_changing_the_walk(tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    base = WalkConfig(backend="mujoco", robot="hexapod", gait="tripod", pcrg="cc", duration_s=1.0,
                      control_hz=25.0)   # 40 ms periods: every frame but a few falls inside one
    plain = run_walk(base)
    try:
        filmed = run_walk(base.replace(video=str(tmp_path / "w.mp4")))
    except Exception as exc:   # no offscreen GL on this machine
        pytest.skip(f"no video: {exc}")
    _same(plain.arrays, filmed.arrays)
    assert filmed.metrics["video_frames"] == 31


def test_plain_python_runs_the_same_source():
    """``NUMBA_DISABLE_JIT=1`` runs the step loop's own source as Python: the same walk."""
    cfg = dict(robot="quadruped", pcrg="bfp", temporal="uv", duration_s=0.5)
    code = ("import json, sys; from cpgait.pipeline.config import from_dict; from cpgait.pipeline.walk import run_walk;"
            "a = run_walk(from_dict(json.loads(sys.argv[1]))).arrays;"
            "print(json.dumps({k: v.astype(float).tolist() for k, v in a.items()}))")
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    out = subprocess.run([sys.executable, "-c", code, json.dumps(cfg)], env=env, capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    py = {k: np.array(v) for k, v in json.loads(out.stdout).items()}
    jit = {k: v.astype(float) for k, v in run_walk(WalkConfig(**cfg)).arrays.items()}
    _same(py, jit, atol=1e-9)


@pytest.mark.physics
def test_ctrl_c_during_a_chunk_keeps_what_ran(sigint_raises):
    cfg = resolve(WalkConfig(backend="mujoco", duration_s=600.0, robot="hexapod", pcrg="ac"))
    run_walk(cfg.replace(duration_s=0.2))   # compile outside the timed part
    backend = make_backend(cfg, build(cfg).robot)
    sent: list[float] = []
    done = threading.Event()

    def interrupt():   # Ctrl-C from another thread once the walk steps: the main thread is inside a chunk
        while not done.is_set() and backend._k < 100:
            time.sleep(0.005)
        if not done.is_set():
            sent.append(time.perf_counter())
            os.kill(os.getpid(), signal.SIGINT)

    sender = threading.Thread(target=interrupt, daemon=True)
    t0 = time.perf_counter()
    sender.start()
    try:
        res = run_walk(cfg, backend=backend)
    finally:
        done.set()
        sender.join()
    t1 = time.perf_counter()
    m, a = res.metrics, res.arrays
    assert m["stop_reason"] == "interrupted", (
        f"{m['stop_reason']} after {t1 - t0:.2f} s and {len(a['t'])} rows; SIGINT sent at "
        f"{[round(t - t0, 2) for t in sent]} s; handler {signal.getsignal(signal.SIGINT)!r}")
    n = len(a["t"])
    assert 10 < n < cfg.duration_s * cfg.control_hz
    assert backend._k == n - 1          # every physics period that ran has its row
    assert np.isfinite(a["body_pose"]).all() and np.isfinite(a["pcrg"][1:]).all()
    np.testing.assert_allclose(np.diff(a["t"]), cfg.dt, atol=1e-9)


def test_an_unknown_stage_code_is_an_error_not_a_silent_default():
    from cpgait.stability.pcrg import PCRG_CODES, pcrg_point
    with pytest.raises(Exception, match="unknown PCRG code"):
        pcrg_point(max(PCRG_CODES.values()) + 1, np.zeros((3, 3)), np.ones(3))
    b = build(resolve(WalkConfig(duration_s=0.2)))
    b = dataclasses.replace(b, params=b.params._replace(temporal=b.params.temporal._replace(kind=99)))
    with pytest.raises(Exception, match="unknown temporal source"):
        Walk(b).start()


def test_pcrg_kernel_matches_shapely_and_the_weighted_mean_on_random_and_degenerate_feet():
    from shapely.geometry import MultiPoint

    from cpgait.stability.pcrg import PCRG_CODES as KIND_CODES, pcrg_point
    rng = np.random.default_rng(7)
    cases = []
    for _ in range(300):
        n = int(rng.integers(2, 9))
        cases.append((rng.uniform(-0.2, 0.2, (n, 3)), rng.uniform(0, 5, n) * (rng.random(n) < 0.7)))
    line = np.array([[0.0, 0.0, 0], [0.1, 0.1, 0], [0.2, 0.2, 0], [0.05, 0.05, 0]])
    cases += [(line, np.ones(4)),                                   # collinear
              (np.zeros((4, 3)), np.ones(4)),                       # all feet on one point
              (np.array([[0.1, 0, 0], [0.1, 0, 0], [0, 0.1, 0]]), np.array([1.0, 1.0, 0.0])),  # a duplicate
              (rng.uniform(-0.2, 0.2, (6, 3)), np.zeros(6))]         # no reference force at all
    for feet, f in cases:
        loaded = feet[f > 0] if (f > 0).any() else feet
        hull = MultiPoint([tuple(p) for p in loaded[:, :2]]).convex_hull
        ac = hull.centroid
        cc = hull.exterior.centroid if hull.geom_type == "Polygon" else hull.centroid
        w = np.maximum(f, 0) / f.sum() if f.sum() > 0 else np.full(len(f), 1 / len(f))
        want = {"bfp": w @ feet[:, :2], "ac": (ac.x, ac.y), "cc": (cc.x, cc.y)}
        for kind in ("bfp", "ac", "cc"):
            got = pcrg_point(KIND_CODES[kind], np.ascontiguousarray(feet), f)
            np.testing.assert_allclose(got, want[kind], rtol=0, atol=1e-12, err_msg=(kind, feet, f))


def test_without_numba_s_dispatcher_internals_the_entry_point_is_the_kernel_itself():
    """cpgait.pipeline.fastcall on a numba release whose dispatcher lacks the internals it reads: the
    kernel comes back (numba's own dispatch), and calling it gives what the compiled entry gives."""
    from numba import njit

    from cpgait.pipeline.fastcall import entry_point

    @njit
    def add(a, b):
        return a + b

    class Reduced:   # a dispatcher with overloads but without typeof_pyval
        overloads = {}

        def __call__(self, *args):
            return add(*args)

    reduced = Reduced()
    args = (np.arange(3.0), np.ones(3))
    assert entry_point(reduced, args) is reduced
    np.testing.assert_array_equal(entry_point(reduced, args)(*args), entry_point(add, args)(*args))
    assert entry_point(add, args) is not add   # the real dispatcher: its compiled entry point


def test_the_entry_point_shortcut_keys_exactly_what_numba_types():
    """cpgait.pipeline.fastcall: two argument values share a fingerprint exactly when numba's typeof
    gives them the same type, so an entry point kept under a fingerprint takes the arguments it was
    compiled for (arrays of each dtype, layout and writeability; tuples, namedtuples; scalars)."""
    from collections import namedtuple

    from numba.core.typing.typeof import Purpose, typeof

    from cpgait.pipeline.fastcall import _fingerprint

    def ty(v):
        return typeof(v, Purpose.argument)

    a = np.zeros((4, 3))
    ro = a.copy()
    ro.flags.writeable = False
    ro2 = ro.copy()
    ro2.flags.writeable = False
    Pair, Other = namedtuple("Pair", "x y"), namedtuple("Other", "x y")
    values = [a, a.copy(), ro, np.asfortranarray(a), a[:, 1], a[::2], a.T, np.zeros(3), np.zeros(3, dtype=np.int64),
              np.zeros((1, 1)), np.zeros(0), np.zeros((2, 3), dtype=np.float32), np.zeros(2, dtype=bool),
              np.zeros(2, dtype=np.dtype([("a", "f8"), ("b", "f8")])),
              np.zeros(2, dtype=np.dtype([("a", "f8"), ("b", "f8")], align=True)),
              1.5, 2.0, 3, -7, 2 ** 40, 2 ** 63, True, False, np.float64(1.0), np.int64(3),
              (a, 1.0), (a.copy(), 2.0), (ro, 1.0), (a, 1), (1.0, 2.0), Pair(a, 1.0), Other(a, 1.0), Pair(a, (ro, 3)),
              Pair(a.copy(), (ro.copy(), 4)), Pair(a, (a, 3))]
    for v in values:
        for w in values:
            same_key = _fingerprint(v, ty) == _fingerprint(w, ty)
            assert same_key <= (ty(v) == ty(w)), (v, w)   # one key never stands for two types
    assert _fingerprint(a, ty) == _fingerprint(a.copy(), ty) and _fingerprint(3, ty) == _fingerprint(-7, ty)
    assert _fingerprint(Pair(a, (ro, 3)), ty) == _fingerprint(Pair(a.copy(), (ro2, 4)), ty)


def test_a_compile_notice_is_printed_once_and_only_while_numba_compiles(capsys):
    """cpgait.pipeline.notice: the one line a first run prints while numba compiles, and only then
    (numba's compile event: a kernel already compiled, or loaded from the cache, prints nothing)."""
    from numba import njit

    from cpgait.pipeline import notice

    @njit
    def twice(x):
        return 2.0 * x

    with notice.compile_notice("compiling the test kernel"):
        assert twice(1.5) == 3.0          # compiles: the notice
    with notice.compile_notice("compiling it again"):
        assert twice(2.5) == 5.0          # compiled already: no notice
    with notice.compile_notice("compiling the test kernel"):
        assert twice(3) == 6.0            # a new signature compiles, but this message was printed already
    err = capsys.readouterr().err
    assert err.count("cpgait: compiling the test kernel\n") == 1 and "again" not in err
    assert err.startswith("cpgait: compiling the test kernel") or "\ncpgait: compiling the test kernel" in err
    notice._PRINTED.discard("compiling the test kernel")
