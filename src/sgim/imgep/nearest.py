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
# OpenBLAS runs a matrix product of at most 4 · 65536 multiply-adds on one thread (GEMM_MULTITHREAD_THRESHOLD);
# a larger one wakes threads that, on a busy machine, spin for more CPU than they save (measured: a block of 64
# goals over 20 000 points costs 11-13 ms of CPU in one product, 4 ms in products of 90 points)
ONE_THREAD_PRODUCT = 4 * 65536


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

    def _approximate(self, parts: np.ndarray) -> np.ndarray:
        """float32 |s|² − 2 g·s of every stored point for each goal part (the varying dimensions): (goals, n)."""
        scan32 = self._scan32.view()
        if len(parts) == 1:
            # einsum, not BLAS: a threaded matrix-vector product spins its threads on a busy machine (10-50x the CPU)
            products = np.einsum("ij,j->i", scan32, parts[0].astype(np.float32))[None, :]
        else:
            goals32 = parts.astype(np.float32)
            products = np.empty((len(parts), len(scan32)), dtype=np.float32)
            rows = max(1, ONE_THREAD_PRODUCT // max(1, goals32.size))
            for start in range(0, len(scan32), rows):
                np.matmul(goals32, scan32[start: start + rows].T, out=products[:, start: start + rows])
        return self._norms.view()[None, :] - np.float32(2.0) * products

    def candidates(self, goals: np.ndarray) -> list[np.ndarray]:
        """For each goal (rows of an (m, dim) array), the rows that may be its nearest: within float32's rounding of
        the smallest approximate squared distance. The exact nearest is among them (``nearest_among``)."""
        parts = goals[:, self._columns]
        approx = self._approximate(parts)
        margins = RELATIVE_ROUNDING * (self._largest + np.einsum("ij,ij->i", parts, parts) + 1.0)
        lows = approx.min(axis=1)
        return [np.flatnonzero(row <= low + margin) for row, low, margin in zip(approx, lows.tolist(),
                                                                                 margins.tolist(), strict=True)]

    def nearest_among(self, goal: np.ndarray, rows: np.ndarray) -> tuple[float, int]:
        """(Euclidean distance, row) of the nearest of ``rows`` (increasing) to ``goal``, the earliest of exact ties."""
        part = goal[self._columns]
        exact = np.square(self._scan.view()[rows] - part).sum(axis=1)
        best = int(np.argmin(exact))                            # argmin: the first of equal values
        rest = goal[~self.varying] - self.constant[~self.varying]
        return float(np.sqrt(float(exact[best]) + rest @ rest)), int(rows[best])

    def nearest(self, goal: np.ndarray) -> tuple[float, int]:
        """(Euclidean distance, row) of the stored point nearest ``goal``; the earliest of exact ties."""
        return self.nearest_among(goal, self.candidates(goal[None, :])[0])


class Search:
    """The nearest stored point of one goal, kept exact as points arrive: after the first scan, only the points
    stored since are compared (with the first scan's candidates), unless a dimension started varying."""

    def __init__(self, index: NearestIndex, goal: np.ndarray):
        self.index, self.goal = index, goal
        self.rows = np.zeros(0, dtype=np.int64)
        self.seen = 0
        self.varying = index.varying.copy()

    def nearest(self) -> tuple[float, int] | None:
        """(Euclidean distance, row) of the nearest stored point now (None while the index is empty)."""
        index = self.index
        if not len(index):
            return None
        if not self.seen or not np.array_equal(index.varying, self.varying):
            self.rows, self.varying = index.candidates(self.goal[None, :])[0], index.varying.copy()
        else:
            self.rows = np.concatenate([self.rows, np.arange(self.seen, len(index))])
        self.seen = len(index)
        return index.nearest_among(self.goal, self.rows)
