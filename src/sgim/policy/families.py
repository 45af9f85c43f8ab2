"""Which family of policies the adaptive LWLR regresses on: the one that reaches the goal best.

The adaptive LWLR (``inverse.py``) weighs only the neighbours whose θ lies within the family cut of one
neighbour's θ, and answers with a convex combination of them, so it can reach only goals inside (near) the
hull of that family's outcomes. Taking the nearest neighbour's family is right while that family surrounds the
goal; as the memory fills, the nearest outcome can belong to a family whose outcomes all lie on one side of
the goal (an isolated movement found by exploration, or the near end of a demonstration's copies) while a
slightly farther family brackets it. The regression then returns the near side's policy: on BallArm,
SGIM-ACTS's placing error rose from 0.0007 at 3000 movements to 0.0012 at 8000 (10 seeds), a few benchmark
goals each missing by the half-spacing of their nearest family (docs/decisions/engine.md).

So each goal considers up to ``FAMILIES`` families among its ``FAMILIES · k`` nearest distinct outcomes — the
nearest neighbour's, then that of the nearest neighbour outside it, and so on, as long as a family's nearest
member is no farther than the k-th nearest distinct outcome (a local family: the linear map a regression fits
holds only over a small span, and over a large one wrapped angles can even flip sides). For each it regresses
on the k nearest members, the farthest of which gives way, in each dimension where they all lie on one side of
the goal, to the family's nearest member on the other side (``members``); and it keeps the answer whose
**reach** is smallest: ‖Σ ℓ_i (τ_i − τ_goal)‖, the distance between the goal and the combination of outcomes
the regression's weights ℓ make (0 when the members surround the goal, the distance to the nearest when they
lie on one side). Ties go to the nearer family.
"""

from __future__ import annotations

import numpy as np

#: [unpublished] families the adaptive LWLR chooses among (1: the nearest neighbour's alone, the earlier model)
FAMILIES = 3


def families(thetas: np.ndarray, valid: np.ndarray, cut: float, n_families: int) -> np.ndarray:
    """(n, K) family index of each neighbour (−1 for none): family f is every neighbour, not in an earlier
    family, whose θ lies within ``cut`` of the θ of the nearest such neighbour."""
    n, width = valid.shape
    label = np.full((n, width), -1)
    rows = np.arange(n)
    for f in range(n_families):
        free = valid & (label < 0)
        has = free.any(axis=1)
        if not has.any():
            break
        seed = np.argmax(free, axis=1)
        step = thetas - thetas[rows, seed][:, None, :]
        gap = np.sqrt(np.add.reduce(step * step, axis=2))                  # np.linalg.norm's own arithmetic
        label[free & (gap <= cut) & has[:, None]] = f
    return label


def members(label: np.ndarray, n_families: int, k: int, offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The columns of the neighbours each family's regression uses, per row: (n, F, k) columns and a mask of
    those that exist, for the families 0 … F − 1 (all at once: each (row, family) is independent).

    Family 0 (the nearest neighbour's) regresses on the k nearest distinct outcomes, as the adaptive LWLR always
    has (its policy kernel gives the other families' weight 0); a later family on its own k nearest members.
    Where they all lie on one side of the goal in a dimension (``offsets``: (n, K, d), the neighbours' outcomes
    minus the goal), the farthest gives way to the family's nearest member on the other side, so that the
    convex combination can reach the goal."""
    n, width = label.shape
    kk = min(k, width)
    mine = (label[:, None, :] == np.arange(n_families)[None, :, None]).reshape(n * n_families, width)
    order = np.argsort(~mine, axis=1, kind="stable")
    columns = order[:, :kk].copy()
    present = mine[np.arange(n * n_families)[:, None], columns]
    first = np.arange(0, n * n_families, n_families)                   # family 0's rows: the k nearest distinct
    columns[first] = np.arange(kk)
    present[first] = label[:, :kk] >= 0
    offsets = np.repeat(offsets, n_families, axis=0)
    rows = np.arange(n * n_families)
    at = rows[:, None]
    for dim in range(offsets.shape[2]):
        along = offsets[..., dim]
        for sign in (1.0, -1.0):
            ours = present & mine[at, columns]
            one_sided = ours.any(axis=1) & (~ours | (sign * along[at, columns] > 0)).all(axis=1)
            beyond = mine & (sign * along < 0)                              # the family's members on the other side
            found = one_sided & beyond.any(axis=1)
            if not found.any():
                continue
            other = np.argmax(beyond, axis=1)                               # the nearest of them (columns are sorted)
            # the slot given up: the last one not of this family (weight 0 in the regression), else the farthest
            free = ~ours
            slot = np.where(free.any(axis=1), kk - 1 - np.argmax(free[:, ::-1], axis=1), kk - 1)
            r = rows[found]
            columns[r, slot[found]], present[r, slot[found]] = other[found], True
    return columns.reshape(n, n_families, kk), present.reshape(n, n_families, kk)
