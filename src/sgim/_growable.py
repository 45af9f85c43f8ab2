"""An append-only numpy array with amortised O(1) appends (capacity doubles), instead of ``np.append``."""

from __future__ import annotations

import numpy as np


class Growable:
    """Rows of a fixed trailing shape, appended one at a time or in blocks; ``view()`` is the filled part."""

    __slots__ = ("_data", "n")

    def __init__(self, row_shape: tuple[int, ...] = (), dtype=float, capacity: int = 64):
        self._data = np.empty((capacity, *row_shape), dtype=dtype)
        self.n = 0

    def _reserve(self, extra: int) -> None:
        need = self.n + extra
        if need > len(self._data):
            grown = np.empty((max(need, 2 * len(self._data)), *self._data.shape[1:]), dtype=self._data.dtype)
            grown[: self.n] = self._data[: self.n]
            self._data = grown

    def append(self, row) -> int:
        """Append one row; return its index."""
        n = self.n
        if n == len(self._data):
            self._reserve(1)
        self._data[n] = row
        self.n = n + 1
        return n

    def extend(self, rows) -> None:
        """Append several rows."""
        rows = np.asarray(rows, dtype=self._data.dtype)
        self._reserve(len(rows))
        self._data[self.n: self.n + len(rows)] = rows
        self.n += len(rows)

    def view(self) -> np.ndarray:
        """The filled rows (a view: do not keep it across appends)."""
        return self._data[: self.n]

    def __len__(self) -> int:
        return self.n

    def __getitem__(self, index):
        return self._data[: self.n][index]

    def __setitem__(self, index, value) -> None:
        self._data[: self.n][index] = value

    @property
    def nbytes(self) -> int:
        """Bytes allocated (capacity included)."""
        return self._data.nbytes
