"""The flat outcome space: every outcome space of an environment concatenated into one (``space_choice="flat"``).

Flat random goal babbling sets goals in one space holding every outcome at once. ``FlatOutcomes`` shows an
environment with one more outcome space, ``"flat"``, whose box concatenates the others' boxes in their order;
a movement produces it when it produces every other space (the concatenation of their values). Its distance
is the Euclidean one over all the dimensions, divided by the diagonal of the whole box. The learner wraps
its environment so when the configuration asks for it; the original spaces stay, so the records, the
benchmark and the exploration measure are those of the environment's own spaces.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .environment import Outcomes, environment_name, execute_batch, execute_sequences, sequence_length
from .spaces import OutcomeSpace

FLAT = "flat"


class FlatOutcomes:
    """``env`` plus the outcome space ``"flat"`` (see the module docstring)."""

    def __init__(self, env: Any):
        if FLAT in env.outcome_spaces:
            raise ValueError(f"environment {environment_name(env)} already has an outcome space named {FLAT!r}")
        self.env = env
        self.names = list(env.outcome_spaces)
        self.policy_space = env.policy_space
        self.max_length = sequence_length(env)
        spaces = [env.outcome_spaces[name] for name in self.names]
        flat = OutcomeSpace(np.concatenate([s.low for s in spaces]), np.concatenate([s.high for s in spaces]))
        self.outcome_spaces = {**env.outcome_spaces, FLAT: flat}

    def _add(self, out: Outcomes) -> Outcomes:
        if all(name in out for name in self.names):
            out = {**out, FLAT: np.concatenate([np.asarray(out[name], dtype=float).reshape(-1) for name in self.names])}
        return out

    def execute(self, theta: np.ndarray) -> Outcomes:
        """``env.execute``, with the flat outcome added when every space was produced."""
        return self._add(self.env.execute(theta))

    def execute_batch(self, thetas: np.ndarray) -> list[Outcomes]:
        """``env.execute_batch`` (or a loop), with the flat outcomes added."""
        return [self._add(out) for out in execute_batch(self.env, thetas)]

    def execute_sequence(self, thetas: np.ndarray) -> Outcomes:
        """``env.execute_sequence``, with the flat outcome added (an environment that executes sequences)."""
        return self.execute_sequences([thetas])[0]

    def execute_sequences(self, sequences: list[np.ndarray]) -> list[Outcomes]:
        """``env.execute_sequences`` (or a loop), with the flat outcomes added."""
        return [self._add(out) for out in execute_sequences(self.env, sequences)]

    def exploration_grids(self) -> dict[str, Any]:
        """The environment's grids, and for the flat space the default grid of its first two dimensions (a full
        grid over every dimension would have more cells than an integer can count)."""
        from .exploration import default_grid, grids

        first = self.env.outcome_spaces[self.names[0]]
        pair = OutcomeSpace(first.low[:2], first.high[:2]) if first.dim >= 2 else first
        return {**grids(self.env), FLAT: default_grid(pair)}

    def benchmark(self) -> dict[str, np.ndarray]:
        """The environment's benchmark (no flat goals: evaluation stays in the environment's own spaces)."""
        return self.env.benchmark()
