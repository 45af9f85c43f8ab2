"""The interest mapping: every partition tree's leaves, and the interest of every (leaf, strategy) pair.

``interest(R, σ)`` is the mean of the last δ progresses of σ in R divided by κ(σ) [paper]; a pair with no goal
takes its inherited prior (``tree.py``), and an untried pair (neither) the mean interest of the known pairs
(``sampler.py``). κ(σ) is the strategy's cost, divided by the availability of its teacher when the learner
measures one (``set_kappa``): a teacher who declines costs more, as the paper's κ "represents the preference of
the teachers to help the robot or not".
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .._growable import Growable
from .sampler import BLOCK_LEAVES, PairSampler
from .tree import PartitionTree, Region

if TYPE_CHECKING:
    from ..config import Config
    from ..spaces import OutcomeSpace

__all__ = ["BLOCK_LEAVES", "InterestMapping"]


class InterestMapping:
    """All partition trees, and the interest of every (leaf, strategy) pair in one matrix.

    Rows are regions (``regions``: every region ever created; the live ones are the leaves). ``interest`` is NaN
    where the pair does not exist (a retired region, or a strategy the region's tree does not serve);
    ``untried`` marks the live pairs that have neither goals nor a prior, whose interest is the mean of the
    known pairs'.
    """

    def __init__(self, spaces: dict[str, OutcomeSpace], kappa: list[float], config: Config):
        self.spaces, self.config = spaces, config
        self.space_names = list(spaces)
        self.kappa = np.asarray(kappa, dtype=float)
        self.n_strategies = len(kappa)
        self.regions: list[Region] = []
        self.tree_of_region: dict[int, PartitionTree] = {}
        self._values = Growable((self.n_strategies,))     # known interests; NaN for untried or absent pairs
        self._live = Growable((self.n_strategies,), dtype=bool)
        self.sampler = PairSampler(self.n_strategies)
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
        """Register a new leaf (its pairs start untried)."""
        region = Region(tree.name, low, high, len(self.regions), len(tree.strategies))
        self.regions.append(region)
        self.tree_of_region[region.id] = tree
        live = np.zeros(self.n_strategies, dtype=bool)
        live[tree.strategies] = True
        self._values.append(np.full(self.n_strategies, np.nan))
        self._live.append(live)
        self._summarise(region.id)
        return region

    def retire(self, region: Region) -> None:
        """A leaf that split is no longer a pair."""
        self._values[region.id] = np.nan
        self._live[region.id] = False
        self._summarise(region.id)

    def _write(self, tree: PartitionTree, region: Region) -> None:
        for s in tree.strategies:
            self._values[region.id, s] = tree.mean_progress(region, s) / self.kappa[s]

    def refresh(self, tree: PartitionTree, region: Region, strategy: int | None = None) -> None:
        """Recompute the interest row of a leaf (only ``strategy``'s value: the one a new goal changed; the others
        are kept current by every change to them)."""
        if strategy is None:
            self._write(tree, region)
        else:
            self._values[region.id, strategy] = tree.mean_progress(region, strategy) / self.kappa[strategy]
        self._summarise(region.id)

    def _summarise(self, leaf: int) -> None:
        self.sampler.summarise(self._values.view(), self._live.view(), leaf)

    def set_kappa(self, strategy: int, kappa: float) -> None:
        """Change a strategy's cost κ; every live pair of it is recomputed."""
        if kappa == self.kappa[strategy]:
            return
        self.kappa[strategy] = kappa
        for region in self.regions:
            tree = self.tree_of_region[region.id]
            if region.children is None and strategy in tree.local:
                self._values[region.id, strategy] = tree.mean_progress(region, strategy) / kappa
        self.sampler.rebuild(self._values.view(), self._live.view())

    def leaf(self, space: str, strategy: int, goal: np.ndarray) -> Region:
        """The leaf that would be credited with ``goal`` for ``strategy`` (goals outside the box are clipped)."""
        tree = self.tree(space, strategy)
        return tree.leaf_for(np.clip(goal, tree.space.low, tree.space.high))

    def update(self, space: str, strategy: int, goal: np.ndarray, gamma2: float, prog: float,
               rng: np.random.Generator) -> Region:
        """Credit an episode's goal to its leaf (SPEC's update_interest_mapping)."""
        return self.tree(space, strategy).add(goal, strategy, gamma2, prog, rng)

    @property
    def interest(self) -> np.ndarray:
        """(regions ever created, strategies) interest matrix as mode 2 sees it: untried pairs at the mean of the
        known ones, NaN for pairs that do not exist."""
        values = self._values.view()
        return np.where(self.untried, self.sampler.untried_interest(), values)

    @property
    def untried(self) -> np.ndarray:
        """(regions, strategies): the live pairs with neither goals nor a prior."""
        return self._live.view() & np.isnan(self._values.view())

    def draw_pair(self, rng: np.random.Generator, allowed: np.ndarray | None = None) -> tuple[Region, int]:
        """A (leaf, strategy) pair drawn with mode 2's probabilities (``sampler.py``), among the strategies
        ``allowed`` marks (default: all)."""
        leaf, strategy = self.sampler.draw(self._values.view(), self._live.view(), rng, allowed)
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

    # -- checkpoints (plain arrays and JSON, never pickle) ------------------------------------------------------

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Arrays and JSON describing the trees, regions, goals, priors and costs exactly."""
        trees = list(self.trees.values())
        tree_of = {id(t): i for i, t in enumerate(trees)}
        width = max(space.dim for space in self.spaces.values())
        n = len(self.regions)
        arrays: dict[str, np.ndarray] = {
            "region_tree": np.array([tree_of[id(self.tree_of_region[r.id])] for r in self.regions], dtype=np.int64),
            "region_low": np.full((n, width), np.nan), "region_high": np.full((n, width), np.nan),
            "region_prior": np.full((n, self.n_strategies), np.nan),
            "region_cut": np.array([[r.cut_dim, -1, -1] if r.children is None else
                                    [r.cut_dim, r.children[0].id, r.children[1].id] for r in self.regions],
                                   dtype=np.int64).reshape(n, 3),
            "region_value": np.array([r.cut_value for r in self.regions]),
            "kappa": self.kappa.copy(),
        }
        members = [(r.id, local, index) for r in self.regions for local, ids in enumerate(r.members) for index in ids]
        arrays["members"] = np.array(members, dtype=np.int64).reshape(-1, 3)
        for r in self.regions:
            arrays["region_low"][r.id, : r.low.size] = r.low
            arrays["region_high"][r.id, : r.high.size] = r.high
            arrays["region_prior"][r.id, : r.prior.size] = r.prior
        for i, tree in enumerate(trees):
            arrays[f"tree{i}_goals"] = tree.goals.view().copy()
            arrays[f"tree{i}_gamma2"] = tree.gamma2.view().copy()
            arrays[f"tree{i}_progress"] = tree.progress.view().copy()
        meta = {"trees": [[name, s] for name, s in self.trees], "roots": [t.root.id for t in trees]}
        return arrays, meta

    def restore(self, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        """Overwrite a freshly built mapping with what ``state`` returned (interests are recomputed)."""
        keys = [(name, s) for name, s in meta["trees"]]
        if keys != list(self.trees):
            raise ValueError(f"checkpoint trees {keys} do not match this learner's {list(self.trees)}")
        trees = list(self.trees.values())
        self.kappa = np.array(arrays["kappa"], dtype=float)
        for i, tree in enumerate(trees):
            tree.goals.extend(arrays[f"tree{i}_goals"])
            tree.gamma2.extend(arrays[f"tree{i}_gamma2"])
            tree.progress.extend(arrays[f"tree{i}_progress"])
        self.regions, self.tree_of_region = [], {}
        for rid, t in enumerate(arrays["region_tree"]):
            tree = trees[int(t)]
            dim, n_local = tree.space.dim, len(tree.strategies)
            region = Region(tree.name, arrays["region_low"][rid, :dim].copy(), arrays["region_high"][rid, :dim].copy(),
                            rid, n_local)
            region.prior = arrays["region_prior"][rid, :n_local].copy()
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
        self._values = Growable((self.n_strategies,))
        self._live = Growable((self.n_strategies,), dtype=bool)
        for region in self.regions:
            tree = self.tree_of_region[region.id]
            self._values.append(np.full(self.n_strategies, np.nan))
            self._live.append(np.isin(np.arange(self.n_strategies), tree.strategies) & (region.children is None))
            if region.children is None:
                self._write(tree, region)
        self.sampler.rebuild(self._values.view(), self._live.view())
