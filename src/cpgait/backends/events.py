"""Events a backend raises to end a run early (no heavy imports, so the walk loop can catch them)."""

from __future__ import annotations


class BackendStop(Exception):
    """The backend ended the run: ``reason`` (``"fell"``, ``"diverged"``), ``t_s`` the run time [s]
    when it happened, ``detail`` a one-line explanation. The trace recorded before the event is valid
    (after a divergence MuJoCo has reset its state, so the backend's ``sense`` no longer shows the robot)."""

    def __init__(self, reason: str, t_s: float, detail: str):
        super().__init__(f"{reason} at t = {t_s:.3f} s: {detail}")
        self.reason = reason
        self.t_s = float(t_s)
        self.detail = detail

    def as_dict(self) -> dict:
        """``{"reason", "t_s", "detail"}`` for ``metrics.json``."""
        return {"reason": self.reason, "t_s": self.t_s, "detail": self.detail}
