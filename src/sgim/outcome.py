"""Outcome level: competence progress and the outcome/strategy interest mapping (SPEC §3).

One partition tree per outcome space, shared by all strategies (or, for the ablation, one per space and
strategy). Each leaf region keeps, per strategy σ, the goals attempted in it with their γ₂ and progress;
``interest(R, σ)`` is the mean of the last δ progresses there divided by the cost κ(σ). A leaf holding
more than g_max goals of one strategy splits along the random cut (of m candidates) that maximises
``|R₁|·|R₂|·|interest(R₁, σ) − interest(R₂, σ)|`` without leaving a child empty.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ._growable import Growable

if TYPE_CHECKING:
    from .config import Config
    from .spaces import OutcomeSpace

#: cosh and the logistic are evaluated on x clipped to ±X_MAX: 2·cosh(690) ≈ 2e299, so an interest (a mean of
#: progresses) and a block of mode 2's sampler (512 leaves × up to 10⁵ strategies) stay finite. With α_p = 1000
#: and nbA = 10, |x| ≤ 100: the clip only matters for extreme configurations.
X_MAX = 690.0


def progress(gamma1: float, gamma2: float, n_movements: int, alpha_p: float, form: str = "cosh") -> float:
    """Competence progress of an episode, ``2·(sig(x) − 1)``, x = α_p·(γ₁ − γ₂)/(|T_i|·nbA) with |T_i| = 1.

    ``form="cosh"`` is the paper's formula as printed (sig = cosh: the magnitude of change, ≥ 0);
    ``form="tanh"`` reads sig as the logistic and returns ``2·logistic(x) − 1`` (signed, in [−1, 1]).
    """
    x = min(max(alpha_p * (gamma1 - gamma2) / n_movements, -X_MAX), X_MAX)
    if form == "cosh":
        return 2.0 * (math.cosh(x) - 1.0)
    return 2.0 / (1.0 + math.exp(-x)) - 1.0


class Region:
    """A node of a partition tree; a leaf holds, per local strategy, the indices of its goals (in time order)."""

    __slots__ = ("children", "cut_dim", "cut_value", "high", "id", "low", "members", "space")

    def __init__(self, space: str, low: np.ndarray, high: np.ndarray, region_id: int, n_local: int):
        self.space, self.low, self.high, self.id = space, low, high, region_id
        self.members: list[list[int]] = [[] for _ in range(n_local)]
        self.children: tuple[Region, Region] | None = None
        self.cut_dim, self.cut_value = -1, 0.0

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """A goal uniform in the region."""
        return self.low + (self.high - self.low) * rng.random(self.low.size)

    def count(self) -> int:
        """Goals in the region, all strategies."""
        return sum(len(m) for m in self.members)


class PartitionTree:
    """The partition of one outcome space, serving a set of strategies (global indices ``strategies``)."""

    def __init__(self, name: str, space: OutcomeSpace, strategies: list[int], mapping: InterestMapping):
        self.name, self.space, self.strategies, self.mapping = name, space, strategies, mapping
        self.local = {s: i for i, s in enumerate(strategies)}
        self.goals = Growable((space.dim,))
        self.gamma2 = Growable()
        self.progress = Growable()
        self.root = mapping.new_leaf(self, space.low.copy(), space.high.copy())

    def leaf_for(self, goal: np.ndarray) -> Region:
        """The leaf whose region contains ``goal``."""
        node = self.root
        while node.children is not None:
            node = node.children[0] if goal[node.cut_dim] < node.cut_value else node.children[1]
        return node

    def interest(self, region: Region, strategy: int) -> float:
        """Mean of the last δ progresses of ``strategy`` in ``region``, over κ(strategy); 0 while empty."""
        ids = region.members[self.local[strategy]][-self.mapping.config.delta:]
        if not ids:
            return 0.0
        return float(np.sum(self.progress.view()[ids] / len(ids))) / self.mapping.kappa[strategy]

    def add(self, goal: np.ndarray, strategy: int, gamma2: float, prog: float, rng: np.random.Generator) -> Region:
        """Record an attempted goal; split its leaf when needed. Returns the leaf credited."""
        goal = np.clip(goal, self.space.low, self.space.high)
        leaf = self.leaf_for(goal)
        index = self.goals.append(goal)
        self.gamma2.append(gamma2)
        self.progress.append(prog)
        leaf.members[self.local[strategy]].append(index)
        self.mapping.refresh(self, leaf)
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
        valid = (n_left > 0) & (n_left < len(all_ids))
        if not valid.any():
            return False
        mine = np.asarray(leaf.members[self.local[strategy]], dtype=int)
        left = goals[mine][:, dims] < values                      # (goals of σ, candidates)
        gap = np.abs(_last_mean(left, self.progress.view()[mine], config.delta)
                     - _last_mean(~left, self.progress.view()[mine], config.delta)) / self.mapping.kappa[strategy]
        quality = np.where(valid, n_left * (len(all_ids) - n_left) * gap, -1.0)
        best = int(np.argmax(quality))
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


BLOCK_LEAVES = 512  # leaves per block of mode 2's two-level sampler


class InterestMapping:
    """All partition trees, and the interest of every (leaf, strategy) pair in one matrix.

    ``interest[leaf.id, σ]`` is NaN where the pair does not exist (a retired leaf, or a strategy the
    leaf's tree does not serve). Mode 2 draws from it in two levels: each block of ``BLOCK_LEAVES`` leaves
    keeps the shifted sum, count and minimum of its live interests, refreshed when one of its rows changes, so a
    draw reads the block summaries and one block, not every pair.
    """

    def __init__(self, spaces: dict[str, OutcomeSpace], kappa: list[float], config: Config):
        self.spaces, self.config = spaces, config
        self.space_names = list(spaces)
        self.kappa = np.asarray(kappa, dtype=float)
        self.n_strategies = len(kappa)
        self.regions: list[Region] = []
        self.tree_of_region: dict[int, PartitionTree] = {}
        self._interest = Growable((self.n_strategies,))      # rows are always written whole
        self._blocks = Growable((3,))          # per block: Σ(v − block min), count and min of its live interests
        strategies = list(range(self.n_strategies))
        if config.partition == "shared":
            self.trees = {(name, None): PartitionTree(name, space, strategies, self)
                          for name, space in spaces.items()}
        else:
            self.trees = {(name, s): PartitionTree(name, space, [s], self)
                          for name, space in spaces.items() for s in strategies}

    def tree(self, space: str, strategy: int) -> PartitionTree:
        """The tree that credits ``strategy``'s goals in ``space``."""
        return self.trees[(space, None if self.config.partition == "shared" else strategy)]

    def new_leaf(self, tree: PartitionTree, low: np.ndarray, high: np.ndarray) -> Region:
        """Register a new leaf (its live pairs start at interest 0)."""
        region = Region(tree.name, low, high, len(self.regions), len(tree.strategies))
        self.regions.append(region)
        self.tree_of_region[region.id] = tree
        row = np.full(self.n_strategies, np.nan)
        row[tree.strategies] = 0.0
        self._interest.append(row)
        self._summarise(region.id)
        return region

    def retire(self, region: Region) -> None:
        """A leaf that split is no longer a pair."""
        self._interest[region.id] = np.nan
        self._summarise(region.id)

    def refresh(self, tree: PartitionTree, region: Region) -> None:
        """Recompute the interest row of a leaf."""
        for s in tree.strategies:
            self._interest[region.id, s] = tree.interest(region, s)
        self._summarise(region.id)

    def _summarise(self, leaf: int) -> None:
        """Refresh the summary of the block holding ``leaf``: Σ(v − block min), count and block min."""
        block = leaf // BLOCK_LEAVES
        while self._blocks.n <= block:
            self._blocks.append((0.0, 0.0, np.inf))
        values = self._interest.view()[block * BLOCK_LEAVES: (block + 1) * BLOCK_LEAVES]
        live = values[~np.isnan(values)]
        low = live.min() if live.size else np.inf
        self._blocks[block] = ((live - low).sum() if live.size else 0.0, live.size, low)

    def summarise_all(self) -> None:
        """Rebuild every block summary (after loading a state)."""
        self._blocks = Growable((3,))
        for first_leaf in range(0, len(self.regions), BLOCK_LEAVES):
            self._summarise(first_leaf)

    def update(self, space: str, strategy: int, goal: np.ndarray, gamma2: float, prog: float,
               rng: np.random.Generator) -> Region:
        """Credit an episode's goal to its leaf (SPEC's update_interest_mapping)."""
        return self.tree(space, strategy).add(goal, strategy, gamma2, prog, rng)

    @property
    def interest(self) -> np.ndarray:
        """(leaves ever created, strategies) interest matrix, NaN for pairs that do not exist."""
        return self._interest.view()

    def draw_pair(self, rng: np.random.Generator) -> tuple[Region, int]:
        """A (leaf, strategy) pair drawn with mode 2's probabilities with one uniform draw, in two levels.

        P(pair) = (interest − min) / Σ(interest − min), min and sum over all live pairs; uniform when the sum is 0.

        Level 1 picks a block with probability ∝ Σ(interest − min) over its pairs (or ∝ its number of pairs
        when every interest is the same), level 2 a pair within the block; a block's weight is
        Σ(v − block min) + count·(block min − min), a sum of non-negative terms, so it loses no precision.
        """
        target = rng.random()
        summary = self._blocks.view()
        shifted, counts, mins = summary[:, 0], summary[:, 1], summary[:, 2]
        low = mins.min()
        weights = shifted + counts * np.where(counts > 0, mins - low, 0.0)
        uniform = not weights.max() > 0
        if uniform:
            weights = counts
        scale = weights.max()
        cumulative = np.cumsum(weights / scale)
        target *= cumulative[-1]
        block = min(int(np.searchsorted(cumulative, target, side="right")), len(cumulative) - 1)
        while counts[block] == 0:                      # rounding at the very end of the range
            block -= 1
        rest = target - (cumulative[block - 1] if block else 0.0)
        values = self._interest.view()[block * BLOCK_LEAVES: (block + 1) * BLOCK_LEAVES].ravel()
        live = np.flatnonzero(~np.isnan(values))
        inner = np.ones(live.size) if uniform else values[live] - low
        inner_cumulative = np.cumsum(inner / scale)
        k = min(int(np.searchsorted(inner_cumulative, rest, side="right")), live.size - 1)
        leaf, strategy = divmod(block * BLOCK_LEAVES * self.n_strategies + int(live[k]), self.n_strategies)
        return self.regions[leaf], strategy

    def worst_goal(self, region: Region, strategy: int) -> np.ndarray | None:
        """The goal of largest γ₂ (lowest competence) attempted in ``region`` with ``strategy``, if any."""
        tree = self.tree(region.space, strategy)
        ids = region.members[tree.local[strategy]]
        if not ids:
            return None
        return tree.goals.view()[ids[int(np.argmax(tree.gamma2.view()[ids]))]].copy()

    def n_leaves(self) -> int:
        """Live leaves over all trees."""
        return sum(1 for region in self.regions if region.children is None)

    def state(self) -> tuple[dict[str, np.ndarray], dict]:
        """Arrays and JSON describing the trees, regions, goals and interests exactly (for checkpoints)."""
        trees = list(self.trees.values())
        tree_of = {id(t): i for i, t in enumerate(trees)}
        width = max(space.dim for space in self.spaces.values())
        n = len(self.regions)
        arrays: dict[str, np.ndarray] = {
            "interest": self.interest.copy(),
            "region_tree": np.array([tree_of[id(self.tree_of_region[r.id])] for r in self.regions], dtype=np.int64),
            "region_low": np.full((n, width), np.nan), "region_high": np.full((n, width), np.nan),
            "region_cut": np.array([[r.cut_dim, -1, -1] if r.children is None else
                                    [r.cut_dim, r.children[0].id, r.children[1].id] for r in self.regions],
                                   dtype=np.int64).reshape(n, 3),
            "region_value": np.array([r.cut_value for r in self.regions]),
        }
        members = [(r.id, local, index) for r in self.regions for local, ids in enumerate(r.members) for index in ids]
        arrays["members"] = np.array(members, dtype=np.int64).reshape(-1, 3)
        for r in self.regions:
            arrays["region_low"][r.id, : r.low.size] = r.low
            arrays["region_high"][r.id, : r.high.size] = r.high
        for i, tree in enumerate(trees):
            arrays[f"tree{i}_goals"] = tree.goals.view().copy()
            arrays[f"tree{i}_gamma2"] = tree.gamma2.view().copy()
            arrays[f"tree{i}_progress"] = tree.progress.view().copy()
        meta = {"trees": [[name, s] for name, s in self.trees], "roots": [t.root.id for t in trees]}
        return arrays, meta

    def restore(self, arrays: dict[str, np.ndarray], meta: dict) -> None:
        """Overwrite a freshly built mapping with what ``state`` returned."""
        keys = [(name, s) for name, s in meta["trees"]]
        if keys != list(self.trees):
            raise ValueError(f"checkpoint trees {keys} do not match this learner's {list(self.trees)}")
        trees = list(self.trees.values())
        self.regions, self.tree_of_region = [], {}
        self._interest = Growable((self.n_strategies,))
        self._interest.extend(arrays["interest"])
        for i, tree in enumerate(trees):
            for attr in ("goals", "gamma2", "progress"):
                store = Growable(getattr(tree, attr).view().shape[1:])
                store.extend(arrays[f"tree{i}_{attr}"])
                setattr(tree, attr, store)
        for rid, t in enumerate(arrays["region_tree"]):
            tree = trees[int(t)]
            dim = tree.space.dim
            region = Region(tree.name, arrays["region_low"][rid, :dim].copy(), arrays["region_high"][rid, :dim].copy(),
                            rid, len(tree.strategies))
            region.cut_dim, region.cut_value = int(arrays["region_cut"][rid, 0]), float(arrays["region_value"][rid])
            self.regions.append(region)
            self.tree_of_region[rid] = tree
        for rid, (_, left, right) in enumerate(arrays["region_cut"]):
            if left >= 0:
                self.regions[rid].children = (self.regions[int(left)], self.regions[int(right)])
                self.regions[rid].members = []
        for rid, local, index in arrays["members"]:
            self.regions[int(rid)].members[int(local)].append(int(index))
        for tree, root in zip(trees, meta["roots"], strict=True):
            tree.root = self.regions[root]
        self.summarise_all()
