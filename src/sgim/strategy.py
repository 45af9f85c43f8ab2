"""Strategy level: the choice of goal and strategy for each episode (SPEC §3).

``StrategyLevel`` is what the learner's loop asks: ``choose`` a goal, its outcome space and a strategy, then
``observe`` what the episode produced. SGIM-ACTS's rule is ``InterestChoice``: with probabilities p1, p2, p3
[paper],

- mode 1: σ uniform among the strategies, T_i uniform, τ uniform in T_i (minimal exploration);
- mode 2: a (region, σ) pair drawn with probability ∝ interest − min over all pairs, τ uniform in the region;
- mode 3: a pair as in mode 2, τ near the goal of lowest competence (largest γ₂) attempted there with σ.

The goal-exploration baselines' rules (``Config.space_choice``) are ``sgim.space_choice.SpaceChoice``. Strategy
names and their parsing live with the configuration (``sgim.config``), which names them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from .config import Config, Strategy, default_strategies, parse_strategy
from .outcome import InterestMapping

__all__ = ["Choice", "InterestChoice", "Strategy", "StrategyLevel", "default_strategies", "parse_strategy",
           "select_goal_and_strategy"]


@dataclass(frozen=True)
class Choice:
    """What the strategy level decided for one episode (``region``: the region drawn; None in mode 1)."""

    space: str
    goal: np.ndarray
    strategy: int
    mode: int
    region: object = None


class StrategyLevel(Protocol):
    """The strategy level's interface: a choice per episode, then what the episode produced."""

    def choose(self, rng: np.random.Generator, allowed: np.ndarray | None = None) -> Choice:
        """The goal, its outcome space and the strategy (an index into the learner's strategies) of an episode,
        among the strategies ``allowed`` marks (None: all)."""
        ...

    def observe(self, space: str, goal: np.ndarray, produced: np.ndarray) -> None:
        """After the episode: the outcomes of ``space`` it produced (rows, possibly none) for ``goal``."""
        ...

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Arrays and JSON values capturing the level's own state (for checkpoints)."""
        ...

    def restore(self, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        """Load what ``state`` returned into a fresh instance."""
        ...


def select_goal_and_strategy(mapping: InterestMapping, n_strategies: int, config: Config,
                             rng: np.random.Generator, allowed: np.ndarray | None = None) -> Choice:
    """Draw a mode, then a (region, strategy) pair and a goal in it (SPEC §3, "Selecting goal and strategy"),
    among the strategies ``allowed`` marks (None: all)."""
    u = rng.random()
    if u < config.p1:
        choices = np.flatnonzero(allowed) if allowed is not None else None
        strategy = int(rng.integers(n_strategies) if choices is None else choices[rng.integers(len(choices))])
        name = mapping.space_names[int(rng.integers(len(mapping.space_names)))]
        space = mapping.spaces[name]
        return Choice(name, space.sample(rng), strategy, 1)
    region, strategy = mapping.draw_pair(rng, allowed)
    if u < config.p1 + config.p2:
        return Choice(region.space, region.sample(rng), strategy, 2, region)
    worst = mapping.worst_goal(region, strategy)
    if worst is None:
        return Choice(region.space, region.sample(rng), strategy, 3, region)
    space = mapping.spaces[region.space]
    goal = region.clip(worst + rng.normal(0.0, config.mode3_spread * space.width))
    return Choice(region.space, goal, strategy, 3, region)


class InterestChoice:
    """SGIM-ACTS's strategy level: the three modes over the interest mapping (which the outcome level updates)."""

    def __init__(self, mapping: InterestMapping, n_strategies: int, config: Config):
        self.mapping, self.n_strategies, self.config = mapping, n_strategies, config

    def choose(self, rng: np.random.Generator, allowed: np.ndarray | None = None) -> Choice:
        """``select_goal_and_strategy`` on the mapping."""
        return select_goal_and_strategy(self.mapping, self.n_strategies, self.config, rng, allowed)

    def observe(self, space: str, goal: np.ndarray, produced: np.ndarray) -> None:
        """Nothing: the interest mapping, not this level, learns from the episode's progress."""

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """No state of its own."""
        return {}, {}

    def restore(self, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        """No state of its own."""
