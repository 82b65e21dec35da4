"""``cpgait cpg``: run the temporal subsystem alone and write its oscillator outputs and gait diagram."""

from __future__ import annotations

import numpy as np

from ..errors import CpgaitError, check_positive, check_range, check_seed, check_size
from ..gaits import gait_names
from ..legs import check_leg_count, leg_names
from ..pipeline.config import FIELD_BY_NAME, MAX_TRACE_BYTES, check_run_size
from ..temporal.schedule import gait_schedule
from ..temporal.sources import SOURCE_KINDS, make_source
from .common import output_folder, write_files

NAME = "cpg"
HELP = ("run the temporal subsystem (ACPO / UV / ramp / CTRNN) and write oscillators.csv (x, y, phase, cphase, "
        "stance, beta per leg) and phases.png")


def add_arguments(p) -> None:
    p.add_argument("--gait", default="wave", help=f"gait name ({', '.join(gait_names())}); default wave")
    p.add_argument("--beta", type=float, default=None, help="support factor in (0, 1); default: the gait's (wave 0.75)")
    p.add_argument("--frequency", type=float, default=1.0, help="stepping frequency [Hz], default 1")
    p.add_argument("--legs", type=int, default=4, help="number of legs, even and >= 4; default 4")
    p.add_argument("--duration", type=float, default=10.0, help="duration [s], default 10")
    p.add_argument("--dt", type=float, default=0.01, help="control period [s], default 0.01")
    p.add_argument("--temporal", default="acpo", choices=SOURCE_KINDS, help="temporal source, default acpo")
    p.add_argument("--topology", default="all", choices=("all", "ladder"),
                   help="ACPO coupling: all-to-all (Eq. 1.5) or ladder (Fig. 12); default all")
    p.add_argument("--coupling", type=float, default=4.0, help="ACPO total coupling per node [1/s], default 4")
    p.add_argument("--normalise", action="store_true", help="normalise the ACPO vectors' magnitude (section 4.2)")
    p.add_argument("--switch-to", default=None, metavar="GAIT", help="gait to switch to at --switch-at")
    p.add_argument("--switch-at", type=float, default=None, metavar="S", help="time of the gait switch [s]")
    p.add_argument("--switch-beta", type=float, default=None,
                   help="beta after the switch (default: unchanged if valid); each leg takes it at its next touch-down")
    p.add_argument("--transition", type=float, default=0.0, metavar="S",
                   help="soft transition time over which the target phases are blended [s], default 0")
    p.add_argument("--init", default="random", choices=("random", "locked"),
                   help="initial oscillator states: random (seeded) or already locked; default random")
    p.add_argument("--seed", type=int, default=0, help="seed of the random initial states, default 0")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--force", action="store_true", help="overwrite a non-empty output folder")


def run(args) -> int:
    from ..io import write_csv
    from ..pipeline.trace import columns_per_leg
    from ..plots import plot_phases
    from ..temporal.run import run_cpg

    from ..temporal.run import BYTES_PER_LEG_STEP

    n = check_leg_count(args.legs, "--legs")
    FIELD_BY_NAME["frequency_hz"].coerce(args.frequency, "--frequency")   # the walk's range, the walk's rules
    check_positive("--duration", args.duration, unit="s")
    check_positive("--dt", args.dt, unit="s")
    n_steps = check_run_size(args.duration, 1.0 / args.dt, args.frequency, names=("--duration", "1/--dt", "--frequency"))
    check_size(f"{n_steps + 1} steps of {n} legs", (n_steps + 1) * n * BYTES_PER_LEG_STEP, MAX_TRACE_BYTES,
               "--duration, --legs or raise --dt")
    check_seed("--seed", args.seed)
    check_range("--transition", args.transition, lo=0.0)
    check_positive("--coupling", args.coupling)
    if args.switch_at is not None:
        check_range("--switch-at", args.switch_at, 0.0, args.duration)
    schedule, beta = gait_schedule(args.gait, args.beta, n, switch_to=args.switch_to, switch_at_s=args.switch_at,
                                   switch_beta=args.switch_beta, transition_s=args.transition)
    source = make_source(args.temporal, args.frequency, topology=args.topology, coupling=args.coupling,
                         normalised=args.normalise)
    if schedule.changes and not source.coupled:
        raise CpgaitError(f"a gait change needs coupled oscillators (--temporal acpo); {args.temporal!r} is free-running")
    out = output_folder(args.out, args.force)

    rng = np.random.default_rng(args.seed) if args.init == "random" else None
    trace = run_cpg(source, schedule, beta, args.duration, args.dt, rng)
    names = leg_names(n)
    cols = {"t": trace.t}
    comps = ("x", "y")[: trace.signal.shape[-1]]
    for j, c in enumerate(comps):
        cols.update(columns_per_leg(c, names, trace.signal[..., j]))
    cols.update(columns_per_leg("phase", names, trace.phase))
    cols.update(columns_per_leg("cphase", names, trace.cphase))
    cols.update(columns_per_leg("stance", names, trace.stance))
    cols.update(columns_per_leg("beta", names, trace.beta))

    title = f"{args.temporal} {args.gait} beta={beta:g} f={args.frequency:g} Hz, {n} legs"
    if schedule.changes:
        title += f"; switch to {args.switch_to} at {args.switch_at:g} s"
    with out as work:
        write_files(work, {"oscillators.csv": lambda p: write_csv(p, cols),
                           "phases.png": lambda p: plot_phases(p, trace.t, trace.signal, trace.phase, trace.stance,
                                                               names, title)})
    print(f"wrote {out.path / 'oscillators.csv'} and {out.path / 'phases.png'}")
    return 0
