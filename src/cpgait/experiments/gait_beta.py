"""A robot's own default beta of its trot, measured in MuJoCo at import (``cpgait robots --import``).

A trot at beta 0.5 changes its diagonal pairs at once: the body stands on one support line at a
time. A larger beta keeps both diagonals down together for ``beta - 0.5`` of the cycle twice a
cycle, shorter single-diagonal phases with a four-foot support between them, and the stance load
of each foot spread over a longer support. Which beta a robot trots at as planned follows from its
actuators and its masses, not from its size alone (docs/gaits.md: ANYmal B's joints sit at their
torque limit at beta 0.5 and it drags its feet; at 0.6 it trots within every target), so it is
measured on the robot's own model:

The candidates run from the gait's default in steps of :data:`BETA_STEP` up to :data:`BETA_MAX`
(within the gait's range). Each walks :data:`WALK_S` s at the robot's defaults otherwise (the
load feedback and the foot placement on, :func:`cpgait.pipeline.config.resolve`), on flat
and on uneven ground (the default 10 mm roughness), once with each of :data:`SEEDS` (the start
perturbations of the gait atlas, :data:`cpgait.experiments.gait_atlas.PERTURBATION`). A walk's
**score** is its worst ratio of measured to allowed over issue 25's trot targets
(:data:`cpgait.experiments.gait_atlas.TARGETS`: swing contact, roll and pitch extremes, the speed's
error; infinite for a fall); a candidate's score is its worst walk's. The robot's beta is the first
candidate that scores at most :data:`SCORE_MAX` (every walk meets every target with a margin for
the seeds and ground the search did not walk: the shortest support at which the robot trots as
planned), else the candidate with the least score, recorded as missing the targets when that is
over 1.

Only the trot is searched (:data:`SEARCHED_GAITS`): the pace, bound and gallops fall or drag on
every robot of the corpus at any beta (docs/gaits.md), so a search would choose nothing.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

#: The gaits whose default beta an import measures.
SEARCHED_GAITS = ("trot",)
#: Candidate spacing and the largest candidate (a trot's range reaches 0.8: beyond 0.7 it is a slow
#: walk on diagonal pairs, and the speed per stroke has fallen by 30 %).
BETA_STEP, BETA_MAX = 0.05, 0.7
#: Each candidate's walks: duration [s] (issue 25's), terrains, seeds.
WALK_S = 30.0
TERRAINS = ("flat", "uneven")
SEEDS = (0, 1)
#: The largest score a candidate is taken at: its worst walk within 90 % of every target (Go2 at beta
#: 0.5 scored 0.96 on seeds 0 and 1 and missed the roll on three others: docs/gaits.md).
SCORE_MAX = 0.9


@dataclass(frozen=True)
class BetaSearch:
    """The search of one gait on one robot: the chosen ``beta``, whether it ``met`` every target
    (score at most 1),
    per candidate tried ``rows``: ``{"beta", "score", "fell", "walks", "speed_ratio", "swing_contact",
    "roll_deg", "pitch_deg"}`` (the worst over its walks; speed ratio the one farthest from 1), and
    the ``warnings`` its walks gave (each once)."""

    gait: str
    beta: float
    met: bool
    rows: list = field(default_factory=list)
    warnings: tuple = ()


def walk_score(m: dict) -> float:
    """The worst ratio of measured to allowed of one walk's metrics ``m`` over the trot targets
    (module docstring); ``inf`` for a fall."""
    from .gait_atlas import TARGETS
    if m["fell"] or not m.get("expected_speed_mps"):
        return math.inf
    speed = m["speed_mps"] / m["expected_speed_mps"]
    return max(m["swing_contact_fraction"] / TARGETS["swing_contact_max"],
               max(m["roll_abs_max_deg"], m["pitch_abs_max_deg"]) / TARGETS["attitude_max_deg"],
               abs(speed - 1.0) / TARGETS["speed_error_max"])


def candidates(gait: str) -> list[float]:
    """The betas tried for ``gait``: its default, then every :data:`BETA_STEP` up to
    :data:`BETA_MAX` or the top of its range."""
    from ..gaits import get_gait
    g = get_gait(gait)
    top = min(BETA_MAX, g.beta_range[1])
    n = int(math.floor((top - g.default_beta) / BETA_STEP + 1e-9))
    return [round(g.default_beta + k * BETA_STEP, 4) for k in range(n + 1)]


def search_beta(robot_file: str, gait: str = "trot", progress: bool = True) -> BetaSearch:
    """Measure the default beta of ``gait`` on the robot file ``robot_file`` (module docstring)."""
    from ..pipeline.config import WalkConfig
    from ..pipeline.walk import run_walk
    from .gait_atlas import PERTURBATION
    from tqdm import tqdm

    betas = candidates(gait)
    rows = []
    with (tqdm(total=len(betas) * len(TERRAINS) * len(SEEDS), unit="walk", desc=f"{gait} beta", disable=not progress,
               leave=False) as bar, warnings.catch_warnings(record=True) as said):
        warnings.simplefilter("always")
        for beta in betas:
            ms = []
            for terrain in TERRAINS:
                for seed in SEEDS:
                    cfg = WalkConfig(robot=str(robot_file), backend="mujoco", gait=gait, beta=beta, terrain=terrain,
                                     seed=seed, duration_s=WALK_S, **PERTURBATION)
                    ms.append(run_walk(cfg).metrics)
                    bar.update(1)
            rows.append(_row(beta, ms))
            if rows[-1]["score"] <= SCORE_MAX:
                break
    notes = tuple(dict.fromkeys(str(w.message) for w in said))
    taken = [r for r in rows if r["score"] <= SCORE_MAX]   # the last one tried, if any
    chosen = taken[0] if taken else min(rows, key=lambda r: r["score"])   # ties: the first, the shorter support
    return BetaSearch(gait, chosen["beta"], chosen["score"] <= 1.0, rows, notes)


def _row(beta: float, ms: list[dict]) -> dict:
    """A candidate's worst figures over its walks' metrics ``ms``."""
    ratios = [m["speed_mps"] / m["expected_speed_mps"] for m in ms if m.get("expected_speed_mps")]
    return {"beta": beta, "score": max(walk_score(m) for m in ms), "fell": sum(bool(m["fell"]) for m in ms),
            "walks": len(ms), "speed_ratio": max(ratios, key=lambda r: abs(r - 1.0)) if ratios else math.nan,
            "swing_contact": max(m["swing_contact_fraction"] for m in ms),
            "roll_deg": max(m["roll_abs_max_deg"] for m in ms), "pitch_deg": max(m["pitch_abs_max_deg"] for m in ms)}


def report_lines(search: BetaSearch) -> list[str]:
    """The import report's section of ``search``."""
    lines = [f"## Default beta of the {search.gait}", "",
             f"each candidate {len(TERRAINS) * len(SEEDS)} walks of {WALK_S:g} s (flat and 10 mm uneven ground, seeds "
             f"{', '.join(str(s) for s in SEEDS)}), the worst of them; score: the worst ratio of measured to allowed over "
             f"issue 25's trot targets; the first candidate scoring at most {SCORE_MAX:g} is taken "
             f"(cpgait.experiments.gait_beta)", "",
             "| beta | fell | speed / plan | swing contact | roll max [deg] | pitch max [deg] | score |",
             "|---|---|---|---|---|---|---|"]
    lines += [f"| {r['beta']:g} | {r['fell']} of {r['walks']} | {r['speed_ratio']:.2f} | {100 * r['swing_contact']:.1f} % "
              f"| {r['roll_deg']:.1f} | {r['pitch_deg']:.1f} | {r['score']:.2f} |" for r in search.rows]
    verdict = ("meets every target" if search.met else
               "no candidate met every target: the closest (see docs/gaits.md before trusting this gait on this robot)")
    lines += ["", f"{search.gait} beta {search.beta:g}: {verdict} (the robot file's [gait_beta])", ""]
    lines += [f"- the walks warned: {w}" for w in search.warnings] + ([""] if search.warnings else [])
    return lines
