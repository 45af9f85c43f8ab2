"""Outcomes named by the user, as functions of a movement's trajectory (shared by the simulator adapters).

``sgim.envs.gym.OpenLoopEnvironment`` and ``sgim.envs.mujoco.MujocoEnvironment`` both run one episode per
movement and let the user say what the learner observes of it: an ``Outcome`` per type, an ``OutcomeSpace``
and a function of the recorded trajectory.

The benchmark of a type (its evaluation goals) is, by default, ``reached_cells`` of a fixed random sample of
movements: only what random babbling already reaches, so it cannot show what a teacher adds. Give
``Outcome(benchmark=...)`` instead: explicit goals (``grid_goals`` for a regular grid over the box), or a
function of the environment returning them, called once, when the benchmark is first asked for (so that it
can build a teacher from the environment: ``teacher_goals``)::

    Outcome(space, puck, benchmark=lambda env: teacher_goals(Teacher("pusher", pushes, env=env), "puck", cells=8))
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
        benchmark: optional evaluation goals: an (n, dim) array, or a function ``f(env)`` returning one
            (called once); by default, the centres of the cells of a ``benchmark_cells``-per-dimension grid
            over the box that a fixed random sample of movements reached.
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


def grid_goals(space: OutcomeSpace, step: float | Any) -> np.ndarray:
    """The points ``low + k·step`` of a regular grid over ``space``'s box (``step``: one value or one per
    dimension), as (n, dim) goals."""
    step = np.broadcast_to(np.asarray(step, dtype=float), (space.dim,))
    if not (np.all(np.isfinite(step)) and np.all(step > 0)):
        raise ValueError(f"grid_goals: step must be positive, got {step.tolist()}")
    axes = [np.arange(lo, hi + s / 2, s) for lo, hi, s in zip(space.low, space.high, step, strict=True)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, space.dim)


def teacher_goals(teacher: Any, name: str, cells: int | None = None) -> np.ndarray:
    """Goals of type ``name`` from a teacher's demonstrations (an ``sgim.Teacher``): its distinct demonstrated
    outcomes of that type inside the box, or, with ``cells``, the centres of the cells of a ``cells``-per-
    dimension grid over the box that hold one (goals near, not at, what it shows)."""
    space = teacher.outcome_spaces[name]
    shown = [out[name] for out in teacher.outcomes if name in out]
    if cells is not None:
        return reached_cells(space, shown, cells, name)
    points = np.asarray(shown, dtype=float).reshape(-1, space.dim)
    points = points[space.contains(points)] if len(points) else points
    if not len(points):
        raise ValueError(f"teacher {teacher.name!r} demonstrates no {name!r} outcome inside its box")
    return np.unique(points, axis=0)


def given_goals(outcome: Outcome, env: Any, name: str) -> np.ndarray:
    """``outcome.benchmark`` as (n, dim) goals: the array itself, or what the function returns for ``env``."""
    goals = outcome.benchmark(env) if callable(outcome.benchmark) else outcome.benchmark
    try:
        goals = np.asarray(goals, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"outcome {name!r}: its benchmark must be numbers, got {goals!r:.80}") from None
    dim = outcome.space.dim
    if goals.ndim > 2 or not goals.size or goals.size % dim or (goals.ndim == 2 and goals.shape[1] != dim):
        raise ValueError(f"outcome {name!r}: its benchmark must be (n, {outcome.space.dim}) goals with n >= 1, got "
                         f"shape {goals.shape}")
    return goals.reshape(-1, dim)
