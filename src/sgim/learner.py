"""SGIMACTS: the learner, whose main loop reads line by line like SPEC §3.

    regions ← one root region per T_i; memory ← ∅
    while movements < budget:
        τg, σ, mode ← select_goal_and_strategy(regions)            # strategy level  (strategy.py)
        if σ is social: ζd, τd ← teacher.demonstrate(...); θd ← correspondence(ζd)
                        (a teacher may decline: the episode is then autonomous, see ``episode``)
        if σ is emulate: τg ← τd
        γ1, γ2 ← episode of nbA movements for τg with σ            # policy level    (policy/)
        prog ← progress(γ1, γ2)
        update_interest_mapping(regions, τg, σ, prog, γ2)           # outcome level   (outcome.py)

Every baseline is this learner with another strategy list: ``["random"]`` is random motor babbling,
``["autonomous"]`` is SAGG-RIAC, ``["mimic:placer"]`` mimics one teacher with interest-driven goals.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .config import Config, ConfigError
from .environment import CheckedEnvironment
from .flat import FlatOutcomes
from .outcome import InterestMapping, progress
from .policy.exploration import PolicyLevel
from .policy.memory import Memory
from .space_choice import SpaceChoice
from .strategy import Choice, Strategy, default_strategies, parse_strategy, select_goal_and_strategy
from .teachers.teacher import Teacher

if TYPE_CHECKING:
    import pandas as pd

SeedLike = int | np.random.SeedSequence | np.random.Generator | None


def condition_name(strategies: Sequence[str], teacher_names: Sequence[str] = ()) -> str:
    """The paper's name of a strategy list: 'random', 'sagg-riac', 'mimic:<t>', 'sgim-acts', ..."""
    names = list(strategies)
    if names == ["random"]:
        return "random"
    if names == ["autonomous"]:
        return "sagg-riac"
    if len(names) == 1:
        return names[0]
    if teacher_names and sorted(names) == sorted(default_strategies(list(teacher_names))):
        return "sgim-acts"
    return "+".join(names)


class SGIMACTS:
    """Socially Guided Intrinsic Motivation with Active Choice of Teacher and Strategy.

    Args:
        env: any object following ``sgim.Environment``.
        teachers: ``sgim.Teacher``s the social strategies may ask (by name).
        config: ``sgim.Config``; its ``strategies`` (None: autonomous + mimic/emulate of every teacher).
        seed: int, ``np.random.SeedSequence`` or ``Generator``; every random draw comes from it.
        condition: the name written in the records (default: derived from the strategies).
        seed_label: the ``seed`` written in the records (default: ``seed`` when it is an int, else -1).
    """

    def __init__(self, env: Any, teachers: Sequence[Teacher] = (), config: Config | None = None,
                 seed: SeedLike = 0, condition: str | None = None, seed_label: int | None = None):
        self.config = config if config is not None else Config()
        if not isinstance(self.config, Config):
            raise TypeError(f"config must be a sgim.Config, got {type(self.config).__name__}")
        self.env = CheckedEnvironment(FlatOutcomes(env) if self.config.space_choice == "flat" else env)
        self.teachers = self._check_teachers(teachers)
        names = list(self.config.strategies or default_strategies(list(self.teachers)))
        self.strategies: list[Strategy] = [parse_strategy(name) for name in names]
        for strategy in self.strategies:
            if strategy.social and strategy.teacher not in self.teachers:
                raise ConfigError("strategies", strategy.name,
                                  f"a teacher among {sorted(self.teachers) or 'none (no teachers were given)'}")
            if strategy.social and self.config.space_choice == "flat":
                raise ConfigError("space_choice", "flat", "no social strategy (a teacher does not demonstrate in "
                                  "the flat space)")
        self.rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.condition = condition or condition_name(names, list(self.teachers))
        self.seed_label = seed_label if seed_label is not None else (seed if isinstance(seed, int) else -1)
        spaces = self.env.outcome_spaces
        self.memory = Memory(self.env.policy_space.dim, spaces)
        self.mapping = InterestMapping(spaces, [self.kappa(s) for s in self.strategies], self.config)
        self.policy = PolicyLevel(self.env, self.memory, self.config, self.rng)
        self.space_level = SpaceChoice(spaces, self.config) if self.config.space_choice != "interest" else None
        self.goal_dim = max(space.dim for space in spaces.values())
        self.movements = 0
        self._records: dict[str, list] = {name: [] for name in self.record_columns()}

    def _check_teachers(self, teachers: Sequence[Teacher]) -> dict[str, Teacher]:
        if isinstance(teachers, Teacher):
            teachers = [teachers]
        found: dict[str, Teacher] = {}
        for teacher in teachers:
            if not isinstance(teacher, Teacher):
                raise TypeError(f"teachers must be sgim.Teacher objects, got {type(teacher).__name__}")
            if teacher.name in found:
                raise ValueError(f"two teachers are named {teacher.name!r}; teacher names must be unique")
            teacher.check_policies(teacher.policies, self.env.policy_space)
            unknown = sorted(set(teacher.outcome_spaces) - set(self.env.outcome_spaces))
            if unknown:
                raise ValueError(f"teacher {teacher.name} knows outcome spaces {unknown} that environment "
                                 f"{self.env.name} does not have ({sorted(self.env.outcome_spaces)})")
            found[teacher.name] = teacher
        return found

    def kappa(self, strategy: Strategy) -> float:
        """The cost κ of a strategy: its teacher's own ``kappa`` when it has one, else the config's for its kind."""
        own = getattr(self.teachers[strategy.teacher], "kappa", None) if strategy.social else None
        return float(own) if own is not None else self.config.kappa(strategy.kind)

    def record_columns(self) -> list[str]:
        """The columns of ``history`` (SPEC §6), plus two of ours.

        ``outcome_space`` and ``goal_*`` describe the goal the episode worked on and was credited for (for
        emulation, the demonstrated outcome τd); ``selected_space`` is the type the strategy level chose
        (they differ only when emulation returned an outcome of another type); ``nonfinite`` counts the
        outcomes dropped because the environment returned NaN or inf. An episode whose teacher declined
        (``demonstrate`` returned None) is recorded with strategy ``autonomous`` and the teacher asked (leaf −1
        when the learner has no autonomous strategy to credit).
        """
        goals = [f"goal_{j}" for j in range(self.goal_dim)]
        return ["condition", "seed", "episode", "movements", "strategy", "teacher", "outcome_space", "mode",
                *goals, "gamma1", "gamma2", "progress", "leaf", "selected_space", "nonfinite"]

    # -- the main loop -----------------------------------------------------------------------------------

    def run(self, n: int, callback: Callable[[SGIMACTS], Any] | None = None) -> SGIMACTS:
        """Spend exactly ``n`` more movements (the last episode is shortened if needed).

        ``callback(learner)`` is called after every episode. Calling ``run`` again continues learning;
        ``run(a); run(b)`` equals ``run(a + b)`` when ``a`` is a multiple of ``nb_actions``.
        """
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 0:
            raise ValueError(f"run(n) needs a number of movements n >= 0, got {n!r}")
        budget = self.movements + int(n)
        while self.movements < budget:
            self.episode(budget - self.movements)
            if callback is not None:
                callback(self)
        return self

    def episode(self, budget: int | None = None) -> None:
        """One episode: choose goal and strategy, explore for up to nbA movements, update the interest."""
        c = self.config
        n = min(c.nb_actions, budget) if budget is not None else c.nb_actions
        if self.space_level is None:
            choice = select_goal_and_strategy(self.mapping, len(self.strategies), c, self.rng)
        else:
            choice = self.space_level.choose(len(self.strategies), self.rng)
        strategy = self.strategies[choice.strategy]
        space, goal = choice.space, choice.goal
        credit: int | None = choice.strategy
        if strategy.social:
            asked = strategy.teacher
            demo = self.teachers[asked].demonstrate(space, goal, self.rng)
            if demo is None:
                # No demonstration (a person declined or did not answer in time): explore autonomously, and
                # credit the autonomous strategy, not the teacher's, with what that exploration achieved.
                strategy = Strategy("autonomous", "autonomous", asked)
                credit = next((i for i, s in enumerate(self.strategies) if s.kind == "autonomous"), None)
            else:
                perceived = self.env.policy_space.clip(demo.perceived)
                if strategy.kind == "emulate":
                    space, goal = demo.space, demo.outcome.copy()
        dropped, produced = self.env.nonfinite, self.memory.count(space)
        if strategy.kind == "mimic":
            gamma1, gamma2 = self.policy.mimic(space, goal, perceived, n)
        elif strategy.kind == "random":
            gamma1, gamma2 = self.policy.random(space, goal, n)
        else:
            gamma1, gamma2 = self.policy.goal_directed(space, goal, n)
        self.movements += n
        if self.space_level is not None:
            self.space_level.update(space, goal, self._reached(space, goal, produced))
        prog = progress(gamma1, gamma2, n, c.alpha_p, c.progress)
        leaf = -1 if credit is None else self.mapping.update(space, credit, goal, gamma2, prog, self.rng).id
        self._record(strategy, space, choice, goal, gamma1, gamma2, prog, leaf, self.env.nonfinite - dropped)

    def _reached(self, space: str, goal: np.ndarray, produced: int) -> np.ndarray | None:
        """The outcome of ``space`` nearest ``goal`` among those stored since the count was ``produced``."""
        index = self.memory.index[space]
        if len(index) == produced:
            return None
        outcomes = index.points.view()[produced:]
        return outcomes[int(np.argmin(self.env.outcome_spaces[space].distance(outcomes, goal)))].copy()

    def _record(self, strategy: Strategy, space: str, choice: Choice, goal: np.ndarray, gamma1: float,
                gamma2: float, prog: float, leaf: int, nonfinite: int) -> None:
        r = self._records
        r["condition"].append(self.condition)
        r["seed"].append(self.seed_label)
        r["episode"].append(len(r["episode"]))
        r["movements"].append(self.movements)
        r["strategy"].append(strategy.name)
        r["teacher"].append(strategy.teacher)
        r["outcome_space"].append(space)
        r["mode"].append(choice.mode)
        for j in range(self.goal_dim):
            r[f"goal_{j}"].append(float(goal[j]) if j < goal.size else np.nan)
        r["gamma1"].append(gamma1)
        r["gamma2"].append(gamma2)
        r["progress"].append(prog)
        r["leaf"].append(leaf)
        r["selected_space"].append(choice.space)
        r["nonfinite"].append(nonfinite)

    # -- using what was learned --------------------------------------------------------------------------

    def infer(self, space: str, goal: np.ndarray) -> np.ndarray:
        """L⁻¹(goal): the policy the learner uses for ``goal`` in ``space`` (no movement is spent).

        Raises ``LookupError`` while no movement has produced an outcome of that type.
        """
        if space not in self.env.outcome_spaces:
            raise ValueError(f"unknown outcome space {space!r}; known: {sorted(self.env.outcome_spaces)}")
        goal = np.asarray(goal, dtype=float).reshape(-1)
        if goal.shape != (self.env.outcome_spaces[space].dim,):
            raise ValueError(f"a {space!r} goal has {self.env.outcome_spaces[space].dim} values, got {goal.size}")
        policies, known = self.policy.infer(space, goal[None, :])
        if not known[0]:
            raise LookupError(f"no movement has produced a {space!r} outcome yet: L⁻¹ is undefined")
        return policies[0]

    @property
    def episodes(self) -> int:
        """Episodes run so far."""
        return len(self._records["episode"])

    @property
    def history(self) -> pd.DataFrame:
        """Per-episode records (SPEC §6) as a DataFrame."""
        import pandas as pd  # here, not at import: `import sgim` stays light

        frame = pd.DataFrame(self._records, columns=self.record_columns())
        return frame.astype({"seed": "int64", "episode": "int64", "movements": "int64", "mode": "int64",
                             "leaf": "int64", "nonfinite": "int64"})

    def __repr__(self) -> str:
        return (f"SGIMACTS({self.condition!r}, strategies={[s.name for s in self.strategies]}, "
                f"movements={self.movements})")
