"""Exploration: the share of a grid of cells that the produced outcomes reached.

Goal-exploration papers measure how much of an outcome space a learner has covered by cutting the space
into a regular grid and counting the cells holding at least one outcome it produced. By default the grid
spans the outcome space's box with 100 cells for a 1-D space, 30 × 30 for 2-D and 10 per dimension above;
an outcome outside the box reaches no cell. An environment names its own grids with an optional
``exploration_grids()`` returning ``{outcome name: Grid}`` (for example a 100 × 100 grid over two of a
trajectory's dimensions)::

    >>> import numpy as np
    >>> grid = Grid(dims=(0,), low=[0.0], high=[1.0], cells=(4,))
    >>> grid.share(np.array([[0.1], [0.2], [0.9]]))      # cells 0 and 3 of 4
    0.5
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .spaces import OutcomeSpace

DEFAULT_CELLS = {1: 100, 2: 30}   # cells per dimension; 10 for three dimensions and more
COLUMN_PREFIX = "explored_"       # evaluation-record column of an outcome space's explored share


@dataclass(frozen=True, init=False)
class Grid:
    """A regular grid over ``dims`` of an outcome: ``cells[j]`` equal cells between ``low[j]`` and ``high[j]``."""

    dims: tuple[int, ...]
    low: np.ndarray
    high: np.ndarray
    cells: tuple[int, ...]

    def __init__(self, dims: Sequence[int], low: Sequence[float], high: Sequence[float], cells: Sequence[int]):
        dims, cells = tuple(int(d) for d in dims), tuple(int(c) for c in cells)
        low, high = np.asarray(low, dtype=float).reshape(-1), np.asarray(high, dtype=float).reshape(-1)
        if not (len(dims) == low.size == high.size == len(cells)) or not dims:
            raise ValueError(f"a Grid needs one low, high and cell count per dimension; got dims={dims}, "
                             f"low={low.tolist()}, high={high.tolist()}, cells={cells}")
        if min(cells) < 1 or np.any(low >= high) or not np.all(np.isfinite([*low, *high])):
            raise ValueError(f"a Grid needs cells >= 1 and finite low < high; got low={low.tolist()}, "
                             f"high={high.tolist()}, cells={cells}")
        object.__setattr__(self, "dims", dims)
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)
        object.__setattr__(self, "cells", cells)

    @property
    def size(self) -> int:
        """Number of cells."""
        return int(np.prod(self.cells, dtype=float))

    def cell_ids(self, points: np.ndarray) -> np.ndarray:
        """The cell index of each point (shape ``(n, outcome dim)``) inside the grid, in a row-major order."""
        points = np.asarray(points, dtype=float)
        points = points.reshape(len(points), -1)[:, list(self.dims)] if points.size else np.zeros((0, len(self.dims)))
        cells = np.asarray(self.cells)
        scaled = (points - self.low) / (self.high - self.low) * cells
        inside = np.all((points >= self.low) & (points <= self.high), axis=1)
        index = np.minimum(np.floor(scaled[inside]).astype(np.int64), cells - 1)   # high itself: last cell
        return np.ravel_multi_index(index.T, self.cells) if len(index) else np.zeros(0, dtype=np.int64)

    def share(self, points: np.ndarray) -> float:
        """The share of cells holding at least one of ``points``, in [0, 1]."""
        return float(np.unique(self.cell_ids(points)).size / self.size)


def default_grid(space: OutcomeSpace) -> Grid:
    """The grid over an outcome space's whole box: 100 cells (1-D), 30 × 30 (2-D), 10 per dimension above."""
    per_dim = DEFAULT_CELLS.get(space.dim, 10)
    return Grid(range(space.dim), space.low, space.high, [per_dim] * space.dim)


def grids(env: Any) -> dict[str, Grid]:
    """The grid of every outcome space: the environment's ``exploration_grids()`` where it names one, else
    ``default_grid``."""
    spaces = env.outcome_spaces
    custom = env.exploration_grids() if callable(getattr(env, "exploration_grids", None)) else {}
    unknown = sorted(set(custom) - set(spaces))
    if unknown:
        raise ValueError(f"exploration_grids() names outcome spaces {unknown} that the environment does not "
                         f"have ({sorted(spaces)})")
    for name, grid in custom.items():
        if not isinstance(grid, Grid) or max(grid.dims) >= spaces[name].dim or min(grid.dims) < 0:
            raise ValueError(f"exploration_grids()[{name!r}] must be a sgim.exploration.Grid over dimensions "
                             f"0..{spaces[name].dim - 1}, got {grid!r}")
    return {name: custom.get(name) or default_grid(space) for name, space in spaces.items()}


def explored(learner: Any, env: Any = None) -> dict[str, float]:
    """The share of each outcome space's grid reached by the outcomes in the learner's memory."""
    env = env if env is not None else learner.env.env
    return {name: grid.share(learner.memory.index[name].points.view()) for name, grid in grids(env).items()}
