"""The partition of one outcome space into regions, and what each leaf knows of each strategy it serves.

A leaf keeps, per strategy σ, the indices of the goals attempted in it with σ (in time order); the tree keeps
every goal with its γ₂ and progress. ``interest(R, σ)`` is the mean progress of σ's last δ goals in R over
κ(σ). A leaf holding more than g_max goals of one strategy splits along the best of m random cuts (SPEC §3):
``|R₁|·|R₂|·|interest(R₁, σ) − interest(R₂, σ)|`` maximal, no child empty, and — ours — no child narrower than
``min_region_width`` of the space's width in the cut dimension (cuts between repeated goals would otherwise
shrink a leaf around one point until every goal drawn in it is the same).

A child that receives no goal of σ from its parent inherits the parent's mean progress for σ as its prior
(``Region.prior``): what was known of σ there is still the best guess. A pair with neither goals nor a prior is
*untried*; the mapping gives it the mean interest of the known pairs (``InterestMapping``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .._growable import Growable

if TYPE_CHECKING:
    from ..spaces import OutcomeSpace


class Region:
    """A node of a partition tree; a leaf holds, per local strategy, the indices of its goals (in time order)."""

    __slots__ = ("children", "cut_dim", "cut_value", "high", "id", "low", "members", "prior", "space")

    def __init__(self, space: str, low: np.ndarray, high: np.ndarray, region_id: int, n_local: int):
        self.space, self.low, self.high, self.id = space, low, high, region_id
        self.members: list[list[int]] = [[] for _ in range(n_local)]
        self.prior = np.full(n_local, np.nan)       # inherited mean progress per local strategy (NaN: none)
        self.children: tuple[Region, Region] | None = None
        self.cut_dim, self.cut_value = -1, 0.0

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """A goal uniform in the region."""
        return self.clip(self.low + (self.high - self.low) * rng.random(self.low.size))

    def clip(self, goal: np.ndarray) -> np.ndarray:
        """``goal`` moved into the region, [low, high) per dimension: a goal on ``high`` belongs to the neighbouring
        leaf, and the pair drawn would not be credited with it."""
        return np.clip(goal, self.low, np.where(self.high > self.low, np.nextafter(self.high, self.low), self.high))

    def count(self) -> int:
        """Goals in the region, all strategies."""
        return sum(len(m) for m in self.members)


class PartitionTree:
    """The partition of one outcome space, serving a set of strategies (global indices ``strategies``), owned by
    ``mapping`` (the ``InterestMapping``, which registers its leaves and keeps their interests)."""

    def __init__(self, name: str, space: OutcomeSpace, strategies: list[int], mapping: Any):
        self.name, self.space, self.strategies, self.mapping = name, space, strategies, mapping
        self.local = {s: i for i, s in enumerate(strategies)}
        self.goals = Growable((space.dim,))
        self.gamma2 = Growable()
        self.progress = Growable()
        self.min_width = mapping.config.min_region_width * space.width
        self.root = mapping.new_leaf(self, space.low.copy(), space.high.copy())

    def leaf_for(self, goal: np.ndarray) -> Region:
        """The leaf whose region contains ``goal``."""
        node = self.root
        while node.children is not None:
            node = node.children[0] if goal[node.cut_dim] < node.cut_value else node.children[1]
        return node

    def mean_progress(self, region: Region, strategy: int) -> float:
        """Mean progress of ``strategy``'s last δ goals in ``region``; its prior when it has none (NaN: untried)."""
        local = self.local[strategy]
        ids = region.members[local][-self.mapping.config.delta:]
        if not ids:
            return float(region.prior[local])
        return float(np.sum(self.progress.view()[ids] / len(ids)))

    def add(self, goal: np.ndarray, strategy: int, gamma2: float, prog: float, rng: np.random.Generator) -> Region:
        """Record an attempted goal; split its leaf when needed. Returns the leaf credited."""
        goal = np.clip(goal, self.space.low, self.space.high)
        leaf = self.leaf_for(goal)
        index = self.goals.append(goal)
        self.gamma2.append(gamma2)
        self.progress.append(prog)
        leaf.members[self.local[strategy]].append(index)
        self.mapping.refresh(self, leaf, strategy)
        self._maybe_split(leaf, rng)
        return leaf

    def _maybe_split(self, leaf: Region, rng: np.random.Generator) -> None:
        g_max = self.mapping.config.g_max
        crowded = [s for s in self.strategies if len(leaf.members[self.local[s]]) > g_max]
        if crowded and self.split(leaf, crowded[0], rng):
            for child in leaf.children:
                self._maybe_split(child, rng)

    def split(self, leaf: Region, strategy: int, rng: np.random.Generator) -> bool:
        """Split ``leaf`` by the best of m random cuts for ``strategy``; False when no cut is valid."""
        config = self.mapping.config
        all_ids = np.concatenate([np.asarray(m, dtype=int) for m in leaf.members])
        goals = self.goals.view()
        points = goals[all_ids]
        lo, hi = points.min(axis=0), points.max(axis=0)
        m = config.n_split_candidates
        dims = rng.integers(self.space.dim, size=m)
        values = lo[dims] + rng.random(m) * (hi[dims] - lo[dims])
        n_left = np.count_nonzero(points[:, dims] < values, axis=0)
        wide = ((values - leaf.low[dims] >= self.min_width[dims])
                & (leaf.high[dims] - values >= self.min_width[dims]))
        valid = (n_left > 0) & (n_left < len(all_ids)) & wide
        if not valid.any():
            return False
        mine = np.asarray(leaf.members[self.local[strategy]], dtype=int)
        left = goals[mine][:, dims] < values                      # (goals of σ, candidates)
        gap = np.abs(_last_mean(left, self.progress.view()[mine], config.delta)
                     - _last_mean(~left, self.progress.view()[mine], config.delta)) / self.mapping.kappa[strategy]
        balance = n_left * (len(all_ids) - n_left)
        quality = np.where(valid, balance * gap, -1.0)
        best = int(np.lexsort((-balance, -quality))[0])     # ties in quality (a gap of 0): the most balanced cut
        self._cut(leaf, int(dims[best]), float(values[best]))
        return True

    def _cut(self, leaf: Region, dim: int, value: float) -> None:
        left_high, right_low = leaf.high.copy(), leaf.low.copy()
        left_high[dim] = right_low[dim] = value
        left = self.mapping.new_leaf(self, leaf.low.copy(), left_high)
        right = self.mapping.new_leaf(self, right_low, leaf.high.copy())
        goals = self.goals.view()
        for local, ids in enumerate(leaf.members):
            for index in ids:
                (left if goals[index, dim] < value else right).members[local].append(index)
        for s, local in self.local.items():
            inherited = self.mean_progress(leaf, s)
            for child in (left, right):
                child.prior[local] = inherited
        leaf.children, leaf.cut_dim, leaf.cut_value = (left, right), dim, value
        leaf.members = []
        self.mapping.retire(leaf)
        self.mapping.refresh(self, left)
        self.mapping.refresh(self, right)


def _last_mean(mask: np.ndarray, values: np.ndarray, delta: int) -> np.ndarray:
    """Per column of ``mask`` (rows in time order), the mean of ``values`` over its last δ True rows (0 if none)."""
    rank = np.cumsum(mask[::-1], axis=0)[::-1]                 # 1 for the most recent True row, 2, ...
    window = mask & (rank <= delta)
    count = window.sum(axis=0)
    total = (window * values[:, None]).sum(axis=0)
    return np.divide(total, count, out=np.zeros(mask.shape[1]), where=count > 0)
