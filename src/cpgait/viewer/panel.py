"""The GUI of ``cpgait view`` (viser): the live walk's controls, the replay's timeline, the plots.

Every live control calls :meth:`cpgait.viewer.session.LiveSession.request` (the stepping thread
applies it between chunks); the slider ranges are the configuration's own ranges
(:data:`cpgait.pipeline.config.FIELDS`) narrowed to what a walk of the robot can use.

Plots (uPlot, beside the scene), over the last :data:`PLOT_S` seconds:

* gait diagram: per leg (top: leg 1) the planned support (upper trace) and the measured contact
  (lower trace), each high while the foot is down;
* SSM: the static stability margin [mm] and its bound (the largest margin any point could have on
  the support polygon of the feet in contact);
* foot forces [N]: measured (MuJoCo), else the BFP's reference forces.
"""

from __future__ import annotations

import numpy as np
import viser.uplot as uplot

from ..gaits import gait_names, get_gait
from ..pipeline.config import MIN_STEPS_PER_CYCLE
from ..stability.pcrg import PCRG_KINDS
from .session import PUSH_MPS

#: Seconds of trace the plots show [s].
PLOT_S = 6.0
#: Colours of the legs' series (cycled).
LEG_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf")

#: Slider range, step of each numeric live control (within the field's allowed range).
SLIDERS = {
    "beta": (0.05, 0.95, 0.01),
    "frequency_hz": (0.1, 3.0, 0.05),
    "stroke_mm": (5.0, 150.0, 1.0),
    "step_height_mm": (5.0, 100.0, 1.0),
    "turn_rate": (-1.0, 1.0, 0.05),
    "df_x": (-60.0, 60.0, 1.0),
    "df_y": (-60.0, 60.0, 1.0),
}
#: Labels of the controls on the page (units in brackets).
LABELS = {"gait": "gait", "beta": "beta", "frequency_hz": "frequency [Hz]", "stroke_mm": "stroke [mm]",
          "step_height_mm": "step height [mm]", "turn_rate": "turn rate", "df_x": "DF x [mm]", "df_y": "DF y [mm]",
          "pcrg": "PCRG", "pi_kp": "PI kp", "pi_ki": "PI ki [1/s]"}


#: The plots' x axis: seconds, not dates.
_X = {"x": uplot.Scale(time=False)}


def robot_gaits(n_legs: int) -> list[str]:
    """The gaits defined for an ``n_legs`` robot."""
    return [g for g in gait_names() if get_gait(g).allows(n_legs)]


def _slider(gui, name: str, value: float, hi: float | None = None):
    lo, top, step = SLIDERS[name]
    top = top if hi is None else min(top, hi)
    return gui.add_slider(LABELS[name], min=lo, max=top, step=step, initial_value=float(np.clip(value, lo, top)))


class Plots:
    """The three live plots; :meth:`update` takes a :func:`cpgait.viewer.frame.plot_window`."""

    def __init__(self, gui, leg_names, measured: bool):
        self.names = list(leg_names)
        n = len(self.names)
        z = (np.zeros(2),)
        gait_series = [uplot.Series(label="t [s]")]
        for i, leg in enumerate(self.names):
            c = LEG_COLOURS[i % len(LEG_COLOURS)]
            gait_series += [uplot.Series(label=f"{leg} planned", stroke=c, width=2),
                            uplot.Series(label=f"{leg} contact", stroke="#333333", width=1)]
        self.gait = gui.add_uplot(z * (1 + 2 * n), tuple(gait_series), title="gait: planned (colour) vs contact",
                                  aspect=1.6, scales={"x": uplot.Scale(time=False), "y": uplot.Scale(auto=False, range=(0.0, n + 1.0))},
                                  legend=uplot.Legend(show=False))
        self.ssm = gui.add_uplot(z * 3, (uplot.Series(label="t [s]"), uplot.Series(label="SSM [mm]", stroke="#1f77b4", width=2),
                                         uplot.Series(label="bound [mm]", stroke="#999999", width=1, dash=(4.0, 4.0))),
                                 title="static stability margin [mm]", aspect=2.0, scales=_X)
        what = "measured" if measured else "reference (BFP)"
        self.force = gui.add_uplot(z * (1 + n), (uplot.Series(label="t [s]"),) + tuple(
            uplot.Series(label=leg, stroke=LEG_COLOURS[i % len(LEG_COLOURS)], width=1.5) for i, leg in enumerate(self.names)),
            title=f"foot forces [N], {what}", aspect=2.0, scales=_X)

    def update(self, w: dict) -> None:
        t = w["t"]
        if len(t) < 2:
            return
        n = len(self.names)
        gait = [t]
        for i in range(n):
            y = n - i
            gait += [y - 0.05 + 0.35 * w["stance"][i], y - 0.45 + 0.35 * w["contact"][i]]
        self.gait.data = tuple(gait)
        self.ssm.data = (t, w["ssm_mm"], w["ssm_best_mm"])
        self.force.data = (t, *w["force"])


class LivePanel:
    """The live walk's controls (module docstring) for ``session``; ``on_save``: the callback of
    the "save config" button (called with the viser click event)."""

    def __init__(self, server, session, on_save):
        gui, s = server.gui, session
        c = s.controls()
        self.session = session
        self.status = gui.add_markdown("starting ...")
        with gui.add_folder("gait"):
            self.gait = gui.add_dropdown(LABELS["gait"], robot_gaits(s.robot.n_legs), initial_value=c["gait"])
            self.beta = _slider(gui, "beta", c["beta"])
            self.frequency = _slider(gui, "frequency_hz", c["frequency_hz"], s.cfg.control_hz / MIN_STEPS_PER_CYCLE)
        with gui.add_folder("foot path"):
            self.stroke = _slider(gui, "stroke_mm", c["stroke_mm"])
            self.height = _slider(gui, "step_height_mm", c["step_height_mm"])
            self.turn = _slider(gui, "turn_rate", c["turn_rate"])
            self.df_x = _slider(gui, "df_x", c["df_mm"][0])
            self.df_y = _slider(gui, "df_y", c["df_mm"][1])
        with gui.add_folder("stability loop"):
            self.pcrg = gui.add_dropdown(LABELS["pcrg"], list(PCRG_KINDS), initial_value=c["pcrg"])
            self.kp = gui.add_number(LABELS["pi_kp"], float(c["pi_kp"]), min=0.0, step=0.01)
            self.ki = gui.add_number(LABELS["pi_ki"], float(c["pi_ki"]), min=0.0, step=0.01)
        with gui.add_folder("run"):
            self.pause = gui.add_button("pause")
            self.step = gui.add_button("step", disabled=True)
            self.reset = gui.add_button("reset")
            self.rtf = gui.add_slider("real-time factor", min=0.1, max=4.0, step=0.1, initial_value=1.0)
            self.follow = gui.add_checkbox("camera follows", True)
            self.forces = gui.add_checkbox("force arrows", True, disabled=not s.walk.spec.physics)
            self.push = gui.add_button(f"push ({PUSH_MPS:g} m/s to the left)", disabled=not s.walk.spec.physics)
            self.save = gui.add_button("save config (TOML)")
        self.plots = Plots(gui, s.robot.leg_names, s.walk.spec.physics)
        self._bind()
        self.save.on_click(on_save)

    def _bind(self) -> None:
        s = self.session
        for handle, name in ((self.gait, "gait"), (self.beta, "beta"), (self.frequency, "frequency_hz"),
                             (self.stroke, "stroke_mm"), (self.height, "step_height_mm"), (self.turn, "turn_rate"),
                             (self.pcrg, "pcrg"), (self.kp, "pi_kp"), (self.ki, "pi_ki")):
            handle.on_update(lambda _e, h=handle, n=name: s.request(n, h.value))
        for handle in (self.df_x, self.df_y):
            handle.on_update(lambda _e: s.request("df_mm", (float(self.df_x.value), float(self.df_y.value))))
        self.rtf.on_update(lambda _e: s.request("rtf", self.rtf.value))
        self.pause.on_click(lambda _e: self._toggle_pause())
        self.step.on_click(lambda _e: s.request("step"))
        self.reset.on_click(lambda _e: s.request("reset"))
        self.push.on_click(lambda _e: s.request("push"))

    def _toggle_pause(self) -> None:
        paused = not self.session.paused
        self.session.request("pause" if paused else "resume")
        self.pause.label = "resume" if paused else "pause"
        self.step.disabled = not paused

    def sync(self) -> None:
        """Put the controls back to the values in force (after a control was refused)."""
        c = self.session.controls()
        pairs = ((self.gait, c["gait"]), (self.beta, c["beta"]), (self.frequency, c["frequency_hz"]),
                 (self.stroke, c["stroke_mm"]), (self.height, c["step_height_mm"]), (self.turn, c["turn_rate"]),
                 (self.df_x, c["df_mm"][0]), (self.df_y, c["df_mm"][1]), (self.pcrg, c["pcrg"]), (self.kp, c["pi_kp"]),
                 (self.ki, c["pi_ki"]))
        for handle, value in pairs:
            if handle.value != value:
                handle.value = value


class ReplayPanel:
    """The replay's timeline: a time slider to scrub, play / pause and the playback speed, and
    the run's summary (its metrics)."""

    def __init__(self, server, replay):
        gui, t = server.gui, replay.t
        m = replay.metrics
        self.replay = replay
        gui.add_markdown(f"**replay** `{replay.source}`  \n{m.get('robot', replay.robot.name)} {m.get('gait', '')} "
                         f"beta={m.get('beta', '')} ({m.get('backend', '')}): {len(t)} steps, {t[-1] - t[0]:.2f} s")
        self.status = gui.add_markdown("")
        dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
        self.time = gui.add_slider("time [s]", min=float(t[0]), max=float(t[-1]), step=dt, initial_value=float(t[0]))
        self.play = gui.add_button("play")
        self.speed = gui.add_slider("speed", min=0.1, max=4.0, step=0.1, initial_value=1.0)
        self.follow = gui.add_checkbox("camera follows", True)
        self.forces = gui.add_checkbox("force arrows", True, disabled="force" not in replay.arrays)
        self.playing = False
        self.play.on_click(lambda _e: self._toggle())
        with gui.add_folder("metrics", expand_by_default=False):
            keys = ("ssm_mean_mm", "ssm_min_mm", "speed_mps", "distance_m", "duration_s", "fell", "stop_reason")
            gui.add_markdown("  \n".join(f"{k}: {m[k]:.4g}" if isinstance(m[k], float) else f"{k}: {m[k]}"
                                         for k in keys if k in m))
        self.plots = Plots(gui, replay.robot.leg_names, "force" in replay.arrays)

    def _toggle(self) -> None:
        self.playing = not self.playing
        self.play.label = "pause" if self.playing else "play"
