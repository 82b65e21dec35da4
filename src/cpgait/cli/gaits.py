"""``cpgait gaits``: list the registered gaits."""

from __future__ import annotations

from ..gaits import gait_names, get_gait

NAME = "gaits"
HELP = "list the registered gaits with their beta ranges and a one-line description"


def add_arguments(parser) -> None:
    parser.add_argument("--offsets", action="store_true", help="also print each gait's per-leg phase offsets")


def run(args) -> int:
    from ..gaits import gait_table
    for name in gait_names():
        g = get_gait(name)
        legs = "any even" if g.legs is None else "/".join(str(n) for n in g.legs)
        lo, hi = g.beta_range
        print(f"{name:<18} legs {legs:<8} beta [{lo:.2f}, {hi:.2f}] (default {g.default_beta:.2f})  {g.description}")
        if args.offsets:
            n = 4 if g.legs is None else g.legs[0]
            table = gait_table(name, None, n)
            print(" " * 20 + "  ".join(f"{k} {v:.3f}" for k, v in table.items()))
    return 0
