"""A run's trace: preallocated per-step arrays, truncated to what ran if the run stops early."""

from __future__ import annotations

import numpy as np


class TraceRecorder:
    """Collects named per-step arrays; ``record(k, name=value, ...)`` fills row ``k``.

    Arrays are allocated on first use with the value's shape, ``(n_steps, *value.shape)``.
    """

    def __init__(self, n_steps: int):
        self.n_steps = n_steps
        self.n_done = 0
        self._data: dict[str, np.ndarray] = {}

    def record(self, k: int, **values) -> None:
        for name, v in values.items():
            arr = self._data.get(name)
            if arr is None:
                v = np.asarray(v)
                dtype = bool if v.dtype == bool else float
                arr = self._data[name] = np.full((self.n_steps,) + v.shape, np.nan if dtype is float else False,
                                                 dtype=dtype)
            arr[k] = v
        self.n_done = max(self.n_done, k + 1)

    def arrays(self) -> dict[str, np.ndarray]:
        """The recorded arrays, cut to the rows that were filled."""
        return {k: v[: self.n_done] for k, v in self._data.items()}
