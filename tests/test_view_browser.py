"""``cpgait view`` in a real browser: headless Chromium (Debian's ``chromium``, driven by Playwright)
opens the page, the tests take screenshots and check that the scene is drawn (not blank; the robot's
pixels where the robot is: they go when the robot is hidden), move a slider and check that the walk
changed (the frequency the app applied, the speed of the walk), and replay a run folder to a given
time and check the pose shown.

Marker ``browser``: skipped with the reason where chromium or playwright is missing
(``tests/setup.sh`` installs both). Each app listens on a free port (port 0).
"""

from __future__ import annotations

import io
import os
import shutil
import time

import numpy as np
import pytest

pytestmark = pytest.mark.browser

CHROMIUM_ARGS = ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-gpu-vsync"]
VIEWPORT = {"width": 960, "height": 640}
#: Save the screenshots here (e.g. to refresh docs/img), when set.
SHOTS_DIR = os.environ.get("CPGAIT_VIEW_SHOTS")


def _chromium() -> str | None:
    for path in ("/usr/bin/chromium", shutil.which("chromium"), shutil.which("chromium-browser")):
        if path and os.path.exists(path):
            return path
    return None


@pytest.fixture(scope="module")
def browser():
    path = _chromium()
    if path is None:
        pytest.skip("no chromium installed (tests/setup.sh installs Debian's chromium)")
    pytest.importorskip("viser", reason="the viewer extra is not installed (pip install -e '.[test]')")
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed (pip install -e '.[test]')")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=path, args=CHROMIUM_ARGS)
        yield b
        b.close()


def _open(browser, app):
    """The app's page once its scene is drawn (software WebGL under load takes seconds)."""
    page = browser.new_page(viewport=VIEWPORT)
    page.goto(app.url)
    page.wait_for_function("() => document.querySelectorAll('[role=slider]').length > 0", timeout=60_000)
    close = page.locator(".mantine-Notification-closeButton")   # "software WebGL rendering detected"
    t0 = time.monotonic()
    while _scene_pixels(page).std() < 5.0:
        if time.monotonic() - t0 > 60.0:
            raise AssertionError("the scene was not drawn within 60 s")
        page.wait_for_timeout(250)
    if close.count():
        close.first.click()
    return page


def _scene_pixels(page) -> np.ndarray:
    import imageio.v3 as iio
    clip = {"x": 0, "y": 0, "width": VIEWPORT["width"] // 2, "height": VIEWPORT["height"]}
    return iio.imread(io.BytesIO(_capture(page, clip)))[..., :3].astype(int)


def _capture(page, clip=None) -> bytes:
    """A PNG of the page from the DevTools protocol's Page.captureScreenshot (about 3x faster than
    Playwright's screenshot on software WebGL, which waits for more frames)."""
    import base64
    cdp = getattr(page, "_cpgait_cdp", None)
    if cdp is None:
        cdp = page._cpgait_cdp = page.context.new_cdp_session(page)
    args = {"format": "png"}
    if clip is not None:
        args["clip"] = {**clip, "scale": 1}
    return base64.b64decode(cdp.send("Page.captureScreenshot", args)["data"])


def _shot(page, name: str) -> np.ndarray:
    import imageio.v3 as iio
    png = _capture(page)
    if SHOTS_DIR:
        with open(os.path.join(SHOTS_DIR, f"view-{name}.png"), "wb") as f:
            f.write(png)
    return iio.imread(io.BytesIO(png))[..., :3].astype(int)


def _robot_pixels(img: np.ndarray) -> int:
    """Pixels of the robot body's blue (the MuJoCo model's ``body_visual``, or scene.BODY_RGB with
    --draw links; shaded) in the middle of the scene (the cameras look just past the robot: it is
    drawn a little left of the canvas's centre), left of the panel (its blue buttons)."""
    h, w = img.shape[:2]
    mid = img[h // 2 - 150:h // 2 + 150, w // 2 - 260:w // 2 + 60]
    r, g, b = mid[..., 0], mid[..., 1], mid[..., 2]
    return int(np.count_nonzero((b > 100) & (b > r + 60) & (b > g + 30) & (r < 130)))


def _wait(cond, timeout: float = 5.0) -> float:
    t0 = time.monotonic()
    while not cond():
        if time.monotonic() - t0 > timeout:
            raise AssertionError("timed out")
        time.sleep(0.005)
    return time.monotonic() - t0


def _until_fewer(page, count, name: str, below: float, timeout_s: float = 20.0) -> int:
    """Screenshots until ``count(image)`` falls below ``below`` (software WebGL under load draws a
    frame a second or slower) or ``timeout_s`` passes; returns the last count."""
    t0 = time.monotonic()
    while True:
        page.wait_for_timeout(300)
        n = count(_shot(page, name))
        if n < below or time.monotonic() - t0 > timeout_s:
            return n


def _robot_visible(app, on: bool) -> None:
    app.scene.robot_drawing.visible = on


def _scene_is_drawn(page, app, name: str) -> None:
    img = _shot(page, name)
    assert img.std() > 5.0, "the page is blank"
    seen = _robot_pixels(img)
    assert seen > 300, f"only {seen} pixels of the robot's colour in the middle of the scene"
    _robot_visible(app, False)
    hidden = _until_fewer(page, _robot_pixels, name + "-hidden", 0.1 * seen)
    _robot_visible(app, True)
    assert hidden < 0.2 * seen, f"{hidden} of the {seen} robot pixels stay when the robot is hidden"


def _replay_app(tmp_path, **cfg):
    """A replay app (port 0) of a walk of ``cfg`` written into ``tmp_path``, and its replay."""
    from cpgait.cli.walk import write_walk_outputs
    from cpgait.pipeline.config import WalkConfig
    from cpgait.pipeline.walk import run_walk
    from cpgait.viewer.app import ReplayApp
    from cpgait.viewer.replay import load

    result = run_walk(WalkConfig(**cfg))
    result.metrics["config"] = result.config.to_dict()
    write_walk_outputs(tmp_path, result)
    replay = load(tmp_path)
    return ReplayApp(replay, host="127.0.0.1", port=0).start(), replay


def _scrub(page, app, t_s: float, tol: float = 1e-6) -> None:
    """Type ``t_s`` into the replay's time box, as a user would, and wait until it is shown."""
    box = page.locator("xpath=//*[text()='time [s]']/ancestor::*[.//input][1]//input[not(@type='hidden')]").first
    box.fill(f"{t_s:g}")
    box.press("Enter")
    _wait(lambda: app.state()["t"] == pytest.approx(t_s, abs=tol))


def test_live_page_draws_the_robot_and_a_slider_steers_the_walk(browser):
    from cpgait.pipeline.config import WalkConfig
    from cpgait.viewer.app import LiveApp
    from cpgait.viewer.session import LiveSession

    app = LiveApp(LiveSession(WalkConfig(robot="quadruped")), host="127.0.0.1", port=0).start()
    try:
        page = _open(browser, app)
        page.wait_for_timeout(800)
        _scene_is_drawn(page, app, "live")
        # the frequency slider, moved with the keyboard as a user would (4 steps of 0.05 Hz)
        thumb = page.locator("xpath=//*[text()='frequency [Hz]']/ancestor::*[.//*[@role='slider']][1]"
                             "//*[@role='slider']").first
        assert float(thumb.get_attribute("aria-valuenow")) == 0.5
        feet0 = app.state()["feet"]
        thumb.focus()
        for _ in range(4):
            page.keyboard.press("ArrowRight")
        latency = _wait(lambda: app.state()["controls"]["frequency_hz"] == pytest.approx(0.7))
        assert latency < 10.0   # the browser under load; the app side lands within a chunk (docs/benchmarks.md)
        s = app.session
        assert s.walk.setpoints.frequency_hz == pytest.approx(0.7)   # what the step loop runs
        t_change = s.t
        _wait(lambda: s.t > t_change + 1.0 / 0.7 + 0.3, timeout=20.0)   # a whole cycle at the new frequency
        a = {k: v.copy() for k, v in s.arrays().items() if k in ("t", "body_pose")}
        sel = a["t"] >= a["t"][-1] - 1.0 / 0.7
        speed = (a["body_pose"][sel][-1, 0] - a["body_pose"][sel][0, 0]) / (a["t"][sel][-1] - a["t"][sel][0])
        assert speed == pytest.approx(s.cfg.stroke_mm * 1e-3 * 0.7 / s.cfg.beta, rel=0.1)
        assert np.abs(app.state()["feet"] - feet0).max() > 0.02   # the feet drawn have moved on
        assert app.fps > 5.0
        page.close()
    finally:
        app.stop()


def test_replay_page_scrubs_to_a_time_and_shows_its_pose(browser, tmp_path):
    app, replay = _replay_app(tmp_path, robot="hexapod", gait="tripod", duration_s=4.0)
    try:
        page = _open(browser, app)
        _scrub(page, app, 2.5)
        k = replay.index_at(2.5)
        st = app.state()
        assert st["row"] == k
        assert np.allclose(st["body"], replay.arrays["body_pose"][k, :3])
        assert np.allclose(st["feet"], replay.arrays["feet_world"][k], atol=1e-5)
        assert not np.allclose(st["body"], replay.arrays["body_pose"][0, :3])
        page.wait_for_timeout(600)
        _scene_is_drawn(page, app, "replay")
        page.close()
    finally:
        app.stop()


def _grid_pixels(img: np.ndarray) -> int:
    """Pixels of the ground grid's greys (viser's cell and section lines: r = g = b, darker than the
    page's background) in the lower middle of the scene, under the robot."""
    h, w = img.shape[:2]
    low = img[h // 2 + 40:h - 40, 40:w // 2 + 60]
    r, g, b = low[..., 0], low[..., 1], low[..., 2]
    return int(np.count_nonzero((np.abs(r - g) < 6) & (np.abs(g - b) < 6) & (r > 90) & (r < 225)))


def test_the_grid_is_under_the_robot_after_100_s_and_the_tab_names_cpgait_and_the_robot(browser, tmp_path):
    app, replay = _replay_app(tmp_path, robot="hexapod", gait="tripod", duration_s=110.0)
    far = replay.arrays["body_pose"][replay.index_at(105.0), :2]
    assert np.linalg.norm(far) > 3.5   # beyond the grid's half side (6 m): a fixed grid would be gone
    try:
        page = _open(browser, app)
        assert page.title() == "cpgait view: hexapod"
        _scrub(page, app, 105.0, tol=0.05)
        page.wait_for_timeout(800)
        app.scene.robot_drawing.visible = False   # the grid alone under where the robot is
        page.wait_for_timeout(800)
        seen = _grid_pixels(_shot(page, "grid-105s"))
        assert seen > 1500, f"only {seen} grid pixels under the robot at t = 105 s"
        app.scene.grid.visible = False
        hidden = _until_fewer(page, _grid_pixels, "grid-105s-hidden", 0.3 * seen)
        assert hidden < 0.3 * seen, f"{hidden} of the {seen} grid pixels stay when the grid is hidden"
        page.close()
    finally:
        app.stop()


def _arrow_pixels(img: np.ndarray) -> int:
    """Pixels of the force arrows' pink (scene.FORCE_RGB, shaded) left of the panel."""
    h, w = img.shape[:2]
    left = img[:, :w // 2 + 60]
    r, g, b = left[..., 0], left[..., 1], left[..., 2]
    return int(np.count_nonzero((r > 190) & (g < 110) & (b > 100) & (b < 200) & (r - g > 120)))


def test_the_force_arrows_are_drawn_at_the_feet_and_switch_off(browser, tmp_path):
    app, _replay = _replay_app(tmp_path, robot="hexapod", gait="tripod", backend="mujoco", duration_s=2.0)
    try:
        page = _open(browser, app)
        _scrub(page, app, 1.5, tol=0.05)
        page.wait_for_timeout(800)
        seen = _arrow_pixels(_shot(page, "forces"))
        assert seen > 150, f"only {seen} pixels of the force arrows' colour"
        page.locator("xpath=//*[text()='force arrows']/ancestor::*[.//input[@type='checkbox']][1]"
                     "//input[@type='checkbox']").first.click()
        _wait(lambda: not app.scene.forces.visible, timeout=10.0)
        off = _until_fewer(page, _arrow_pixels, "forces-off", 0.2 * seen)
        assert off < 0.2 * seen, f"{off} of the {seen} arrow pixels stay with the arrows off"
        page.close()
    finally:
        app.stop()
