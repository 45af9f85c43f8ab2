"""The learner's memory: every executed movement θ with every outcome it produced, and a k-NN index per type.

Queries stay cheap as memory grows: each outcome type keeps its points in an append-only array indexed
by a logarithmic set of static ``scipy.spatial.cKDTree``s (the Bentley–Saxe method). New points wait in a
small buffer searched by brute force; when the buffer fills it becomes a tree, and trees of equal size
merge, so there are O(log n) trees, each point is rebuilt O(log n) times, and a query costs O(log² n).
The trees are built when a query needs them, exactly as one ``add`` at a time would have built them, so an
outcome type that is never searched (the flat space of flat goal babbling) builds none.
Periodic dimensions use cKDTree's toroidal ``boxsize``; a custom metric falls back to brute force.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .._growable import Growable
from ..spaces import OutcomeSpace

if TYPE_CHECKING:
    from scipy.spatial import cKDTree

BUFFER = 256  # points searched by brute force before they are put in a tree


class OutcomeIndex:
    """Points of one outcome space (with the id of the movement that produced each), searchable by J."""

    def __init__(self, space: OutcomeSpace):
        self.space = space
        self.points = Growable((space.dim,))
        self.ids = Growable(dtype=np.int64)
        self._trees: list[tuple[int, int, cKDTree]] = []   # (start, stop, tree over points[start:stop])
        self._flushed = 0
        self._tree_ok = space.custom_distance is None
        self._boxsize = np.where(space.periodic, space.period, 0.0) if space.periodic.any() else None
        self._period = np.where(self._boxsize > 0, self._boxsize, 1.0) if self._boxsize is not None else None
        self._scale = 1.0 / space.diagonal

    def __len__(self) -> int:
        return self.points.n

    def _coords(self, x: np.ndarray) -> np.ndarray:
        """Periodic dimensions mapped into [0, period), as cKDTree's ``boxsize`` requires."""
        if self._boxsize is None:
            return x
        period = self._period
        wrapped = np.mod(x - self.space.low, period)
        wrapped = np.where(wrapped >= period, 0.0, wrapped)    # x a hair below low: mod rounds up to the period
        return np.where(self.space.periodic, wrapped, x)

    def add(self, point: np.ndarray, movement: int) -> None:
        """Store one point (the trees catch up at the next query)."""
        self.points.append(point)
        self.ids.append(movement)

    def extend(self, points: np.ndarray, movements: list[int]) -> None:
        """``add`` of several points in order."""
        self.points.extend(points)
        self.ids.extend(movements)

    def trees(self) -> list[tuple[int, int, cKDTree]]:
        """The trees, brought up to date: (start, stop, tree over points[start:stop])."""
        if self._tree_ok:
            while self.points.n - self._flushed >= BUFFER:          # each full buffer, as ``add`` met it
                self._flush(self._flushed + BUFFER)
        return self._trees

    def _flush(self, stop: int) -> None:
        """Turn points[flushed:stop] into a tree, merging the trees no larger than it (a binary counter)."""
        from scipy.spatial import cKDTree  # here, not at import: `import sgim` stays light

        start = self._flushed
        while self._trees and self._trees[-1][1] - self._trees[-1][0] <= stop - start:
            start = self._trees.pop()[0]
        data = self._coords(self.points.view()[start:stop])
        self._trees.append((start, stop, cKDTree(data, boxsize=self._boxsize)))
        self._flushed = stop

    def rebuild(self) -> None:
        """Forget the trees (after loading a state): the next query builds them as the same ``add`` calls did."""
        self._trees, self._flushed = [], 0

    def nearest_distance(self, goal: np.ndarray) -> float:
        """J from one goal (dim,) to the nearest stored point (inf when there is none): ``nearest(goal, 1)``'s
        distance, without sorting (the minimum of each tree's nearest, scaled as ``nearest`` scales)."""
        best = np.inf
        trees = self.trees()
        if trees:
            q = self._coords(goal[None, :])
            best = min(float(tree.query(q, k=1)[0][0]) for _, _, tree in trees) * self._scale
            best = min(best, 1.0)
        if self._flushed < self.points.n:
            best = min(best, float(self.space.distance(self.points.view()[self._flushed:], goal[None, :]).min()))
        return best

    def nearest(self, goals: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        """The k stored points nearest each goal: (distances J, indices into ``points``), both (n, k).

        Sorted by distance (ties in a fixed order); where fewer than k points exist, distances are inf and
        indices -1.
        """
        goals = np.atleast_2d(goals)
        n = len(goals)
        parts_d, parts_i = [], []
        q = self._coords(goals)
        for start, stop, tree in self.trees():
            kk = min(k, stop - start)
            d, i = tree.query(q, k=kk)
            parts_d.append(d.reshape(n, kk))
            parts_i.append(i.reshape(n, kk) + start)
        if parts_d:                                   # the trees' Euclidean distances, normalised as J is
            d = parts_d[0] if len(parts_d) == 1 else np.concatenate(parts_d, axis=1)
            parts_d = [np.minimum(d * self._scale, 1.0)]
            parts_i = [parts_i[0] if len(parts_i) == 1 else np.concatenate(parts_i, axis=1)]
        if self._flushed < self.points.n:
            tail = self.points.view()[self._flushed:]
            d = self.space.distance(tail[None, :, :], goals[:, None, :]).reshape(n, len(tail))
            parts_d.append(d)
            parts_i.append(np.broadcast_to(np.arange(self._flushed, self.points.n), d.shape))
        out_d = np.full((n, k), np.inf)
        out_i = np.full((n, k), -1, dtype=np.int64)
        if not parts_d:
            return out_d, out_i
        d = parts_d[0] if len(parts_d) == 1 else np.concatenate(parts_d, axis=1)
        i = parts_i[0] if len(parts_i) == 1 else np.concatenate(parts_i, axis=1)
        if n == 1:
            order = np.argsort(d[0], kind="stable")[:k]
            out_d[0, : len(order)], out_i[0, : len(order)] = d[0, order], i[0, order]
            return out_d, out_i
        order = np.argsort(d, axis=1, kind="stable")[:, :k]
        kk = order.shape[1]
        rows = np.arange(n)[:, None]
        out_d[:, :kk], out_i[:, :kk] = d[rows, order], i[rows, order]
        return out_d, out_i


class Memory:
    """Every executed movement: θ rows, and per outcome type an ``OutcomeIndex`` of (outcome, movement)."""

    def __init__(self, policy_dim: int, spaces: dict[str, OutcomeSpace]):
        self.thetas = Growable((policy_dim,))
        self.index = {name: OutcomeIndex(space) for name, space in spaces.items()}

    def __len__(self) -> int:
        return self.thetas.n

    def add(self, theta: np.ndarray, outcomes: dict[str, np.ndarray]) -> int:
        """Store a movement and the outcomes it produced; return its id."""
        movement = self.thetas.append(theta)
        for name, value in outcomes.items():
            self.index[name].add(value, movement)
        return movement

    def add_batch(self, thetas: np.ndarray, outcomes: list[dict[str, np.ndarray]]) -> list[int]:
        """``add`` of several movements in order; their ids."""
        first = self.thetas.n
        self.thetas.extend(thetas)
        produced: dict[str, tuple[list, list]] = {}
        for movement, out in enumerate(outcomes, start=first):
            for name, value in out.items():
                points, ids = produced.setdefault(name, ([], []))
                points.append(value)
                ids.append(movement)
        for name, (points, ids) in produced.items():
            self.index[name].extend(np.array(points), ids)
        return list(range(first, first + len(outcomes)))

    def count(self, space: str) -> int:
        """How many stored movements produced ``space``."""
        return len(self.index[space])

    def movement_numbers(self, ids: np.ndarray) -> np.ndarray:
        """The movements spent when each stored movement ``ids`` ended (counting from 1, like the records)."""
        return np.asarray(ids) + 1

    def produced_since(self, space: str, count: int) -> np.ndarray:
        """The outcomes of ``space`` stored after the first ``count`` (a view: do not keep it across appends)."""
        return self.index[space].points.view()[count:]

    def state(self) -> tuple[dict[str, np.ndarray], dict]:
        """Every θ and, per outcome type, its points and movement ids (for checkpoints)."""
        arrays = {"thetas": self.thetas.view().copy()}
        for name, index in self.index.items():
            arrays[f"{name}_points"] = index.points.view().copy()
            arrays[f"{name}_ids"] = index.ids.view().copy()
        return arrays, {"spaces": list(self.index)}

    def restore(self, arrays: dict[str, np.ndarray], meta: dict) -> None:
        """Load what ``state`` returned into an empty memory, rebuilding the indices as the appends did."""
        if meta["spaces"] != list(self.index):
            raise ValueError(f"the saved memory has outcome spaces {meta['spaces']}, this one {list(self.index)}")
        self.thetas.extend(arrays["thetas"])
        for name, index in self.index.items():
            index.points.extend(arrays[f"{name}_points"])
            index.ids.extend(arrays[f"{name}_ids"])
            index.rebuild()

    def nearest_distance(self, space: str, goal: np.ndarray) -> float:
        """J from ``goal`` to the nearest stored outcome of ``space``; inf when there is none."""
        return self.index[space].nearest_distance(goal)

    def nearest(self, space: str, goals: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For each goal, the k nearest stored outcomes of ``space``: distances, movement ids, outcomes.

        Shapes (n, k), (n, k) and (n, k, dim); missing neighbours have distance inf and id -1.
        """
        index = self.index[space]
        d, i = index.nearest(goals, k)
        if not len(index):
            return d, i, np.zeros((*i.shape, index.space.dim))
        safe = np.maximum(i, 0)
        return d, np.where(i >= 0, index.ids.view()[safe], -1), index.points.view()[safe]

    @property
    def nbytes(self) -> int:
        """Bytes held by the arrays (trees excluded)."""
        return self.thetas.nbytes + sum(ix.points.nbytes + ix.ids.nbytes for ix in self.index.values())
