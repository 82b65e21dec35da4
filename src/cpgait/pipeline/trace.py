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
        data = self._data
        for name, v in values.items():
            arr = data.get(name)
            if arr is None:
                arr = self._allocate(name, v)
            arr[k] = v
        if k >= self.n_done:
            self.n_done = k + 1

    def column(self, name: str) -> np.ndarray:
        """The preallocated ``(n_steps, ...)`` array of ``name`` (allocated by its first row), for
        compiled writers that fill rows themselves and then call :meth:`mark_done`."""
        return self._data[name]

    def mark_done(self, n_rows: int) -> None:
        """Rows ``0 .. n_rows-1`` are filled."""
        self.n_done = max(self.n_done, n_rows)

    def _allocate(self, name: str, v) -> np.ndarray:
        v = np.asarray(v)
        if v.dtype == bool:
            arr = np.zeros((self.n_steps,) + v.shape, dtype=bool)
        else:
            arr = np.full((self.n_steps,) + v.shape, np.nan)
        self._data[name] = arr
        return arr

    def arrays(self) -> dict[str, np.ndarray]:
        """The recorded arrays, cut to the rows that were filled."""
        return {k: v[: self.n_done] for k, v in self._data.items()}
