"""``cpgait synthesize-ctrnn``: a genetic algorithm finds a 2-neuron CTRNN pacemaker (section 3.1).

    cpgait synthesize-ctrnn --frequency 1.0 --seed 0 --out osc.json
    cpgait walk --temporal ctrnn --ctrnn osc.json ...

Writes ``{"tau": [..], "weights": [[..], [..]], "bias": [..], "input": [..], "frequency_hz": f,
"synthesis": {...}}`` with ``weights[i][j]`` from neuron j into neuron i and the CTRNN equation of
the errata of docs/conventions.md (``tau_i dy_i/dt = -y_i + sum_j w_ij sigma(y_j + theta_j) + I_i``);
``frequency_hz`` is the winner's re-measured frequency. The fitness is documented in
:mod:`cpgait.temporal.ga`. A frequency the GA cannot reach within its bounds (within
``--max-error-pct``, default 5 %) is an error naming the best network found; nothing is written.
"""

from __future__ import annotations

import json
import sys

from ..errors import CpgaitError, check_positive, check_seed
from .common import output_file

NAME = "synthesize-ctrnn"
HELP = "find 2-neuron CTRNN pacemaker parameters for a target frequency with a genetic algorithm; writes FILE.json"


def add_arguments(parser) -> None:
    parser.add_argument("--frequency", type=float, required=True, metavar="HZ", help="target frequency [Hz]")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument("--population", type=int, default=200, help="population size (default 200)")
    parser.add_argument("--generations", type=int, default=80, help="maximum generations (default 80)")
    parser.add_argument("--tau-range", default="0.02,2.0", metavar="LO,HI",
                        help="bounds of the time constants [s] (default 0.02,2.0)")
    parser.add_argument("--weight-range", default="-16,16", metavar="LO,HI", help="bounds of the weights (default -16,16)")
    parser.add_argument("--bias-range", default="-16,16", metavar="LO,HI", help="bounds of the biases (default -16,16)")
    parser.add_argument("--min-amplitude", type=float, default=0.3,
                        help="smallest usable peak-to-peak of both neuron outputs, in (0, 1) (default 0.3)")
    parser.add_argument("--max-error-pct", type=float, default=5.0,
                        help="accepted frequency error of the result [%%] (default 5)")
    parser.add_argument("--out", required=True, metavar="FILE.json", help="parameter file to write")
    parser.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args) -> int:
    from tqdm import tqdm

    from ..temporal.ga import GABounds, GAConfig, synthesize_ctrnn
    from .common import parse_float_pair

    check_positive("frequency", args.frequency, unit="Hz")
    check_seed("seed", args.seed)
    out = output_file(args.out, args.force, ".json")
    bounds = GABounds(parse_float_pair("--tau-range", args.tau_range),
                      parse_float_pair("--weight-range", args.weight_range),
                      parse_float_pair("--bias-range", args.bias_range))
    config = GAConfig(population=args.population, generations=args.generations, seed=args.seed,
                      min_amplitude=args.min_amplitude, max_error=args.max_error_pct / 100.0)
    with tqdm(total=config.generations, unit="gen", disable=args.no_progress, file=sys.stderr,
              desc=f"GA {args.frequency:g} Hz") as bar:
        res = synthesize_ctrnn(args.frequency, config, bounds,
                               progress=lambda g, best: (bar.update(1), bar.set_postfix(best=f"{best:.4f}")))
    with out as work:
        work.write_text(json.dumps(res.to_json(), indent=2) + "\n")
    print(f"CTRNN oscillator at {res.frequency_hz:.4f} Hz (target {args.frequency:g} Hz, error "
          f"{100 * res.error:.2f} %, amplitude {res.amplitude:.2f}) after {res.generations} generations "
          f"in {res.seconds:.1f} s -> {out.path}")
    return 0
