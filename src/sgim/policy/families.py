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
nearest neighbour's, then that of the nearest neighbour outside it, and so on — regresses on the k nearest
members of each, and keeps the answer whose **reach** is smallest: ‖Σ ℓ_i (τ_i − τ_goal)‖, the distance between
the goal and the combination of outcomes the regression's weights ℓ make (0 when the family surrounds the goal,
the distance to its nearest member when the family lies on one side). Ties go to the nearer family.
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
        gap = np.linalg.norm(thetas - thetas[rows, seed][:, None, :], axis=2)
        label[free & (gap <= cut) & has[:, None]] = f
    return label


def members(label: np.ndarray, family: int, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The columns of the k nearest neighbours of ``family`` per row (nearest first) and a mask of those that
    exist."""
    mine = label == family
    order = np.argsort(~mine, axis=1, kind="stable")[:, :k]
    return order, np.take_along_axis(mine, order, axis=1)
