"""The exact nearest stored outcome of one goal, by a scan of the dimensions that vary (IMGEP's databases).

An IMGEP goal is drawn uniformly in its module's box, mostly far from the outcomes reached, and a k-d tree
searched from far away visits most of its leaves: on ArmToolsToys' 10- to 15-dimensional modules a scan
(one matrix-vector product over the stored points) is 2–4 times faster than ``sgim.policy.memory``'s trees,
and in the 155-dimensional flat space, where most dimensions never change (objects that never move), the
scan reads only the dimensions that do. Squared distances come from ``|s|² − 2 g·s``; every point within
rounding of the smallest is checked exactly, so the answer is the exact nearest (ties: the earliest stored).
"""

from __future__ import annotations

import numpy as np

from .._growable import Growable

# twice a bound on float32's error of |s|² − 2 g·s, relative to |s|² + |g|² + 1 (a dot product of d terms errs by
# at most d·2⁻²⁴·|s|·|g|; 1e-5 covers d up to about 80 varying dimensions)
RELATIVE_ROUNDING = 1e-5


class NearestIndex:
    """Points of one space with their movement ids, appended one at a time; ``nearest`` of one goal, exact.

    Dimensions equal in every point so far are kept once (``constant``); the scan matrix holds the others.
    """

    def __init__(self, dim: int):
        self.dim = dim
        self.ids = Growable(dtype=np.int64)
        self.constant: np.ndarray | None = None                # the first point: every dimension not yet varying
        self.varying = np.zeros(dim, dtype=bool)
        self._columns = np.zeros(0, dtype=np.int64)
        self._scan = Growable((0,))                            # the varying dimensions of every point
        self._scan32 = Growable((0,), dtype=np.float32)        # the same in float32, for the approximate pass
        self._norms = Growable(dtype=np.float32)               # their squared norms
        self._largest = 0.0

    def __len__(self) -> int:
        return self.ids.n

    def add(self, point: np.ndarray, movement: int) -> None:
        """Store one point (a copy) produced by ``movement``."""
        if self.constant is None:
            self.constant = np.array(point, dtype=float)
        else:
            new = (point != self.constant) & ~self.varying
            if new.any():
                self._widen(new)
        part = point[self._columns]
        norm = float(part @ part)
        self._scan.append(part)
        self._scan32.append(part)
        self._norms.append(norm)
        self._largest = max(self._largest, norm)
        self.ids.append(movement)

    def _widen(self, new: np.ndarray) -> None:
        """Dimensions that vary from now on: their past values are the constant ones."""
        self.varying |= new
        columns = np.flatnonzero(self.varying)
        old = self._scan.view()
        capacity = max(64, 2 * len(old))
        widened = np.broadcast_to(self.constant[columns], (len(old), len(columns))).copy()
        widened[:, np.isin(columns, self._columns)] = old
        self._scan, self._scan32 = Growable((len(columns),), capacity=capacity), \
            Growable((len(columns),), dtype=np.float32, capacity=capacity)
        self._scan.extend(widened)
        self._scan32.extend(widened)
        self._columns = columns
        self._norms = Growable(dtype=np.float32, capacity=capacity)
        self._norms.extend(np.einsum("ij,ij->i", widened, widened))

    def point(self, row: int) -> np.ndarray:
        """The stored point of a row (a new array)."""
        out = self.constant.copy()
        out[self._columns] = self._scan.view()[row]
        return out

    def points(self) -> np.ndarray:
        """Every stored point, (n, dim)."""
        out = np.broadcast_to(self.constant if self.constant is not None else np.zeros(self.dim),
                              (len(self), self.dim)).copy()
        out[:, self._columns] = self._scan.view()
        return out

    def nearest(self, goal: np.ndarray) -> tuple[float, int]:
        """(Euclidean distance, row) of the stored point nearest ``goal``; the earliest of exact ties."""
        part = goal[self._columns]
        scan = self._scan.view()
        # einsum, not BLAS: a threaded matrix-vector product spins its threads on a busy machine (10-50x the CPU)
        approx = self._norms.view() - np.float32(2.0) * np.einsum("ij,j->i", self._scan32.view(),
                                                                  part.astype(np.float32))
        low = float(approx.min())
        margin = RELATIVE_ROUNDING * (self._largest + float(part @ part) + 1.0)
        candidates = np.flatnonzero(approx <= low + margin)
        if len(candidates) == 1:
            row = int(candidates[0])
            squared = float(np.square(scan[row] - part).sum())
        else:
            exact = np.square(scan[candidates] - part).sum(axis=1)
            best = int(np.argmin(exact))                        # argmin: the first of equal values
            row, squared = int(candidates[best]), float(exact[best])
        rest = goal[~self.varying] - self.constant[~self.varying]
        return float(np.sqrt(squared + rest @ rest)), row
