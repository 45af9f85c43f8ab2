"""What a learner ends with, as two tables a figure can be drawn from without the learner.

``regions(learner)``: one row per (live leaf of a partition tree, strategy the tree serves) with the leaf's
id, outcome space, bounds (``low_j``/``high_j``, NaN beyond the space's dimension), the number of goals of
that strategy credited to it and its interest. ``outcomes(learner)``: every outcome in memory with the
movement that produced it (``movement`` counts from 1, like the episodes' ``movements``; for a sequence, the
movements spent when it ended), in the environment's own spaces (the flat space of flat goal babbling is their
concatenation: it is left out). A sweep writes
both at the end of each run next to its episodes and evaluations (``seed-NNNN.regions.parquet``,
``seed-NNNN.outcomes.parquet``), so ``sgim show`` and ``sgim report`` redraw a run without rerunning it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from .exploration import Grid
from .flat import FLAT, FlatOutcomes

REGION_KEYS = ("leaf", "space", "strategy", "count", "interest")


def _bounds_columns(width: int) -> list[str]:
    return [f"low_{j}" for j in range(width)] + [f"high_{j}" for j in range(width)]


def regions(learner: Any) -> pd.DataFrame:
    """The final partition: one row per (live leaf, strategy its tree serves); see the module docstring."""
    mapping = learner.mapping
    names = [s.name for s in learner.strategies]
    width = max(space.dim for space in mapping.spaces.values())
    interest = mapping.interest
    rows = []
    trees = list(mapping.trees.values())               # in the environment's order of outcome spaces
    live = sorted((leaf for leaf in mapping.regions if leaf.children is None),
                  key=lambda leaf: (trees.index(mapping.tree_of_region[leaf.id]), leaf.id))
    for leaf in live:
        tree = mapping.tree_of_region[leaf.id]
        low = np.full(width, np.nan)
        high = np.full(width, np.nan)
        low[: leaf.low.size], high[: leaf.high.size] = leaf.low, leaf.high
        for strategy, local in tree.local.items():
            rows.append((leaf.id, leaf.space, names[strategy], len(leaf.members[local]),
                         float(interest[leaf.id, strategy]), *low, *high))
    frame = pd.DataFrame(rows, columns=[*REGION_KEYS, *_bounds_columns(width)])
    return frame.astype({"leaf": "int64", "count": "int64", "interest": "float64"})


def outcomes(learner: Any) -> pd.DataFrame:
    """Every outcome in the learner's memory: ``space``, ``movement`` (from 1) and ``value_j`` per dimension."""
    derived = isinstance(learner.env.env, FlatOutcomes)
    own = {name: index for name, index in learner.memory.index.items() if not (derived and name == FLAT)}
    width = max(index.space.dim for index in own.values())
    parts = []
    for name, index in own.items():
        points = index.points.view()
        values = np.full((len(points), width), np.nan)
        values[:, : points.shape[1]] = points
        part = pd.DataFrame(values, columns=[f"value_{j}" for j in range(width)])
        part.insert(0, "movement", learner.memory.movement_numbers(index.ids.view()))
        part.insert(0, "space", name)
        parts.append(part)
    return pd.concat(parts, ignore_index=True).astype({"movement": "int64"})


def grid_description(grids: dict[str, Grid]) -> dict[str, dict[str, list]]:
    """Plain-data form of ``sgim.exploration.grids(env)`` (for a manifest); ``grid_from_description`` reads it."""
    return {name: {"dims": list(g.dims), "low": g.low.tolist(), "high": g.high.tolist(), "cells": list(g.cells)}
            for name, g in grids.items()}


def grid_from_description(description: dict[str, dict[str, list]]) -> dict[str, Grid]:
    """The grids described by ``grid_description``."""
    return {name: Grid(d["dims"], d["low"], d["high"], d["cells"]) for name, d in description.items()}
