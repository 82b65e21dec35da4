"""``cpgait train``: train the FFNN of Models 1 / 2 on a foot path through a robot's IK.

    cpgait train --input uv --shape rounded --hidden 18 --iterations 500 --method batch --out m1.npz
    cpgait train --input acpo --input-norm unit --shape rectangle --hidden 18 --iterations 2000000 \\
                 --method online --out m2.npz
    cpgait train --input uv --mode-shapes rectangle,rounded,triangle --method batch --out modes.npz

``--iterations`` counts epochs for ``batch``, point updates for ``online`` and steps for ``adam``.
With ``--mode-shapes A,B,...`` the network gets the ``mode`` input of section 3.2: shape ``k``
(1-based, in the order given) is trained at ``mode = k`` (the chapter uses 1 = rectangle ... 3 =
triangle); a network refuses a mode outside the trained range. ``--resume FILE`` continues from a
weights file, which must match the architecture, input and robot (else a clear error, exit 2).
"""

from __future__ import annotations

import sys

from ..errors import CpgaitError, check_choice, check_int, check_positive, check_seed
from .common import output_file

NAME = "train"
HELP = "train the feed-forward network (Models 1 and 2) on IK targets of a foot path; writes FILE.npz"


def add_arguments(parser) -> None:
    from ..spatial.ffnn import INPUT_KINDS, INPUT_NORMS, OUTPUTS
    from ..spatial.training import METHODS
    from ..spatial.trajectories import SHAPES

    parser.add_argument("--input", required=True, choices=list(INPUT_KINDS), help="temporal reference fed to the network")
    parser.add_argument("--input-norm", default="raw", choices=list(INPUT_NORMS),
                        help="'unit': rescale a 2-D state to the unit circle before the network (section 4.2)")
    parser.add_argument("--shape", choices=list(SHAPES), help="foot path shape (one network, no mode input)")
    parser.add_argument("--mode-shapes", metavar="A,B,...",
                        help="several shapes selected by a mode input 1, 2, ... (section 3.2)")
    parser.add_argument("--hidden", type=int, default=18, metavar="K", help="hidden units (default 18)")
    parser.add_argument("--iterations", type=int, default=None, metavar="N",
                        help="epochs (batch), point updates (online) or steps (adam); default 500 / 2000000 / 2000")
    parser.add_argument("--method", default="online", choices=list(METHODS),
                        help="batch (Model 1), online point-by-point (Model 2), adam (default online)")
    parser.add_argument("--output", choices=list(OUTPUTS), default=None,
                        help="output layer (default: sigmoid for batch, linear otherwise)")
    parser.add_argument("--learning-rate", type=float, default=None, help="learning rate (method default)")
    parser.add_argument("--points", type=int, default=None, help="training points per shape (1000 batch/adam, 100 online)")
    parser.add_argument("--target-lms-pct", type=float, default=2.0,
                        help="batch/adam stop once the LMS error is below this (default 2)")
    parser.add_argument("--robot", default="quadruped", help="built-in robot name or robot TOML file")
    parser.add_argument("--leg", default=None, help="leg whose IK gives the targets (default the first, LF)")
    parser.add_argument("--stroke-mm", type=float, default=60.0, help="foot path stroke [mm] (default 60)")
    parser.add_argument("--step-height-mm", type=float, default=30.0, help="foot path height [mm] (default 30)")
    parser.add_argument("--corner-radius-mm", type=float, default=None, help="rounded shape's corner radius [mm]")
    parser.add_argument("--beta", type=float, default=0.5, help="support factor the bezier swing is matched to")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument("--resume", metavar="FILE.npz", default=None, help="continue training from a weights file")
    parser.add_argument("--out", required=True, metavar="FILE.npz", help="weights file to write")
    parser.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


#: Most hidden units and training points per shape (the weights and the training set are held in memory).
MAX_HIDDEN = 10_000
MAX_POINTS = 1_000_000
_DEFAULT_ITERATIONS = {"batch": 500, "online": 2_000_000, "adam": 2000}


def _shapes(args) -> list[str]:
    from ..spatial.trajectories import SHAPES
    if args.mode_shapes is None:
        if args.shape is None:
            raise CpgaitError("--shape or --mode-shapes is required")
        return [args.shape]
    shapes = [s.strip() for s in args.mode_shapes.split(",") if s.strip()]
    if len(shapes) < 2:
        raise CpgaitError(f"--mode-shapes = {args.mode_shapes!r} needs at least two shapes, e.g. rectangle,triangle")
    for s in shapes:
        check_choice("--mode-shapes shape", s, SHAPES)
    if len(set(shapes)) != len(shapes):
        raise CpgaitError(f"--mode-shapes = {args.mode_shapes!r} repeats a shape")
    if args.shape is not None and args.shape not in shapes:
        raise CpgaitError(f"--shape {args.shape!r} is not one of --mode-shapes {args.mode_shapes!r}")
    return shapes


def run(args) -> int:
    import numpy as np
    from tqdm import tqdm

    from ..robots import get_robot
    from ..spatial.ffnn_io import load_ffnn, save_ffnn
    from ..spatial.training import TrainConfig, ik_joint_targets, train, training_set
    from ..spatial.trajectories import FootPath

    # ---- validate everything before any work --------------------------------------------
    check_seed("seed", args.seed)
    check_int("hidden", args.hidden, lo=1, hi=MAX_HIDDEN)
    if args.points is not None:
        check_int("points", args.points, lo=2, hi=MAX_POINTS)
    if args.iterations is not None:
        check_int("iterations", args.iterations, lo=1)
    shapes = _shapes(args)
    out = output_file(args.out, args.force, ".npz")
    iterations = _DEFAULT_ITERATIONS[args.method] if args.iterations is None else args.iterations
    config = TrainConfig(method=args.method, hidden=args.hidden, iterations=iterations,
                         learning_rate=args.learning_rate, n_points=args.points,
                         target_lms_pct=args.target_lms_pct, output=args.output, seed=args.seed)
    spec = get_robot(args.robot)
    leg = spec.leg_names[0] if args.leg is None else args.leg
    check_choice("--leg", leg, spec.leg_names)
    check_positive("stroke_mm", args.stroke_mm, unit="mm")
    check_positive("step_height_mm", args.step_height_mm, unit="mm")
    paths = []
    for s in shapes:
        r = None if (s != "rounded" or args.corner_radius_mm is None) else args.corner_radius_mm / 1000.0
        paths.append(FootPath(s, args.stroke_mm / 1000.0, args.step_height_mm / 1000.0, corner_radius_m=r))
    targets = [ik_joint_targets(spec, p, leg, beta=args.beta) for p in paths]
    for p, fn in zip(paths, targets):          # the whole path must be reachable (WorkspaceError otherwise)
        fn(np.arange(400) / 400)
    init = None
    if args.resume is not None:
        init = load_ffnn(args.resume, n_hidden=config.hidden, input_kind=args.input, input_norm=args.input_norm,
                         output=config.output_layer, has_mode=len(shapes) > 1, robot=spec.name, leg=leg)

    # ---- train ------------------------------------------------------------------------------
    rng = np.random.default_rng(config.seed)
    modes = None if len(shapes) == 1 else [float(k + 1) for k in range(len(shapes))]
    ts = training_set(targets if modes else targets[0], args.input, n_points=config.points,
                      sampling=config.sampling, rng=rng, mode_values=modes)
    extra = {"shapes": shapes, "mode_values": modes, "stroke_m": paths[0].stroke_m,
             "step_height_m": paths[0].step_height_m, "beta": args.beta, "robot": spec.name, "leg": leg,
             "resumed_from": args.resume,
             "ctrnn_pacemaker": "BEER_1995_OSCILLATOR at 1 Hz" if args.input == "ctrnn" else None}
    unit = "epochs" if args.method == "batch" else ("it" if args.method == "online" else "steps")
    with tqdm(total=config.iterations, unit=unit, disable=args.no_progress, file=sys.stderr,
              unit_scale=args.method == "online", desc=f"train {args.method} K={config.hidden}") as bar:
        net = train(ts, config, input_kind=args.input, input_norm=args.input_norm, robot=spec.name, leg=leg,
                    progress=bar.update, extra_record=extra, init=init)
    with out as work:
        save_ffnn(net, work)
    written = out.path
    rec = net.training
    print(f"trained {args.method} K={config.hidden} on {', '.join(shapes)} ({args.input}, {spec.name} {leg}): "
          f"LMS {rec['lms_pct']:.3f} % after {rec['iterations_run']} {unit} in {rec['seconds']:.2f} s -> {written}")
    return 0
