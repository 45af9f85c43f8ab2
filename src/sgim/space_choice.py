"""Strategy level, other rules: the goal-exploration baselines' choice of outcome space (``Config.space_choice``).

SGIM-ACTS chooses a goal and its outcome space together, by interest over the regions of every space
(``space_choice = "interest"``, strategy.py). The goal-exploration literature's baselines first choose the
outcome space ("module"), then a goal uniform in it:

- ``"random"`` — the space uniformly (random model babbling);
- ``"proportional"`` — active model babbling as published: with probability ``space_epsilon`` a space
  uniformly, else a space drawn in proportion to its interest ``|EMA of progress|`` (uniformly while every
  interest is 0). A goal g that reached s scores ``c(g, s) − c(g, s′)``, ``c(g, s) = −‖g − s‖ / dim``, s′ the
  outcome reached for the goal nearest g among the last ``space_progress_window`` goals of that space; the
  average moves at rate ``space_progress_rate``;
- ``"progress"`` — the same interest, ε-greedy: the most interesting space (ties drawn uniformly), an earlier
  reading of active model babbling kept for the records made with it;
- ``"flat"`` — always the one space concatenating every outcome (flat random goal babbling, ``sgim.flat``).

The strategy is drawn uniformly among the learner's strategies. These choices are recorded as mode 0.
``SpaceChoice`` is a ``sgim.strategy.StrategyLevel``; the learner still credits every episode to its interest
mapping (the outcome level), so the records and interest maps of these conditions read like SGIM-ACTS's.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ._growable import Growable
from .flat import FLAT
from .strategy import Choice

if TYPE_CHECKING:
    from .config import Config
    from .spaces import OutcomeSpace

MODE = 0  # the records' mode of a choice made by these rules


class SpaceChoice:
    """The baselines' strategy level, and the per-space state of the rules driven by progress (goals, outcomes
    reached, moving average)."""

    def __init__(self, spaces: dict[str, OutcomeSpace], config: Config, n_strategies: int = 1):
        self.spaces, self.config, self.n_strategies = spaces, config, n_strategies
        self.names = [name for name in spaces if name != FLAT]
        self.goals = {name: Growable((space.dim,)) for name, space in spaces.items()}
        self.reached = {name: Growable((space.dim,)) for name, space in spaces.items()}
        self.average = dict.fromkeys(spaces, 0.0)

    def interest(self) -> dict[str, float]:
        """|moving average of progress| per outcome space."""
        return {name: abs(value) for name, value in self.average.items()}

    def choose(self, rng: np.random.Generator, allowed: np.ndarray | None = None) -> Choice:
        """A strategy uniformly (among those ``allowed`` marks), an outcome space by the configured rule, a goal
        uniform in that space."""
        choices = np.flatnonzero(allowed) if allowed is not None else None
        strategy = int(rng.integers(self.n_strategies) if choices is None else choices[rng.integers(len(choices))])
        rule = self.config.space_choice
        if rule == "flat":
            name = FLAT
        elif rule == "random" or rng.random() < self.config.space_epsilon:
            name = self.names[int(rng.integers(len(self.names)))]
        elif rule == "proportional":
            name = self.names[self._proportional(rng)]
        else:
            values = np.array([abs(self.average[n]) for n in self.names])
            best = np.flatnonzero(values == values.max())
            name = self.names[int(best[rng.integers(len(best))])]
        return Choice(name, self.spaces[name].sample(rng), strategy, MODE)

    def _proportional(self, rng: np.random.Generator) -> int:
        """A space's index drawn with probability interest / Σ interest (uniformly while every interest is 0)."""
        cumulative = np.cumsum([abs(self.average[n]) for n in self.names])
        if cumulative[-1] <= 0:
            return int(rng.integers(len(self.names)))
        at = int(np.searchsorted(cumulative, rng.random() * cumulative[-1], side="right"))
        return min(at, len(self.names) - 1)          # a draw that rounds up to the total: the last space

    def observe(self, space: str, goal: np.ndarray, produced: np.ndarray) -> None:
        """Credit the goal with the produced outcome of ``space`` nearest it (``update``)."""
        reached = produced[int(np.argmin(self.spaces[space].distance(produced, goal)))].copy() if len(produced) \
            else None
        self.update(space, goal, reached)

    def update(self, space: str, goal: np.ndarray, reached: np.ndarray | None) -> float:
        """Credit a goal with the outcome of ``space`` the episode reached nearest it (None: none reached).

        Returns the progress ``c(g, s) − c(g, s′)`` (0 for a space's first goal, or when nothing was reached).
        """
        if reached is None:
            return 0.0
        goals, outcomes = self.goals[space], self.reached[space]
        progress = 0.0
        if goals.n:
            window = self.config.space_progress_window
            recent = goals.view()[-window:]
            nearest = int(np.argmin(np.linalg.norm(recent - goal, axis=1)))
            dim = goal.size
            progress = (np.linalg.norm(goal - outcomes.view()[-window:][nearest]) - np.linalg.norm(goal - reached)) \
                / dim
        rate = self.config.space_progress_rate
        self.average[space] = (1.0 - rate) * self.average[space] + rate * float(progress)
        goals.append(goal)
        outcomes.append(reached)
        return float(progress)

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Arrays and JSON values capturing this state exactly (for checkpoints)."""
        arrays = {f"{kind}_{name}": store[name].view().copy()
                  for kind, store in (("goals", self.goals), ("reached", self.reached)) for name in self.spaces}
        return arrays, {"average": dict(self.average)}

    def restore(self, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        """Load what ``state`` returned into a fresh instance."""
        for kind, store in (("goals", self.goals), ("reached", self.reached)):
            for name in self.spaces:
                store[name].extend(arrays[f"{kind}_{name}"])
        self.average = {name: float(meta["average"][name]) for name in self.spaces}
