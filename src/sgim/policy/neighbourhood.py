"""The neighbourhood LWLR regresses on: the k nearest *distinct* stored outcomes of a goal, of one family.

A repeated movement (mimicry executes the demonstration itself at the start of every episode) stores the
same outcome again. For the regression a copy is no new information about the map, only weight: as copies
pile up they fill the k nearest, the neighbourhood shrinks to a few points, the slope becomes unidentified
and L⁻¹ collapses onto one demonstration (the error then *rises* with data). Collapsing identical outcomes
to their first occurrence, and widening the query until k distinct ones are found, keeps the regression's
support the same however many copies the memory holds.

The regression only weighs the neighbours whose θ lies within the family cut of the nearest one's θ (other
families get weight 0, ``inverse.family_weights``). So the k slots are kept for that family: the query widens
until k distinct outcomes *of the nearest's family* are found. Otherwise, as the memory fills with other families'
outcomes on one side of a goal, the family's outcomes on its other side fall out of the k nearest; the
regression, a convex combination of its neighbours, can then no longer reach the goal and returns a policy of the
near side (a placing error rising from 0.0006 to 0.0016 between 3000 and 8000 movements: docs/decisions/engine.md).
"""

from __future__ import annotations

import numpy as np

#: the widest query (stored outcomes per goal) made to find k distinct neighbours
MAX_QUERY = 4096


def collapse_duplicates(dists: np.ndarray, ids: np.ndarray, outcomes: np.ndarray, k: int,
                        thetas: np.ndarray | None = None, family: float = np.inf
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per goal, the first k neighbours whose outcomes are pairwise different (nearest first), and — with
    ``thetas`` (every stored θ) and a finite ``family`` — whose θ is within ``family`` of the nearest one's.

    Args:
        dists, ids: (n, K) as ``Memory.nearest`` gives them (inf and -1 where missing), sorted by distance;
        outcomes: (n, K, d).
    Returns:
        (n, k) distances, (n, k) ids, (n, k, d) outcomes (inf, -1 and 0 past the ones found), and (n,) how many
        each goal got.
    """
    n = len(dists)
    out_d = np.full((n, k), np.inf)
    out_i = np.full((n, k), -1, dtype=np.int64)
    out_o = np.zeros((n, k, outcomes.shape[2]))
    found = np.zeros(n, dtype=np.int64)
    for row in range(n):
        valid = np.flatnonzero(ids[row] >= 0)
        if not len(valid):
            continue
        _, first = np.unique(outcomes[row, valid], axis=0, return_index=True)
        keep = valid[np.sort(first)]
        if thetas is not None and np.isfinite(family):
            own = thetas[ids[row, keep]]
            keep = keep[np.linalg.norm(own - own[0], axis=1) <= family]
        keep = keep[:k]
        found[row] = len(keep)
        out_d[row, :len(keep)], out_i[row, :len(keep)] = dists[row, keep], ids[row, keep]
        out_o[row, :len(keep)] = outcomes[row, keep]
    return out_d, out_i, out_o, found


def distinct_nearest(memory, space: str, goals: np.ndarray, k: int,
                     first: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None, family: float = np.inf
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The k nearest distinct stored outcomes of each goal whose θ is within ``family`` of the nearest one's θ:
    distances, movement ids, outcomes.

    Starts from ``first`` (a query already made, e.g. the episode's competence neighbours) or a query of
    k; goals that got fewer than k while the memory may hold more are queried again with four times as many
    neighbours, up to ``MAX_QUERY``.
    """
    thetas = memory.thetas.view()
    dists, ids, outcomes = first if first is not None else memory.nearest(space, goals, k)
    out_d, out_i, out_o, found = collapse_duplicates(dists, ids, outcomes, k, thetas, family)
    stored = memory.count(space)
    width = dists.shape[1]
    short = np.flatnonzero((found < k) & (width < min(stored, MAX_QUERY)))
    while len(short):
        width = min(max(4 * width, k), stored, MAX_QUERY)
        d, i, o = memory.nearest(space, goals[short], width)
        d, i, o, f = collapse_duplicates(d, i, o, k, thetas, family)
        out_d[short], out_i[short], out_o[short], found[short] = d, i, o, f
        short = short[(f < k) & (width < min(stored, MAX_QUERY))]
    return out_d, out_i, out_o
