"""The ``cpgait view`` server: a viser app showing a live walk (:class:`LiveApp`) or a replay
(:class:`ReplayApp`).

A live app's one background thread steps the :class:`~cpgait.viewer.session.LiveSession` paced to
the real-time factor (controls applied between chunks of at most ``CHUNK_WALL_S``), draws the
scene at up to :data:`FPS` frames per second and the plots at :data:`PLOT_HZ`. The page's callbacks
only queue controls. :meth:`ViewerApp.state` is what the page shows, as data (the tests read it).

Safe by default: the server listens on 127.0.0.1 unless a host is given; a port in use is an
error (viser itself would silently take the next free one).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import socket
import threading
import time
from pathlib import Path

import numpy as np

from ..errors import CpgaitError, WriteError
from .frame import TRAIL_S, plot_window, step_view
from .panel import PLOT_S, LivePanel, ReplayPanel
from .scene import SceneView

#: Most scene frames per second.
FPS = 30.0
#: Plot updates per second.
PLOT_HZ = 5.0
#: The camera's offset from the robot it looks at [m, world]: behind, to the right, above.
CAMERA_OFFSET_M = np.array([-0.6, -0.85, 0.5])
#: Where the camera looks, from the robot [m, world]: a little to the right of it on the screen, so
#: that the panel (on the right of the page) does not hide it.
LOOK_OFFSET_M = np.array([0.12, -0.09, 0.0])


def check_port(host: str, port: int) -> int:
    """``port`` if a server can listen on ``host``:``port`` (0: a free port, chosen now), else a
    one-line error naming the flag."""
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except socket.gaierror as exc:
        raise CpgaitError(f"--host {host}: not an address of this machine ({exc.strerror})") from None
    family, _, _, _, addr = infos[0]
    with contextlib.closing(socket.socket(family, socket.SOCK_STREAM)) as sock:
        try:
            sock.bind(addr)
        except OSError as exc:
            if port and exc.errno in (98, 48):   # EADDRINUSE (Linux, macOS)
                raise CpgaitError(f"--port {port}: in use on {host}; choose another port, or --port 0 for a free "
                                  "one") from None
            raise CpgaitError(f"--host {host} --port {port}: cannot listen there ({exc.strerror})") from None
        return int(sock.getsockname()[1])


def _server(host: str, port: int):
    import viser
    port = check_port(host, port)
    server = viser.ViserServer(host=host, port=port, verbose=False)
    if server.get_port() != port:   # taken between the check and viser's own bind
        server.stop()
        raise CpgaitError(f"--port {port}: in use on {host}; choose another port, or --port 0 for a free one")
    return server


def set_page_title(server, title: str) -> None:
    """The browser tab's title. viser's page is always titled "Viser"; its message that runs a
    script on each client (which it sends to clients that connect later too) sets it. The message
    is viser's own, not its public API: where a viser release drops it, the title stays "Viser"."""
    import json
    try:
        from viser import _messages
        server.scene._websock_interface.queue_message(_messages.RunJavascriptMessage(source=f"document.title = {json.dumps(title)};"))
    except (ImportError, AttributeError, TypeError):   # pragma: no cover - another viser's internals
        pass


class ViewerApp:
    """The server and the scene (the robot drawn as ``drawing``, :data:`~cpgait.viewer.scene.DRAWINGS`,
    None = the default; ``payload`` a payload TOML string of the run's, drawn by the model);
    subclasses add the source (live or replay) and its loop."""

    def __init__(self, robot, terrain, host: str = "127.0.0.1", port: int = 8080, drawing: str | None = None,
                 payload: str | None = None):
        from ..terrain import parse_payload
        self.server = _server(host, port)
        self.host = host
        self.server.gui.configure_theme(control_width="large")
        try:
            self.scene = SceneView(self.server, robot, terrain, drawing,
                                   None if payload is None else parse_payload(payload))
        except BaseException:
            self.server.stop()
            raise
        self.robot = robot
        self.title = f"cpgait view: {robot.name}"
        set_page_title(self.server, self.title)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._frames: list[float] = []
        self.shown = None   # the StepView on the page
        self._origin = np.zeros(2)   # the world point drawn at the origin (follow) [m]

    @property
    def port(self) -> int:
        return int(self.server.get_port())

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/"

    @property
    def fps(self) -> float:
        """Scene frames drawn per second over the last two seconds."""
        f = self._frames
        return (len(f) - 1) / (f[-1] - f[0]) if len(f) > 1 and f[-1] > f[0] else 0.0

    def aim(self, target) -> None:
        """Point the page's cameras (and the "reset view" pose) at ``target`` ``(3,)`` [m] from
        behind, to the right and above (:data:`CAMERA_OFFSET_M`)."""
        t = np.asarray(target, dtype=float) + LOOK_OFFSET_M
        cam = self.server.initial_camera
        cam.look_at, cam.position = t, t + CAMERA_OFFSET_M
        for client in self.server.get_clients().values():
            client.camera.look_at, client.camera.position = t, t + CAMERA_OFFSET_M

    def _draw(self, view, follow: bool) -> None:
        self.scene.draw(view)
        if follow or self.shown is None:   # the robot stays in view: the world moves under it
            self._origin = view.body_xyz[:2].copy()
            self.scene.follow(self._origin)
        if self.shown is None:
            self.aim((0.0, 0.0, view.ground_z))
        self.shown = view
        now = time.monotonic()
        self._frames.append(now)
        while self._frames and self._frames[0] < now - 2.0:
            self._frames.pop(0)

    def start(self) -> "ViewerApp":
        """Run the loop in a background thread; returns self."""
        self._thread = threading.Thread(target=self._loop, name="cpgait-view", daemon=True)
        self._thread.start()
        return self

    def _loop(self) -> None:  # pragma: no cover - overridden
        raise NotImplementedError

    def stop(self) -> None:
        """Stop the loop and the server."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        self.server.stop()

    def serve_forever(self) -> None:
        """Block until Ctrl-C (or :meth:`stop` from another thread)."""
        try:
            while not self._stop.wait(0.5):
                pass
        finally:
            self.stop()


class LiveApp(ViewerApp):
    """A live walk of a :class:`~cpgait.viewer.session.LiveSession` (module docstring);
    ``save_dir``: where the "save config" button writes its TOML file."""

    def __init__(self, session, host: str = "127.0.0.1", port: int = 8080, save_dir=".", terrain=None,
                 drawing: str | None = None):
        super().__init__(session.robot, terrain, host, port, drawing, session.cfg.payload)
        self.session = session
        self.save_dir = Path(save_dir)
        self.saved: Path | None = None
        self.panel = LivePanel(self.server, session, self._save)
        self.panel.forces.on_update(lambda _e: self._redraw_forces())
        self._draw_now()

    def _redraw_forces(self) -> None:
        """The arrows on or off at once, also while the walk is paused."""
        self.scene.show_forces = bool(self.panel.forces.value)
        if self.shown is not None:
            self.scene.draw(self.shown)

    def _save(self, event) -> None:
        text = self.session.config_toml()
        stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
        path = self.save_dir / f"cpgait-view-{self.session.robot.name}-{stamp}.toml"
        try:
            path.write_text(text, encoding="utf-8")
        except OSError as exc:
            self.session.status = str(WriteError(f"cannot write {path} ({exc.strerror})"))
            return
        self.saved = path
        self.session.status = f"saved {path} (cpgait walk --config {path.name} --out DIR)"
        if event is not None and getattr(event, "client", None) is not None:
            event.client.send_file_download(path.name, text.encode("utf-8"))

    def _draw_now(self) -> None:
        s = self.session
        a = s.arrays()
        k = len(a["t"]) - 1
        self.scene.show_forces = bool(self.panel.forces.value)
        self._draw(step_view(s.robot, a, k, int(TRAIL_S * s.cfg.control_hz)), bool(self.panel.follow.value))

    def state(self) -> dict:
        """What the page shows: time [s], the controls in force, paused, status, frame rate [Hz],
        achieved real-time factor, and the drawn feet ``(N, 3)`` / body position ``(3,)`` [m]."""
        s, v = self.session, self.shown
        return {"t": s.t, "controls": s.controls(), "paused": s.paused, "status": s.status, "fps": self.fps,
                "rtf": s.pacer.achieved, "feet": None if v is None else v.links[:, -1].copy(),
                "body": None if v is None else v.body_xyz.copy(), "shown_t": None if v is None else v.t}

    def _loop(self) -> None:
        s = self.session
        last_draw = last_plot = 0.0
        refused = ""
        while not self._stop.is_set():
            now = time.monotonic()
            s.tick(now)
            if s.status != refused or "gait" in s.last_applied:   # refused, or a gait that chose its own beta
                refused = s.status
                if s.stopped is None:
                    self.panel.sync()
                s.last_applied = []
            if now - last_draw >= 1.0 / FPS - 1e-3:
                last_draw = max(now - 0.5 / FPS, last_draw + 1.0 / FPS)   # on schedule, not drifting late
                self._draw_now()
                self.panel.status.content = (f"t = {s.t:.2f} s, {'paused, ' if s.paused else ''}"
                                             f"{self.fps:.0f} fps, real time x{s.pacer.achieved:.2f}"
                                             + (f"  \n**{s.status}**" if s.status else ""))
            if now - last_plot >= 1.0 / PLOT_HZ:
                last_plot = now
                a = s.arrays()
                self.panel.plots.update(plot_window(a, len(a["t"]) - 1, int(PLOT_S * s.cfg.control_hz)))
            wake = min(now + s.cfg.dt, last_draw + 1.0 / FPS)   # the next step or frame, whichever is first
            self._stop.wait(max(0.0, wake - time.monotonic()))
        s.close()


class ReplayApp(ViewerApp):
    """A finished run (:class:`~cpgait.viewer.replay.Replay`) on a timeline."""

    def __init__(self, replay, host: str = "127.0.0.1", port: int = 8080, terrain=None, drawing: str | None = None):
        super().__init__(replay.robot, terrain, host, port, drawing, replay.config.payload)
        self.replay = replay
        self.panel = ReplayPanel(self.server, replay)
        self.panel.time.on_update(lambda _e: self.show(self.panel.time.value))
        self.panel.forces.on_update(lambda _e: self.show(self.panel.time.value))   # redrawn when paused too
        self.show(float(replay.t[0]))

    def show(self, t_s: float) -> None:
        """Draw the row at time ``t_s`` [s] (:meth:`Replay.index_at`) and the plots up to it."""
        r = self.replay
        k = r.index_at(t_s)
        self.scene.show_forces = bool(self.panel.forces.value)
        self._draw(step_view(r.robot, r.arrays, k, int(TRAIL_S * r.rows_per_s)), bool(self.panel.follow.value))
        self.panel.plots.update(plot_window(r.arrays, k, int(PLOT_S * r.rows_per_s)))
        self.panel.status.content = f"t = {r.t[k]:.2f} s (step {k} of {len(r.t) - 1})"

    def state(self) -> dict:
        """The shown time [s], row, body position ``(3,)`` and feet ``(N, 3)`` [m]."""
        v = self.shown
        return {"t": v.t, "row": self.replay.index_at(v.t), "body": v.body_xyz.copy(), "feet": v.links[:, -1].copy(),
                "playing": self.panel.playing, "fps": self.fps}

    def _loop(self) -> None:
        p, r = self.panel, self.replay
        last = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            if p.playing:
                t = float(p.time.value) + (now - last) * float(p.speed.value)
                if t >= r.t[-1]:
                    t, p.playing, p.play.label = float(r.t[-1]), False, "play"
                p.time.value = t   # the slider's own callback draws it
                if self.shown is None or abs(self.shown.t - r.t[r.index_at(t)]) > 1e-12:
                    self.show(t)
            last = now
            self._stop.wait(1.0 / FPS)
