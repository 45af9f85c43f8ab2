"""Outcomes named by the user, as functions of a movement's trajectory (shared by the simulator adapters).

``sgim.envs.gym.OpenLoopEnvironment`` and ``sgim.envs.mujoco.MujocoEnvironment`` both run one episode per
movement and let the user say what the learner observes of it: an ``Outcome`` per type, an ``OutcomeSpace``
and a function of the recorded trajectory. ``reached_cells`` builds a default benchmark from a sample.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..spaces import OutcomeSpace


@dataclass(frozen=True)
class Outcome:
    """One outcome type of an environment that records a trajectory per movement.

    Args:
        space: its ``sgim.OutcomeSpace``.
        extract: ``extract(trajectory)`` → the outcome (``space.dim`` numbers), or None when this episode
            did not produce it.
        benchmark: optional (n, dim) evaluation goals; by default, the centres of the cells of a
            ``benchmark_cells``-per-dimension grid over the box that a fixed random sample of movements reached.
    """

    space: OutcomeSpace
    extract: Callable[[Any], Any]
    benchmark: Any = None


def reached_cells(space: OutcomeSpace, reached: list[np.ndarray], cells: int, name: str = "outcome") -> np.ndarray:
    """Centres of the cells of a ``cells``-per-dimension grid over ``space`` holding at least one ``reached`` point.

    ``ValueError`` when none falls inside the box (there is then nothing to evaluate on).
    """
    points = np.asarray(reached, dtype=float).reshape(-1, space.dim)
    points = points[space.contains(points)] if len(points) else points
    if not len(points):
        raise ValueError(f"no movement of the benchmark sample produced a {name!r} outcome inside its box "
                         f"{space.low.tolist()}..{space.high.tolist()}: give Outcome(benchmark=...) or a larger "
                         f"benchmark_movements")
    index = np.minimum(np.floor((points - space.low) / space.width * cells), cells - 1).astype(int)
    return space.low + (np.unique(index, axis=0) + 0.5) * space.width / cells
