"""Outcome level (SPEC §3): competence progress, the partition of each outcome space into regions, and the
interest of every (region, strategy) pair that the strategy level draws from.

- ``progress.py`` — an episode's competence progress (the paper's formula, and the bounded reading we use);
- ``tree.py`` — one partition tree per outcome space (shared by every strategy, or one per strategy for the
  ablation): a leaf keeps, per strategy σ, the goals attempted in it with their γ₂ and progress, and splits once
  it holds more than g_max goals of one strategy, along the best of m random cuts;
- ``mapping.py`` — every tree's leaves and the interest matrix ``interest(R, σ)`` = mean of the last δ progresses
  of σ in R over κ(σ), with its two-level sampler for mode 2.
"""

from .mapping import BLOCK_LEAVES, InterestMapping
from .progress import X_MAX, progress
from .tree import PartitionTree, Region

__all__ = ["BLOCK_LEAVES", "X_MAX", "InterestMapping", "PartitionTree", "Region", "progress"]
