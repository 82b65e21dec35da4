"""Frame rate and responsiveness of ``cpgait view``'s live walk (docs/benchmarks.md, docs/view.md).

For the kinematic walker and MuJoCo, quadruped and hexapod: a :class:`~cpgait.viewer.app.LiveApp`
runs for ``--seconds`` at real time, a control (the frequency) is changed every half second from
another thread, and the script prints

* the real-time factor achieved (simulated / wall time, the pacer's) and the scene frames per
  second the server drew and sent;
* the control latency: the wall time from a control's request to its being in force in the walk
  (median and largest);
* with ``--browser`` (headless Chromium, as the browser tests): the frames per second the page
  rendered (``requestAnimationFrame`` over two seconds);
* the headroom: the real-time factor achieved when asked for ``--headroom-rtf``;

each with the robot drawn as the MuJoCo model's geometry (``--draw model``) and as the kinematic
model's links (``--draw links``). First, per robot and drawing, the server-side cost of one scene
frame: the step view of a row of a walk's trace and its draw (the poses posted to viser), median
over ``--frames`` rows 1/30 s apart, and the scene messages a frame sends (counted).

    python benchmarks/bench_view.py [--seconds 8] [--frames 300] [--browser] [--only kinematic] [--draw model]
"""

from __future__ import annotations

import argparse
import os
import statistics
import threading
import time

import numpy as np

from cpgait.pipeline.config import WalkConfig
from cpgait.pipeline.walk import run_walk
from cpgait.viewer.app import FPS, LiveApp
from cpgait.viewer.frame import TRAIL_S, step_view
from cpgait.viewer.scene import DRAWINGS, SceneView
from cpgait.viewer.session import LiveSession

CASES = (("kinematic", "quadruped", "wave"), ("kinematic", "hexapod", "tripod"),
         ("mujoco", "quadruped", "wave"), ("mujoco", "hexapod", "tripod"))

RAF_JS = """() => new Promise(done => { let n = 0; const t0 = performance.now();
  function f(t) { n++; if (t - t0 < 2000) requestAnimationFrame(f); else done(n / ((t - t0) / 1000)); }
  requestAnimationFrame(f); })"""


def _latencies(app: LiveApp, seconds: float) -> list[float]:
    s, out = app.session, []
    t_end = time.monotonic() + seconds
    value = 0.5
    while time.monotonic() < t_end:
        value = 0.6 if value == 0.5 else 0.5
        t0 = time.monotonic()
        s.request("frequency_hz", value)
        while s.walk.setpoints.frequency_hz != value and time.monotonic() - t0 < 2.0:
            time.sleep(0.0005)
        out.append(time.monotonic() - t0)
        time.sleep(0.5)
    return out


def frame_cost(robot: str, gait: str, drawing: str, n_frames: int) -> dict:
    """The server-side cost of a scene frame [ms] (median, 90th percentile) and the scene messages
    it sends, over ``n_frames`` rows of a kinematic walk 1/30 s apart."""
    import viser
    r = run_walk(WalkConfig(robot=robot, gait=gait, duration_s=n_frames / FPS))
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        scene = SceneView(server, r.robot, drawing=drawing)
        sent = [0]
        queue = server.scene._queue_scene_message   # every scene message goes through it: count them

        def counted(message):
            sent[0] += 1
            queue(message)
        server.scene._queue_scene_message = counted
        trail = int(TRAIL_S * r.config.control_hz)
        ms = []
        for k in np.linspace(0, len(r.arrays["t"]) - 1, n_frames).astype(int):   # frames 1/FPS s apart
            t0 = time.perf_counter()
            scene.draw(step_view(r.robot, r.arrays, k, trail))
            ms.append(1e3 * (time.perf_counter() - t0))
        ms.sort()
        return {"ms": statistics.median(ms), "p90": ms[int(0.9 * len(ms))], "messages": sent[0] / n_frames}
    finally:
        server.stop()


def run_case(backend: str, robot: str, gait: str, seconds: float, headroom_rtf: float, page_factory=None,
             drawing: str = "model") -> dict:
    app = LiveApp(LiveSession(WalkConfig(robot=robot, gait=gait, backend=backend)), port=0, drawing=drawing).start()
    page = None
    try:
        if page_factory is not None:
            page = page_factory(app.url)
        time.sleep(1.0)
        lat = _latencies(app, seconds)
        res = {"rtf": app.session.pacer.achieved, "fps": app.fps, "lat_med_ms": 1e3 * statistics.median(lat),
               "lat_max_ms": 1e3 * max(lat)}
        if page is not None:
            res["browser_fps"] = page.evaluate(RAF_JS)
        app.session.request("rtf", headroom_rtf)
        time.sleep(3.0)
        res["headroom_rtf"] = app.session.pacer.achieved
    finally:
        if page is not None:
            page.close()
        app.stop()
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=8.0, help="seconds of real-time walking per case")
    ap.add_argument("--headroom-rtf", type=float, default=20.0, help="real-time factor asked for the headroom")
    ap.add_argument("--browser", action="store_true", help="connect headless Chromium (/usr/bin/chromium)")
    ap.add_argument("--only", default=None, choices=("frames", "kinematic", "mujoco"),
                    help="the frame cost only, or the live walks of one backend only")
    ap.add_argument("--draw", default=None, choices=DRAWINGS, help="one drawing only")
    ap.add_argument("--frames", type=int, default=300, help="frames of the frame-cost measurement")
    args = ap.parse_args()
    drawings = DRAWINGS if args.draw is None else (args.draw,)
    print(f"cpus {os.cpu_count()}, load average {os.getloadavg()[0]:.2f}")
    pw = browser = None
    factory = None
    if args.browser:
        from playwright.sync_api import sync_playwright
        pw = sync_playwright().start()
        browser = pw.chromium.launch(executable_path="/usr/bin/chromium",
                                     args=["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"])

        def factory(url):
            page = browser.new_page(viewport={"width": 960, "height": 640})
            page.goto(url)
            page.wait_for_function("() => document.querySelectorAll('[role=slider]').length > 0", timeout=60_000)
            return page
    try:
        for robot, gait in (("quadruped", "wave"), ("hexapod", "tripod")):
            for drawing in drawings if args.only in (None, "frames") else ():
                c = frame_cost(robot, gait, drawing, args.frames)
                print(f"frame cost {robot:9s} --draw {drawing:6s}: {c['ms']:.2f} ms median, {c['p90']:.2f} ms 90th "
                      f"percentile ({1e3 / c['ms']:.0f} frames/s of one core), {c['messages']:.1f} scene messages a "
                      "frame", flush=True)
        for (backend, robot, gait), drawing in ((c, d) for c in CASES for d in drawings):
            if args.only not in (None, backend):
                continue
            r = run_case(backend, robot, gait, args.seconds, args.headroom_rtf, factory, drawing)
            extra = f", browser {r['browser_fps']:.1f} fps" if "browser_fps" in r else ""
            print(f"{backend:9s} {robot:9s} --draw {drawing:6s}: real time x{r['rtf']:.2f}, scene {r['fps']:.1f} fps{extra}, control "
                  f"latency median {r['lat_med_ms']:.1f} ms, max {r['lat_max_ms']:.1f} ms; asked x{args.headroom_rtf:g}: "
                  f"x{r['headroom_rtf']:.1f}", flush=True)
    finally:
        if browser is not None:
            browser.close()
            pw.stop()
    print(f"load average after {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
