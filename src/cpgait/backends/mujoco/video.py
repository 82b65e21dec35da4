"""Offscreen rendering of a MuJoCo run to MP4 (imported only when a video is asked for).

Frames are rendered while the simulation steps, at ``fps`` (30) frames per second of simulated
time: the MuJoCo backend steps to the first physics step at or after each frame time (inside a
control period if need be) and renders there, so frame times are exact to one physics step (2 ms). The camera ``track`` of the model
(:mod:`cpgait.robots.mjcf`) follows the robot's centre of mass from behind and to the right. Drawn on
the ground: the support polygon (green lines between the feet in contact), the measured centre of
pressure (red disc) and the true COM projection (blue disc), and the same in a top-down map in the
top-right corner (the body hides the ground beneath it from the camera). Below the picture, when the leg names
are given, a gait diagram of the last few seconds: one row per leg, dark where the foot is in
contact, the newest frame at the right edge (drawn with numpy; labels with Pillow, which imageio
depends on).

Headless rendering uses ``MUJOCO_GL=egl`` (set by :mod:`cpgait.backends.mujoco` when unset and
``libEGL`` is present), else ``osmesa``. If neither works the recorder raises a
:class:`~cpgait.errors.CpgaitError` that says what to install. Encoding: imageio with the ffmpeg of
``imageio-ffmpeg`` (H.264, yuv420p).
"""

from __future__ import annotations

import os
from pathlib import Path

import mujoco
import numpy as np

from ...errors import CpgaitError
from ...stability.geometry import support_polygon

FPS = 30
_GL_HELP = ("offscreen rendering needs EGL (Debian/Ubuntu: apt-get install libegl1 libgl1-mesa-dri) or "
            "OSMesa (apt-get install libosmesa6; then MUJOCO_GL=osmesa)")


def _check_size(size) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in size)
    except (TypeError, ValueError):
        raise CpgaitError(f"video size {size!r} is not (width, height)") from None
    if not (16 <= w <= 4096 and 16 <= h <= 4096) or w % 16 or h % 16:
        raise CpgaitError(f"video size {w}x{h} is not allowed; width and height in [16, 4096], multiples of 16")
    return w, h


class FrameRenderer:
    """Offscreen frames of ``model`` from camera ``camera`` with the run's overlays (module
    docstring), ``size`` = (width, height); a frame is ``(height + strip, width, 3)`` uint8.
    ``render_s`` counts the time spent rendering [s]."""

    def __init__(self, model, *, size=(640, 480), camera: str = "track", legs: tuple[str, ...] | None = None,
                 strip_frames: int = 4 * FPS):
        w, h = _check_size(size)
        self.camera = camera
        self.render_s = 0.0
        self._strip = GaitStrip(legs, w, int(strip_frames)) if legs else None
        self._inset = SupportInset(min(w, h) // 4) if min(w, h) >= 128 else None
        gl = os.environ.get("MUJOCO_GL", "")
        if gl in ("disable", "disabled", "off", "false", "0"):
            raise CpgaitError(f"no OpenGL for offscreen rendering was found (MUJOCO_GL={gl}); {_GL_HELP}")
        try:
            self._renderer = mujoco.Renderer(model, height=h, width=w)
        except Exception as exc:  # noqa: BLE001  (GL back ends fail with many exception types)
            raise CpgaitError(f"cannot render offscreen with MUJOCO_GL={gl or '(default)'}: {exc}; {_GL_HELP}") from None

    def _disc(self, scn, xyz, radius, rgba):
        if scn.ngeom >= scn.maxgeom:
            return
        g = scn.geoms[scn.ngeom]
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_CYLINDER, np.array([radius, 0.0015, 0.0]),
                            np.asarray(xyz, dtype=float), np.eye(3).ravel(), np.asarray(rgba, dtype=np.float32))
        scn.ngeom += 1

    def _line(self, scn, a, b, rgba):
        if scn.ngeom >= scn.maxgeom:
            return
        g = scn.geoms[scn.ngeom]
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.eye(3).ravel(),
                            np.asarray(rgba, dtype=np.float32))
        mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, 0.003, np.asarray(a, dtype=float),
                             np.asarray(b, dtype=float))
        scn.ngeom += 1

    def frame(self, data, *, support_xyz=None, cop_xy=None, com_xy=None, contact=None, planned=None) -> np.ndarray:
        """The frame of ``data``'s state with its overlays.

        ``support_xyz`` ``(K, 3)`` [m]: ground points under the feet in contact, in polygon order or
        not (the convex hull is drawn); ``cop_xy``, ``com_xy`` ``(2,)`` [m] or None; ``contact``
        ``(N,)`` bool, the feet in contact, and ``planned`` ``(N,)`` bool, the planned support (None: as
        measured), for the gait diagram (one column block per frame).
        """
        import time
        t0 = time.perf_counter()
        r = self._renderer
        r.update_scene(data, camera=self.camera)
        scn = r.scene
        z = 0.001
        hull = _support_hull(support_xyz)
        if len(hull):
            z = float(np.asarray(support_xyz, dtype=float)[:, 2].mean()) + 0.001
            for i in range(len(hull) if len(hull) > 1 else 0):
                a, b = hull[i], hull[(i + 1) % len(hull)]
                self._line(scn, a + [0, 0, 0.001], b + [0, 0, 0.001], (0.1, 0.8, 0.2, 1))
        if com_xy is not None:
            self._disc(scn, (com_xy[0], com_xy[1], z), 0.008, (0.1, 0.3, 0.95, 1))
        if cop_xy is not None:
            self._disc(scn, (cop_xy[0], cop_xy[1], z + 0.0005), 0.006, (0.95, 0.15, 0.1, 1))
        frame = r.render()
        if self._inset is not None:
            self._inset.draw(frame, hull, cop_xy, com_xy)
        if self._strip is not None:
            self._strip.push(contact, planned)
            frame = np.concatenate((frame, self._strip.image()), axis=0)
        self.render_s += time.perf_counter() - t0
        return frame

    def close(self) -> None:
        """Release the renderer (idempotent)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


class VideoRecorder:
    """Render ``model`` with camera ``camera`` into ``path`` (MP4) at ``fps``; ``size`` = (width, height).

    ``maybe_capture(data, t, ...)`` renders a frame (:class:`FrameRenderer`) when simulated time
    ``t`` [s] reached the next frame time; ``close()`` finishes the file. ``frames`` counts the
    frames written, ``render_s`` the time spent rendering and encoding [s].
    """

    def __init__(self, model, path, *, size=(640, 480), fps: int = FPS, camera: str = "track",
                 legs: tuple[str, ...] | None = None, diagram_s: float = 4.0):
        self.path = Path(path)
        if self.path.suffix.lower() != ".mp4":
            raise CpgaitError(f"--video {str(path)!r} must end in .mp4")
        if not self.path.parent.exists():
            raise CpgaitError(f"--video {str(path)!r}: the folder {str(self.path.parent)!r} does not exist")
        self.fps = int(fps)
        self.camera = camera
        self.frames = 0
        self.render_s = 0.0
        self._next_t = 0.0
        self._writer = None
        self._frames = FrameRenderer(model, size=size, camera=camera, legs=legs,
                                     strip_frames=int(round(diagram_s * self.fps)))
        import imageio.v2 as imageio
        try:
            self._writer = imageio.get_writer(str(self.path), fps=self.fps, codec="libx264", quality=7,
                                              pixelformat="yuv420p", macro_block_size=16)
        except Exception as exc:  # noqa: BLE001
            self._frames.close()
            raise CpgaitError(f"cannot write the video {str(path)!r}: {exc}") from None

    def maybe_capture(self, data, t: float, **overlays) -> bool:
        """Render and append a frame if ``t`` reached the next frame time; returns whether it did
        (``overlays``: :meth:`FrameRenderer.frame`'s keywords)."""
        if t + 1e-9 < self._next_t:
            return False
        import time
        t0 = time.perf_counter()
        self._next_t += 1.0 / self.fps
        self._writer.append_data(self._frames.frame(data, **overlays))
        self.frames += 1
        self.render_s += time.perf_counter() - t0
        return True

    def close(self) -> None:
        """Finish the MP4 and release the renderer (idempotent)."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None
            self._frames.close()


class GaitStrip:
    """A scrolling gait diagram ``(height, width, 3)`` uint8 for the bottom of a video frame.

    One row per leg (names on the left), one column block per video frame over the last
    ``n_frames`` frames: dark where the foot was in contact as planned, light grey where it was in
    planned support but carried no load, red where it carried load in planned transfer (a dragging
    swing foot). The height is a multiple of 16 (the video encoder's macro block).
    """

    PLANNED_UNLOADED = (190, 190, 190)
    CONTACT = (30, 30, 30)
    DRAGGING = (200, 40, 40)

    ROW_PX = 12
    LABEL_PX = 40

    def __init__(self, names, width: int, n_frames: int):
        self.names = tuple(names)
        self.width = int(width)
        self.n_frames = max(2, int(n_frames))
        rows = len(self.names) * self.ROW_PX + 8
        self.height = -(-rows // 16) * 16
        self._history = np.zeros((self.n_frames, len(self.names)), dtype=bool)
        self._planned = np.zeros((self.n_frames, len(self.names)), dtype=bool)
        self._background = self._draw_background()

    def _draw_background(self) -> np.ndarray:
        img = np.full((self.height, self.width, 3), 245, dtype=np.uint8)
        try:
            from PIL import Image, ImageDraw
            pil = Image.fromarray(img)
            draw = ImageDraw.Draw(pil)
            for i, name in enumerate(self.names):
                draw.text((4, 4 + i * self.ROW_PX), name, fill=(40, 40, 40))
            img = np.asarray(pil).copy()
        except ImportError:  # labels are a nicety; the bars carry the information
            pass
        return img

    def push(self, contact, planned=None) -> None:
        """Append one frame's contact flags ``(N,)`` (None: no foot down) and the planned support
        ``(N,)`` (None: as measured)."""
        self._history = np.roll(self._history, -1, axis=0)
        self._planned = np.roll(self._planned, -1, axis=0)
        self._history[-1] = False if contact is None else np.asarray(contact, dtype=bool)
        self._planned[-1] = self._history[-1] if planned is None else np.asarray(planned, dtype=bool)

    def image(self) -> np.ndarray:
        img = self._background.copy()
        x0, x1 = self.LABEL_PX, self.width - 4
        cols = np.linspace(x0, x1, self.n_frames + 1).astype(int)
        for i in range(len(self.names)):
            y0 = 4 + i * self.ROW_PX + 1
            y1 = y0 + self.ROW_PX - 3
            for k in np.flatnonzero(self._history[:, i] | self._planned[:, i]):
                loaded, planned = self._history[k, i], self._planned[k, i]
                colour = self.CONTACT if loaded and planned else self.DRAGGING if loaded else self.PLANNED_UNLOADED
                img[y0:y1, cols[k]:max(cols[k + 1], cols[k] + 1)] = colour
        return img


class SupportInset:
    """A top-down map in the top-right corner of a frame: the support polygon (green), the measured
    COP (red) and the true COM (blue), centred on the COM, forward (+x) up, left (+y) to the left,
    ``span_m`` across (None: 2.5 x the farthest foot of the first support drawn, then fixed, so a
    long robot fits and the scale does not change during the video). Under the body the camera
    cannot see them on the ground; here it can."""

    def __init__(self, size_px: int, span_m: float | None = None, margin_px: int = 6):
        self.size = int(size_px)
        self.scale = None if span_m is None else self.size / float(span_m)   # px per m
        self.margin = int(margin_px)

    def _px(self, xy, centre) -> tuple[float, float]:
        c = self.size / 2.0
        return c - (xy[1] - centre[1]) * self.scale, c - (xy[0] - centre[0]) * self.scale

    def draw(self, frame: np.ndarray, hull_xyz, cop_xy, com_xy) -> None:
        """Draw the map into ``frame`` (H, W, 3) uint8, in place; ``hull_xyz`` (K, 3) [m], the support
        polygon in order (:func:`_support_hull`)."""
        if com_xy is None:
            return
        try:
            from PIL import Image, ImageDraw
        except ImportError:  # the ground drawing carries the same information
            return
        n = self.size
        pil = Image.new("RGB", (n, n), (250, 250, 250))
        draw = ImageDraw.Draw(pil)
        centre = np.asarray(com_xy, dtype=float)
        if self.scale is None:
            if not len(hull_xyz):
                return
            reach = float(np.max(np.abs(hull_xyz[:, :2] - centre)))   # the farthest foot is a hull vertex
            self.scale = self.size / max(2.5 * reach, 0.1)
        if len(hull_xyz):
            ring = [self._px(p, centre) for p in hull_xyz]
            if len(ring) >= 3:
                draw.polygon(ring, fill=(215, 240, 215), outline=(20, 150, 40))
            elif len(ring) == 2:
                draw.line(ring, fill=(20, 150, 40), width=2)
            for u, v in ring:
                draw.ellipse((u - 2, v - 2, u + 2, v + 2), fill=(20, 150, 40))
        for xy, colour, r in ((com_xy, (25, 75, 240), 4), (cop_xy, (240, 40, 25), 3)):
            if xy is not None:
                u, v = self._px(xy, centre)
                draw.ellipse((u - r, v - r, u + r, v + r), fill=colour)
        draw.rectangle((0, 0, n - 1, n - 1), outline=(120, 120, 120))
        draw.text((3, 2), "top view", fill=(90, 90, 90))
        x0 = frame.shape[1] - n - self.margin
        frame[self.margin:self.margin + n, x0:x0 + n] = np.asarray(pil)


def _support_hull(support_xyz) -> np.ndarray:
    """The support polygon (K, 3) [m] of the ground points ``support_xyz`` (K0, 3) or None, in hull
    order (:func:`cpgait.stability.geometry.support_polygon`), each vertex with its own height."""
    if support_xyz is None or not len(support_xyz):
        return np.zeros((0, 3))
    pts = np.asarray(support_xyz, dtype=float)
    hull = support_polygon(pts[:, :2], np.ones(len(pts), dtype=bool))   # vertices are copies of input points
    return pts[[int(np.argmin(np.sum((pts[:, :2] - v) ** 2, axis=1))) for v in hull]]
