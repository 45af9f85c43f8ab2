"""The live view of a learner, as plain JSON the page draws: errors over time, shares, interest maps.

The learner thread publishes a snapshot after an episode; the server's threads only read the last one,
so they never touch a learner while it learns.
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np

SHARE_BLOCKS = 40     # the shares are shown over at most this many consecutive blocks of episodes


def _finite(value: Any) -> float | None:
    value = float(value)
    return value if np.isfinite(value) else None


def interest_maps(learner: Any) -> dict[str, list[dict[str, Any]]]:
    """Per outcome space, its live leaves: bounds, the largest interest over strategies and that strategy."""
    mapping = learner.mapping
    interest = mapping.interest
    names = [s.name for s in learner.strategies]
    maps: dict[str, list[dict[str, Any]]] = {name: [] for name in mapping.space_names}
    for region in mapping.regions:
        if region.children is not None:
            continue
        row = interest[region.id]
        best = int(np.nanargmax(row)) if not np.all(np.isnan(row)) else 0
        maps[region.space].append({"low": region.low.tolist(), "high": region.high.tolist(),
                                   "interest": float(np.nan_to_num(row[best])), "strategy": names[best],
                                   "goals": region.count()})
    return maps


def shares(values: list[str], block: int) -> list[dict[str, Any]]:
    """The share of each value in consecutive blocks of ``block`` episodes."""
    out = []
    for start in range(0, len(values), block):
        chunk = values[start:start + block]
        kinds, counts = np.unique(chunk, return_counts=True)
        out.append({"episodes": start + len(chunk),
                    "shares": {str(k): float(c) / len(chunk) for k, c in zip(kinds, counts, strict=True)}})
    return out


def snapshot(learner: Any, evaluations: list[dict[str, Any]], budget: int, status: str) -> dict[str, Any]:
    """Everything the page's live view shows, as JSON values."""
    strategies = learner.records.column("strategy")
    block = max(1, -(-len(strategies) // SHARE_BLOCKS))
    teachers = [t or "(none)" for t in learner.records.column("teacher")]
    spaces = list(learner.env.outcome_spaces)
    return {
        "status": status, "condition": learner.condition, "movements": learner.movements, "budget": budget,
        "episodes": learner.episodes, "strategies": [s.name for s in learner.strategies],
        "errors": [{"movements": int(row["movements"]), **{k: _finite(row[k]) for k in (*spaces, "mean") if k in row}}
                   for row in evaluations],
        "strategy_shares": shares(strategies, block), "teacher_shares": shares(teachers, block),
        "requests": {name: {"asked": learner.requests.asked(name), **counts}
                     for name, counts in learner.requests.counts.items()},
        "interest": interest_maps(learner),
        "spaces": {name: {"low": s.low.tolist(), "high": s.high.tolist()} for name, s in
                   learner.env.outcome_spaces.items()},
    }


class LiveView:
    """The last published snapshot, safe to read from any thread."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._last: dict[str, Any] = {"status": "starting"}

    def publish(self, value: dict[str, Any]) -> None:
        """Replace the snapshot (the learner thread)."""
        with self._lock:
            self._last = value

    def __call__(self) -> dict[str, Any]:
        """The last snapshot (the server threads)."""
        with self._lock:
            return self._last
