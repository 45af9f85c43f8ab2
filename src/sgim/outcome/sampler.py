"""Mode 2's draw of a (leaf, strategy) pair: P(pair) = (v − min) / Σ(v − min) over the live pairs (SPEC §3).

v is a pair's interest, or, for an untried pair (no goal, no inherited prior), the mean interest of the known
pairs: an untried teacher or region is taken to be as interesting as the average pair whose interest is known,
so the first pair that progresses does not take every draw from the pairs never tried (they would otherwise
sit at 0, the minimum, with probability 0). Uniform when every weight is 0.

The draw is in two levels: each block of ``BLOCK_LEAVES`` leaves keeps Σ(v − block min), the count and the
minimum of its known interests and its number of untried pairs, refreshed when one of its rows changes, so a
draw reads the block summaries and one block, not every pair. A block's weight is
Σ(v − block min) + count·(block min − min) + untried·(u − min), a sum of non-negative terms. When some strategies
are not available (a teacher over its budget or asked too recently) the draw is made over every allowed pair
directly, with min and u over the allowed pairs.
"""

from __future__ import annotations

import numpy as np

from .._growable import Growable

BLOCK_LEAVES = 512  # leaves per block of the two-level draw


class PairSampler:
    """Block summaries of an interest matrix (``values``: NaN for untried or absent pairs; ``live``: pairs that
    exist) and the draw from them."""

    def __init__(self, n_strategies: int):
        self.n_strategies = n_strategies
        self._blocks = Growable((4,))     # per block: Σ(v − block min), known count, block min, untried count

    def summarise(self, values: np.ndarray, live: np.ndarray, leaf: int) -> None:
        """Refresh the summary of the block holding ``leaf``."""
        block = leaf // BLOCK_LEAVES
        while self._blocks.n <= block:
            self._blocks.append((0.0, 0.0, np.inf, 0.0))
        rows = slice(block * BLOCK_LEAVES, (block + 1) * BLOCK_LEAVES)
        v, alive = values[rows], live[rows]
        known = v[alive & ~np.isnan(v)]
        low = known.min() if known.size else np.inf
        untried = np.count_nonzero(alive & np.isnan(v))
        self._blocks[block] = ((known - low).sum() if known.size else 0.0, known.size, low, untried)

    def rebuild(self, values: np.ndarray, live: np.ndarray) -> None:
        """Every block's summary anew (after loading a state, or after a whole column changed)."""
        self._blocks = Growable((4,))
        for first in range(0, len(values), BLOCK_LEAVES):
            self.summarise(values, live, first)

    def untried_interest(self) -> float:
        """u: the mean interest of the known live pairs (0 when none is known)."""
        shifted, counts, mins, _ = self._blocks.view().T
        known = counts > 0
        total = counts[known].sum()
        return float((shifted[known] + counts[known] * mins[known]).sum() / total) if total else 0.0

    def draw(self, values: np.ndarray, live: np.ndarray, rng: np.random.Generator,
             allowed: np.ndarray | None = None) -> tuple[int, int]:
        """A (leaf index, strategy) pair drawn with one uniform draw."""
        if allowed is not None and not allowed.all():
            return self._draw_allowed(values, live & allowed[None, :], rng)
        target = rng.random()
        shifted, counts, mins, untried = self._blocks.view().T
        u = self.untried_interest()
        low = mins.min() if counts.any() else np.inf
        if untried.any():
            low = min(low, u)
        weights = shifted + counts * np.where(counts > 0, mins - low, 0.0) + untried * (u - low)
        uniform = not weights.max() > 0
        if uniform:
            weights = counts + untried
        scale = weights.max()
        cumulative = np.cumsum(weights / scale)
        target *= cumulative[-1]
        block = min(int(np.searchsorted(cumulative, target, side="right")), len(cumulative) - 1)
        while counts[block] + untried[block] == 0:          # rounding at the very end of the range
            block -= 1
        rest = target - (cumulative[block - 1] if block else 0.0)
        rows = slice(block * BLOCK_LEAVES, (block + 1) * BLOCK_LEAVES)
        v, alive = values[rows].ravel(), live[rows].ravel()
        pairs = np.flatnonzero(alive)
        inner = np.ones(pairs.size) if uniform else np.where(np.isnan(v[pairs]), u, v[pairs]) - low
        inner_cumulative = np.cumsum(inner / scale)
        k = min(int(np.searchsorted(inner_cumulative, rest, side="right")), pairs.size - 1)
        return divmod(block * BLOCK_LEAVES * self.n_strategies + int(pairs[k]), self.n_strategies)

    def _draw_allowed(self, values: np.ndarray, live: np.ndarray, rng: np.random.Generator) -> tuple[int, int]:
        """The same distribution over the pairs ``live`` marks, computed over all of them at once."""
        target = rng.random()
        known = live & ~np.isnan(values)
        untried = live & np.isnan(values)
        u = float(values[known].mean()) if known.any() else 0.0
        low = values[known].min() if known.any() else np.inf
        if untried.any():
            low = min(low, u)
        weights = np.where(known, values - low, 0.0) + np.where(untried, u - low, 0.0)
        if not weights.max() > 0:
            weights = live.astype(float)
        cumulative = np.cumsum((weights / weights.max()).ravel())
        k = min(int(np.searchsorted(cumulative, target * cumulative[-1], side="right")), cumulative.size - 1)
        while not live.ravel()[k]:                            # rounding at the very end of the range
            k -= 1
        return divmod(k, self.n_strategies)
