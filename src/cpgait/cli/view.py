"""``cpgait view``: watch and steer a walk live in the browser, or replay a finished run.

    cpgait view --robot hexapod --gait tripod              # a live walk: open the printed URL
    cpgait view --backend mujoco --robot quadruped         # the same in MuJoCo physics
    cpgait view --replay runs/quad                         # a cpgait walk --out folder on a timeline
    cpgait view --replay results/small --trial TRIAL_ID    # a trial of a sweep / optimisation store

The walk flags are those of ``cpgait walk`` (:func:`cpgait.cli.walk.add_config_arguments`) without
the SSC-32 and output sections. The
server listens on 127.0.0.1 unless ``--host`` says otherwise; a port in use is an error. Needs the
``[viewer]`` extra (viser). The page: docs/view.md.
"""

from __future__ import annotations

import sys

from ..errors import CpgaitError, check_range
from .walk import add_config_arguments, config_from_args, typed_values

NAME = "view"
HELP = "watch and steer a walk live in the browser, or replay a run folder (needs cpgait[viewer])"
#: Hosts that only this machine reaches.
LOOPBACK = ("127.0.0.1", "localhost", "::1")


def add_arguments(p) -> None:
    from ..viewer.scene import DRAWINGS
    # a live view drives no servos (--port is the page's) and writes no video
    add_config_arguments(p, skip_sections=("hardware", "output"))
    g = p.add_argument_group("viewer")
    g.add_argument("--replay", default=None, metavar="DIR",
                   help="play a finished run: a cpgait walk --out folder (trace.csv, metrics.json), or a results "
                        "store with --trial")
    g.add_argument("--trial", default=None, metavar="ID", help="with --replay STORE: the trial to walk again and play")
    g.add_argument("--port", type=int, default=8080, help="port of the web page, 0 = a free one; default 8080")
    g.add_argument("--host", default="127.0.0.1",
                   help="address to listen on; default 127.0.0.1 (this machine only); 0.0.0.0 opens it to the network")
    g.add_argument("--rtf", type=float, default=1.0, metavar="X", help="real-time factor at the start; default 1")
    g.add_argument("--draw", choices=DRAWINGS, default=None,
                   help="the robot: model = the MuJoCo model's geometry (the default when mujoco is installed), "
                        "links = the kinematic model's links")
    g.add_argument("--save-dir", default=".", metavar="DIR",
                   help="where the page's 'save config' button writes its TOML file; default the current folder")


def _terrain(cfg):
    from ..terrain import make_terrain
    if cfg.terrain == "flat":
        return None
    return make_terrain(cfg.terrain, roughness_mm=cfg.roughness_mm, terrain_seed=cfg.terrain_seed,
                        slope_rad=cfg.slope_rad, distance_m=cfg.planned_distance_m)


def run(args) -> int:
    from pathlib import Path

    try:
        import viser  # noqa: F401
    except ImportError:
        raise CpgaitError("cpgait view needs the viewer extra: pip install 'cpgait[viewer]'") from None
    from ..viewer.app import LiveApp, ReplayApp, check_port

    if not 0 <= args.port <= 65535:
        raise CpgaitError(f"--port {args.port}: out of range; must be in [0, 65535]")
    rtf = check_range("--rtf", args.rtf, 0.0, 100.0, lo_open=True)
    if args.trial is not None and args.replay is None:
        raise CpgaitError(f"--trial {args.trial}: needs --replay STORE (a sweep's or optimisation's folder)")
    if not Path(args.save_dir).is_dir():
        raise CpgaitError(f"--save-dir {args.save_dir!r} is not a folder")
    check_port(args.host, args.port)   # before anything slow: a busy port fails at once
    if args.replay is not None:
        typed = sorted(typed_values(args)[1].values())
        if typed or args.config:
            raise CpgaitError(f"{(typed or ['--config'])[0]}: --replay plays the run as it was recorded; walk flags "
                              "do not apply")
        from ..viewer.replay import load
        replay = load(args.replay, args.trial)
        app = ReplayApp(replay, args.host, args.port, terrain=_terrain(replay.config), drawing=args.draw)
    else:
        from ..viewer.session import LiveSession, live_config
        cfg = live_config(config_from_args(args))   # every refusal before the slow part
        print("cpgait view: building the walk (the first run after an install compiles the step loop: a minute or "
              "two)", file=sys.stderr, flush=True)
        session = LiveSession(cfg)
        session.request("rtf", rtf)
        app = LiveApp(session, args.host, args.port, save_dir=args.save_dir, terrain=_terrain(session.cfg),
                      drawing=args.draw)
    where = ("this machine only" if args.host in LOOPBACK else
             "every network this machine is on: anyone who reaches it can steer the walk")
    print(f"cpgait view: {app.url} (listening on {args.host}: {where}); Ctrl-C stops", flush=True)
    app.start()
    try:
        app.serve_forever()
    except KeyboardInterrupt:
        print("cpgait view: stopped", file=sys.stderr)
    return 0

