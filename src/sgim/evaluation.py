"""Evaluation: execute L⁻¹(τ) on the benchmark goals; these movements are not learning data."""

from __future__ import annotations

from typing import Any

import numpy as np

from .environment import CheckedEnvironment


def evaluate(learner: Any, env: Any = None, benchmark: dict[str, np.ndarray] | None = None) -> dict[str, float]:
    """Mean error J(τ, M(L⁻¹(τ))) per outcome type over the benchmark, and their mean under ``"mean"``.

    A movement that does not produce the goal's type scores 1, and so does every goal of a type the
    learner has never produced (its competence is 1 by definition; no movement is spent). The learner's
    memory, interest and random state are untouched. A learner of sequences executes its L⁻¹(τ), a sequence.

    Args:
        learner: a ``sgim.SGIMACTS``.
        env: the environment to execute on (default: the learner's own).
        benchmark: goals per type (default: ``env.benchmark()``).
    """
    env = env if env is not None else learner.env.env
    checked = CheckedEnvironment(env)
    errors: dict[str, float] = {}
    for space, goals in benchmark_goals(env, benchmark).items():
        policies, known = learner.policy.infer(space, goals)
        error = np.ones(len(goals))
        if known.any():
            distance = checked.outcome_spaces[space].distance
            if getattr(learner.policy, "sequences", False):
                outs = checked.execute_sequences([policies[i] for i in np.flatnonzero(known)])
            else:
                outs = checked.execute_batch(policies[known])
            error[known] = [distance(goal, out[space]) if space in out else 1.0
                            for goal, out in zip(goals[known], outs, strict=True)]
        errors[space] = float(error.mean())
    errors["mean"] = float(np.mean(list(errors.values())))
    return errors


def benchmark_goals(env: Any, benchmark: dict[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
    """The benchmark (default: ``env.benchmark()``) checked: at least one type, each a non-empty (n, dim)
    array of finite goals of a type the environment has; ``TypeError``/``ValueError`` naming the problem."""
    name = type(env).__name__
    if benchmark is None:
        if not callable(getattr(env, "benchmark", None)):
            raise TypeError(f"environment {name} has no benchmark(): define one returning "
                            f"{{outcome name: (n, dim) goals}}, or pass evaluate(..., benchmark={{...}})")
        try:
            benchmark = env.benchmark()
        except Exception as exc:
            raise ValueError(f"environment {name}: benchmark() raised {type(exc).__name__}: {exc}") from None
    if not isinstance(benchmark, dict) or not benchmark:
        raise ValueError(f"environment {name}: the benchmark must be a non-empty dict of outcome name -> "
                         f"(n, dim) goals, got {benchmark!r:.80}")
    spaces = env.outcome_spaces
    checked = {}
    for space, goals in benchmark.items():
        if space not in spaces:
            raise ValueError(f"benchmark has goals of type {space!r}; {name} has {sorted(spaces)}")
        dim = spaces[space].dim
        try:
            goals = np.asarray(goals, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"benchmark goals of {space!r} must be numbers, got {goals!r:.80}") from None
        if goals.ndim == 1 and dim == 1:
            goals = goals[:, None]
        if goals.ndim != 2 or goals.shape[1] != dim:
            raise ValueError(f"benchmark goals of {space!r} must have shape (n, {dim}), got {goals.shape}")
        if not len(goals):
            raise ValueError(f"environment {name}: the benchmark has no goals of {space!r}; give each type at "
                             f"least one goal, or leave the type out of the benchmark")
        if not np.isfinite(goals).all():
            raise ValueError(f"environment {name}: benchmark goals of {space!r} must be finite")
        checked[space] = goals
    return checked
