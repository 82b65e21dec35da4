"""A finished run as a timeline for ``cpgait view --replay``: the arrays of its ``trace.csv`` (read
back through :func:`cpgait.pipeline.trace.arrays_from_columns`), its ``metrics.json`` and the
configuration the run recorded. No viser here.

Sources:

* a run folder of ``cpgait walk --out DIR`` (kinematic, MuJoCo or SSC-32: the same trace columns;
  an SSC-32 run shows the kinematic walker's planned pose beside the servos);
* a trial of a sweep or optimisation results store (``DIR/results.sqlite``, ``--trial ID``): the
  store keeps each trial's resolved configuration and metrics, not its trace, so the trial is
  walked again here from that configuration (:func:`cpgait.pipeline.walk.run_walk`, the same
  deterministic run) and its arrays are shown beside the stored metrics.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import CpgaitError
from ..pipeline.config import from_dict, read_config_file, resolve
from ..pipeline.metrics import add_margins
from ..pipeline.trace import arrays_from_columns
from ..robots import get_robot
from ..robots.spec import RobotSpec


@dataclass
class Replay:
    """A run to play: ``arrays`` by name (time first, docs/output.md), ``metrics`` (its
    metrics.json or the stored trial's), ``robot``, ``config`` (the resolved
    :class:`~cpgait.pipeline.config.WalkConfig`), ``source`` (where it came from, for the page)."""

    arrays: dict
    metrics: dict
    robot: RobotSpec
    config: object
    source: str

    @property
    def t(self) -> np.ndarray:
        """Times of the rows ``(T,)`` [s]."""
        return self.arrays["t"]

    def index_at(self, t_s: float) -> int:
        """The row shown at time ``t_s`` [s]: the last row at or before it (clamped to the run)."""
        return int(np.clip(np.searchsorted(self.t, float(t_s) + 1e-9, side="right") - 1, 0, len(self.t) - 1))

    @property
    def rows_per_s(self) -> float:
        """Rows per second of the trace (its control rate) [Hz]."""
        return float(self.config.control_hz)


def _with_margins(arrays: dict) -> dict:
    if "ssm_best_m" not in arrays:
        add_margins(arrays)
    return arrays


def load_folder(path) -> Replay:
    """The :class:`Replay` of a run folder (``trace.csv`` + ``metrics.json`` with its ``config``)."""
    from ..io import read_csv
    p = Path(path)
    trace, metrics_file = p / "trace.csv", p / "metrics.json"
    for f in (trace, metrics_file):
        if not f.is_file():
            raise CpgaitError(f"--replay {str(p)!r} has no {f.name}; give a cpgait walk --out folder or a results "
                              "store with --trial ID")
    try:
        metrics = json.loads(metrics_file.read_text(encoding="utf-8"))
    except ValueError as exc:
        raise CpgaitError(f"--replay {str(p)!r}: metrics.json is not JSON ({exc})") from None
    cfg = resolve(from_dict(read_config_file(metrics_file)))
    robot = get_robot(cfg.robot)
    try:
        cols = read_csv(trace)
    except ValueError as exc:
        raise CpgaitError(f"--replay {str(p)!r}: trace.csv cannot be read ({exc})") from None
    arrays = arrays_from_columns(cols, robot.leg_names)
    missing = [n for n in ("t", "q", "feet_world", "contact", "stance", "com_world", "body_pose") if n not in arrays]
    if missing:
        raise CpgaitError(f"--replay {str(p)!r}: trace.csv lacks the columns of {', '.join(missing)} "
                          "(docs/output.md)")
    return Replay(_with_margins(arrays), metrics, robot, cfg, str(p))


def load_trial(path, trial_id: str) -> Replay:
    """The :class:`Replay` of trial ``trial_id`` of the results store in ``path``, walked again from
    its stored configuration (module docstring)."""
    from ..experiments.store import Store
    from ..pipeline.walk import run_walk
    with Store.read(path) as store:
        rows = store.rows([trial_id])
        if not rows:
            known = [r["id"] for r in store.rows()][:5]
            raise CpgaitError(f"--trial {trial_id!r} is not in the results store {str(path)!r}; "
                              f"known: {', '.join(known) or 'none'}{', ...' if len(store) > 5 else ''}")
    row = rows[0]
    if row["status"] == "error":
        raise CpgaitError(f"--trial {trial_id!r} ended with an error in the sweep ({row['error']}); nothing to replay")
    cfg = resolve(from_dict(row["config"]))
    result = run_walk(cfg)
    metrics = {**result.metrics, "stored_metrics": row["metrics"]}
    return Replay(_with_margins(result.arrays), metrics, result.robot, cfg, f"{path} trial {trial_id}")


def load(path, trial_id: str | None = None) -> Replay:
    """A run folder, or with ``trial_id`` a trial of a results store (module docstring)."""
    from ..experiments.store import STORE_FILE
    p = Path(path)
    if not p.exists():
        raise CpgaitError(f"--replay {str(p)!r} does not exist")
    store = (p / STORE_FILE).is_file() or p.name == STORE_FILE
    if trial_id is not None:
        if not store:
            raise CpgaitError(f"--trial {trial_id!r} needs a results store (--replay DIR with {STORE_FILE})")
        return load_trial(p.parent if p.name == STORE_FILE else p, trial_id)
    if store:
        raise CpgaitError(f"--replay {str(p)!r} is a results store: pick a trial with --trial ID (cpgait results "
                          f"{str(p)} lists them)")
    return load_folder(p)
