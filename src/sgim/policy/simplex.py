"""An ask/tell Nelder–Mead simplex: one ``ask`` is one real movement.

scipy's ``minimize(method="Nelder-Mead")`` drives the objective itself, so its evaluations cannot be
interleaved with the global random movements of SPEC §3 nor stopped at the episode's budget. Here each
``ask``/``tell`` pair is one evaluation, i.e. one real movement, and the initial simplex is given with its
values (``policy.level.LocalSearch`` builds it from the episode's own movements, in a random
low-dimensional subspace so that Nelder–Mead steps within a 10-movement episode).
Coefficients are those of Lagarias et al. (1998), the paper's reference: reflection 1, expansion 2,
contraction 1/2, shrink 1/2. Candidates are projected onto the policy box before they are executed.
"""

from __future__ import annotations

import numpy as np

RHO, CHI, GAMMA, SIGMA = 1.0, 2.0, 0.5, 0.5


class NelderMead:
    """Minimise f over a box, one evaluation at a time, from n + 1 vertices with known values."""

    def __init__(self, vertices: np.ndarray, values: np.ndarray, low: np.ndarray, high: np.ndarray):
        self.x = np.array(vertices, dtype=float)
        self.f = np.array(values, dtype=float)
        if self.x.ndim != 2 or self.x.shape[0] != self.x.shape[1] + 1 or self.f.shape != (len(self.x),):
            raise ValueError(f"a simplex in R^n needs n + 1 vertices with one value each, got {self.x.shape} "
                             f"and {self.f.shape}")
        self.low, self.high = low, high
        self._stage = "reflect"
        self._point = self._reflected = self._centroid = None
        self._f_reflected = 0.0
        self._shrink: list[int] = []

    def _order(self) -> None:
        order = np.argsort(self.f, kind="stable")
        self.x, self.f = self.x[order], self.f[order]

    def _clip(self, x: np.ndarray) -> np.ndarray:
        return np.clip(x, self.low, self.high)

    def ask(self) -> np.ndarray:
        """The next point to evaluate."""
        if self._stage == "reflect":
            self._order()
            self._centroid = self.x[:-1].mean(axis=0)
            self._point = self._clip(self._centroid + RHO * (self._centroid - self.x[-1]))
        elif self._stage == "shrink":
            i = self._shrink[0]
            self._point = self._clip(self.x[0] + SIGMA * (self.x[i] - self.x[0]))
        return self._point

    def tell(self, x: np.ndarray, fx: float) -> None:
        """The value of the point last asked."""
        stage, c = self._stage, self._centroid
        if stage == "reflect":
            if fx < self.f[0]:
                self._reflected, self._f_reflected = x, fx
                self._stage, self._point = "expand", self._clip(c + CHI * (x - c))
            elif fx < self.f[-2]:
                self._replace_worst(x, fx)
            elif fx < self.f[-1]:
                self._reflected, self._f_reflected = x, fx
                self._stage, self._point = "outside", self._clip(c + GAMMA * (x - c))
            else:
                self._stage, self._point = "inside", self._clip(c + GAMMA * (self.x[-1] - c))
        elif stage == "expand":
            if fx < self._f_reflected:
                self._replace_worst(x, fx)
            else:
                self._replace_worst(self._reflected, self._f_reflected)
        elif stage == "outside":
            if fx <= self._f_reflected:
                self._replace_worst(x, fx)
            else:
                self._start_shrink()
        elif stage == "inside":
            if fx < self.f[-1]:
                self._replace_worst(x, fx)
            else:
                self._start_shrink()
        else:
            i = self._shrink.pop(0)
            self.x[i], self.f[i] = x, fx
            if not self._shrink:
                self._stage = "reflect"

    def _replace_worst(self, x: np.ndarray, fx: float) -> None:
        self.x[-1], self.f[-1] = x, fx
        self._stage = "reflect"

    def _start_shrink(self) -> None:
        self._stage = "shrink"
        self._shrink = list(range(1, len(self.x)))
