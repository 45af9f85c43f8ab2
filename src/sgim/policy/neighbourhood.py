"""The neighbourhood LWLR regresses on: the k nearest *distinct* stored outcomes of a goal.

A repeated movement (mimicry executes the demonstration itself at the start of every episode) stores the
same outcome again. For the regression a copy is no new information about the map, only weight: as copies
pile up they fill the k nearest, the neighbourhood shrinks to a few points, the slope becomes unidentified
and L⁻¹ collapses onto one demonstration (the error then *rises* with data). Collapsing identical outcomes
to their first occurrence, and widening the query until k distinct ones are found, keeps the regression's
support the same however many copies the memory holds.
"""

from __future__ import annotations

import numpy as np

#: the widest query (stored outcomes per goal) made to find k distinct neighbours
MAX_QUERY = 4096
#: each further query reads this many times as many neighbours as the last
WIDEN = 4


def collapse_duplicates(dists: np.ndarray, ids: np.ndarray, outcomes: np.ndarray,
                        k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per goal, the first k neighbours whose outcomes are pairwise different (nearest first).

    Args:
        dists, ids: (n, K) as ``Memory.nearest`` gives them (inf and -1 where missing), sorted by distance;
        outcomes: (n, K, d).
    Returns:
        (n, k) distances, (n, k) ids, (n, k, d) outcomes (inf, -1 and 0 past the distinct ones found), and
        (n,) how many distinct neighbours each goal got.
    """
    n = len(dists)
    out_d = np.full((n, k), np.inf)
    out_i = np.full((n, k), -1, dtype=np.int64)
    out_o = np.zeros((n, k, outcomes.shape[2]))
    found = np.zeros(n, dtype=np.int64)
    if n > 1:
        first = _first_distinct_rows(outcomes, ids >= 0)
        rank = np.cumsum(first, axis=1) - 1                                  # place among the kept ones
        rows, columns = np.nonzero(first & (rank < k))
        places = rank[rows, columns]
        out_d[rows, places], out_i[rows, places] = dists[rows, columns], ids[rows, columns]
        out_o[rows, places] = outcomes[rows, columns]
        found[:] = np.minimum(first.sum(axis=1), k)
        return out_d, out_i, out_o, found
    for row in range(n):
        keep = _first_distinct(outcomes[row], np.flatnonzero(ids[row] >= 0), k)
        found[row] = len(keep)
        out_d[row, :len(keep)], out_i[row, :len(keep)] = dists[row, keep], ids[row, keep]
        out_o[row, :len(keep)] = outcomes[row, keep]
    return out_d, out_i, out_o, found


def _first_distinct_rows(outcomes: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """(n, K) whether each valid neighbour's outcome differs from every earlier one's in its row, bit for bit (as
    bytes compare): the batch's (row, outcome bytes) keys sorted once, stably, so that the first of each run of
    equal keys is that outcome's first occurrence in its row (7× faster than comparing every pair at 231 × 30)."""
    n, width, dim = outcomes.shape
    keys = np.empty((n, width, 1 + dim), dtype=np.uint64)
    keys[..., 0] = np.arange(n, dtype=np.uint64)[:, None]
    keys[..., 1:] = np.ascontiguousarray(outcomes).view(np.uint64)
    flat = np.flatnonzero(valid)
    rows = keys.reshape(n * width, 1 + dim)[flat]
    _, first = np.unique(rows.view(np.dtype((np.void, 8 * (1 + dim)))).ravel(), return_index=True)
    out = np.zeros(n * width, dtype=bool)
    out[flat[first]] = True
    return out.reshape(n, width)


def _first_distinct(outcomes: np.ndarray, valid: np.ndarray, k: int) -> list[int]:
    """The first ``k`` of ``valid`` (positions, in order) whose outcome rows differ from every earlier one's.

    Rows are compared by their bytes, as ``np.unique(..., axis=0)`` compares them, one set lookup each."""
    seen: set[bytes] = set()
    keep: list[int] = []
    rows = outcomes[valid] if len(valid) else outcomes[:0]
    for position, key in zip(valid.tolist(), map(bytes, np.ascontiguousarray(rows)), strict=True):
        if key not in seen:
            seen.add(key)
            keep.append(position)
            if len(keep) == k:
                break
    return keep


def distinct_nearest(memory, space: str, goals: np.ndarray, k: int,
                     first: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The k nearest distinct stored outcomes of each goal: distances, movement ids, outcomes.

    Starts from ``first`` (a query already made, e.g. the episode's competence neighbours) or a query of
    k; goals that got fewer than k distinct outcomes while the memory may hold more are queried again
    with ``WIDEN`` times as many neighbours, up to ``MAX_QUERY``.
    """
    dists, ids, outcomes = first if first is not None else memory.nearest(space, goals, k)
    out_d, out_i, out_o, found = collapse_duplicates(dists, ids, outcomes, k)
    stored = memory.count(space)
    width = dists.shape[1]
    short = np.flatnonzero((found < k) & (width < min(stored, MAX_QUERY)))
    while len(short):
        width = min(max(WIDEN * width, k), stored, MAX_QUERY)
        d, i, o = memory.nearest(space, goals[short], width)
        d, i, o, f = collapse_duplicates(d, i, o, k)
        out_d[short], out_i[short], out_o[short], found[short] = d, i, o, f
        short = short[(f < k) & (width < min(stored, MAX_QUERY))]
    return out_d, out_i, out_o
