"""Strategy level: the strategies, and the choice of goal and strategy by the three modes (SPEC §3).

A strategy is named ``"random"``, ``"autonomous"``, ``"mimic:<teacher>"`` or ``"emulate:<teacher>"``.
At each episode, with probabilities p1, p2, p3 [paper]:

- mode 1: σ uniform among the strategies, T_i uniform, τ uniform in T_i (minimal exploration);
- mode 2: a (region, σ) pair drawn with probability ∝ interest − min over all pairs, τ uniform in the region;
- mode 3: a pair as in mode 2, τ near the goal of lowest competence (largest γ₂) attempted there with σ.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .config import Config
    from .outcome import InterestMapping

KINDS = ("random", "autonomous", "mimic", "emulate")
SOCIAL = ("mimic", "emulate")


@dataclass(frozen=True)
class Strategy:
    """A parsed strategy name: its kind and, for social strategies, the teacher."""

    name: str
    kind: str
    teacher: str = ""

    @property
    def social(self) -> bool:
        """Whether it asks a teacher."""
        return self.kind in SOCIAL


def parse_strategy(name: object) -> Strategy:
    """``"mimic:placer"`` → Strategy("mimic:placer", "mimic", "placer"); ``ValueError`` for a bad name."""
    if not isinstance(name, str):
        raise ValueError(f"a strategy name is a string, got {name!r}")
    kind, sep, teacher = name.partition(":")
    if kind in ("random", "autonomous") and not sep:
        return Strategy(name, kind)
    if kind in SOCIAL and teacher and ":" not in teacher:
        return Strategy(name, kind, teacher)
    raise ValueError(f"unknown strategy {name!r}: valid names are 'random', 'autonomous', "
                     f"'mimic:<teacher>' and 'emulate:<teacher>'")


def default_strategies(teacher_names: list[str]) -> list[str]:
    """SGIM-ACTS's strategy set: autonomous, then mimicry and emulation of each teacher."""
    names = ["autonomous"]
    for teacher in teacher_names:
        names += [f"mimic:{teacher}", f"emulate:{teacher}"]
    return names


@dataclass(frozen=True)
class Choice:
    """What the strategy level decided for one episode (``region``: the region drawn; None in mode 1)."""

    space: str
    goal: np.ndarray
    strategy: int
    mode: int
    region: object = None


def select_goal_and_strategy(mapping: InterestMapping, n_strategies: int, config: Config,
                             rng: np.random.Generator) -> Choice:
    """Draw a mode, then a (region, strategy) pair and a goal in it (SPEC §3, "Selecting goal and strategy")."""
    u = rng.random()
    if u < config.p1:
        strategy = int(rng.integers(n_strategies))
        name = mapping.space_names[int(rng.integers(len(mapping.space_names)))]
        space = mapping.spaces[name]
        return Choice(name, space.sample(rng), strategy, 1)
    region, strategy = mapping.draw_pair(rng)
    if u < config.p1 + config.p2:
        return Choice(region.space, region.sample(rng), strategy, 2, region)
    worst = mapping.worst_goal(region, strategy)
    if worst is None:
        return Choice(region.space, region.sample(rng), strategy, 3, region)
    space = mapping.spaces[region.space]
    goal = np.clip(worst + rng.normal(0.0, config.mode3_spread * space.width), region.low, region.high)
    return Choice(region.space, goal, strategy, 3, region)
