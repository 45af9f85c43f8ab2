"""SGIMACTS: the learner, whose main loop reads line by line like SPEC §3.

    regions ← one root region per T_i; memory ← ∅
    while movements < budget:
        τg, σ, mode ← select_goal_and_strategy(regions)            # strategy level  (strategy.py)
        if σ is social: ζd, τd ← teacher.demonstrate(...); θd ← correspondence(ζd)
                        (a teacher may give none: the episode is then autonomous, see ``episode``)
        if σ is emulate: τg ← τd
        γ1, γ2 ← episode of nbA movements for τg with σ            # policy level    (policy/)
        prog ← progress(γ1, γ2)
        update_interest_mapping(regions, τg, σ, prog, γ2)           # outcome level   (outcome/)

Requests to teachers are booked (``requests.py``): a teacher's budget and spacing decide whether its strategies
may be chosen, and the requests it leaves unanswered raise its cost.

Every baseline is this learner with another strategy list: ``["random"]`` is random motor babbling,
``["autonomous"]`` is SAGG-RIAC, ``["mimic:placer"]`` mimics one teacher with interest-driven goals.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .checks import number
from .config import Config, ConfigError, Strategy, check_flat, check_policy_level, default_strategies, parse_strategy
from .environment import CheckedEnvironment
from .flat import FlatOutcomes
from .history import History
from .imgep import IMGEP
from .outcome import InterestMapping, progress
from .policy.level import PolicyLevel
from .policy.memory import Memory
from .requests import Requests
from .space_choice import SpaceChoice
from .strategy import Choice, InterestChoice, StrategyLevel
from .teacher import Demonstration, Demonstrator, check_demonstration, check_teacher

if TYPE_CHECKING:
    import pandas as pd

SeedLike = int | np.random.SeedSequence | np.random.Generator | None
AUTONOMOUS = Strategy("autonomous", "autonomous")
MIN_AVAILABILITY = 1e-9  # a teacher's cost is divided by its availability, which only tends to 0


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
        teachers: the teachers the social strategies may ask (by name): ``sgim.Teacher`` or any
            ``sgim.Demonstrator``.
        config: ``sgim.Config``; its ``strategies`` (None: autonomous + mimic/emulate of every teacher).
        seed: int, ``np.random.SeedSequence`` or ``Generator``; every random draw comes from it.
        condition: the name written in the records (default: derived from the strategies).
        seed_label: the ``seed`` written in the records (default: ``seed`` when it is an int, else -1).
    """

    def __init__(self, env: Any, teachers: Sequence[Demonstrator] = (), config: Config | None = None,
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
        check_flat(self.config.space_choice, names)
        self.rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.condition = condition or condition_name(names, list(self.teachers))
        self.seed_label = seed_label if seed_label is not None else (seed if isinstance(seed, int) else -1)
        spaces = self.env.outcome_spaces
        self.memory = Memory(self.env.policy_space.dim, spaces)
        self.mapping = InterestMapping(spaces, [self.kappa(s) for s in self.strategies], self.config)
        self.policy = PolicyLevel(self.env, self.memory, self.config, self.rng)
        self.strategy_level: StrategyLevel = (
            InterestChoice(self.mapping, len(self.strategies), self.config) if self.config.space_choice == "interest"
            else SpaceChoice(spaces, self.config, len(self.strategies)))
        self.movements = 0
        self.records = History(max(space.dim for space in spaces.values()))
        self.requests = Requests(self.teachers, self.config.delta)
        self._autonomous = next((i for i, s in enumerate(self.strategies) if s.kind == "autonomous"), None)
        # the published goal-exploration algorithm's decisions instead of SGIM-ACTS's episodes (sgim.imgep)
        check_policy_level(self.config.policy_level, self.config.space_choice, names)
        self.imgep = IMGEP(self.env, self.memory, self.strategy_level, self.config, self.rng, names == ["random"],
                           getattr(env, "trajectory_samples", None)) if self.config.policy_level == "imgep" else None

    def _check_teachers(self, teachers: Sequence[Demonstrator]) -> dict[str, Demonstrator]:
        if isinstance(teachers, Demonstrator):
            teachers = [teachers]
        found: dict[str, Demonstrator] = {}
        for teacher in teachers:
            check_teacher(teacher, self.env.policy_space, self.env.outcome_spaces, self.env.name)
            if teacher.name in found:
                raise ValueError(f"two teachers are named {teacher.name!r}; teacher names must be unique")
            found[teacher.name] = teacher
        return found

    def kappa(self, strategy: Strategy) -> float:
        """The cost κ of a strategy: its teacher's own ``kappa`` when it has one, else the config's for its kind."""
        own = getattr(self.teachers[strategy.teacher], "kappa", None) if strategy.social else None
        return float(own) if own is not None else self.config.kappa(strategy.kind)

    def record_columns(self) -> list[str]:
        """The columns of ``history`` (SPEC §6, plus two of ours: see ``sgim.history``)."""
        return list(self.records.columns)

    # -- the main loop -----------------------------------------------------------------------------------

    def run(self, n: int, callback: Callable[[SGIMACTS], Any] | None = None) -> SGIMACTS:
        """Spend exactly ``n`` more movements (the last episode is shortened if needed).

        ``callback(learner)`` is called after every episode. Calling ``run`` again continues learning;
        ``run(a); run(b)`` equals ``run(a + b)`` when ``a`` is a multiple of ``nb_actions``.
        """
        budget = self.movements + number(n, "run(n): the number of movements n", low=0, integer=True)
        while self.movements < budget:
            self.episode(budget - self.movements)
            if callback is not None:
                callback(self)
        return self

    def episode(self, budget: int | None = None) -> None:
        """One episode (SPEC §3): choose goal and strategy, ask the teacher, explore for up to nbA movements,
        credit the progress to the interest mapping."""
        if self.imgep is not None:
            self._imgep_decision(budget)
            return
        c = self.config
        n = min(c.nb_actions, budget) if budget is not None else c.nb_actions
        allowed = self.requests.allowed(self.strategies, self.movements)
        blocked = allowed is not None and not allowed.any()       # every strategy asks a teacher who is not available
        choice = self.strategy_level.choose(self.rng, None if blocked else allowed)
        chosen = self.strategies[choice.strategy]
        space, goal, explorer, perceived, request = choice.space, choice.goal, chosen, None, ""
        if chosen.social:
            demo, request = (None, "not asked") if blocked else self._ask(chosen.teacher, space, goal)
            if demo is None:                     # no demonstration: the episode explores on its own
                explorer = AUTONOMOUS
            else:
                perceived = self.env.policy_space.clip(demo.perceived)
                if chosen.kind == "emulate":
                    space, goal = demo.space, demo.outcome.copy()
        dropped, produced = self.env.dropped, self.memory.count(space)
        if explorer.kind == "mimic":
            gamma1, gamma2 = self.policy.mimic(space, goal, perceived, n)
        elif explorer.kind == "random":
            gamma1, gamma2 = self.policy.random(space, goal, n)
        else:
            gamma1, gamma2 = self.policy.goal_directed(space, goal, n)
        self.movements += n
        self.strategy_level.observe(space, goal, self.memory.produced_since(space, produced))
        prog = progress(gamma1, gamma2, n, c.alpha_p, c.progress)
        leaf = self._credit(choice, explorer is chosen, request, space, goal, gamma2, prog)
        self.records.add(self.condition, self.seed_label, self.movements, chosen.name, chosen.teacher, request,
                         space, choice.mode, goal, gamma1, gamma2, prog, leaf, choice.space, self.env.dropped - dropped)

    def _imgep_decision(self, budget: int | None) -> None:
        """IMGEP decisions (or the rest of one), one row each as it ends: see ``sgim.imgep`` and ``sgim.history``."""
        spent, decisions = self.imgep.decide(budget)
        for d in decisions:
            self.records.add(self.condition, self.seed_label, self.movements + d.end, d.strategy, "", "", d.space, 0,
                             d.goal, d.gamma1, d.gamma2, d.progress, -1, d.space, d.dropped)
        self.movements += spent

    def _ask(self, teacher: str, space: str, goal: np.ndarray) -> tuple[Demonstration | None, str]:
        """The teacher's demonstration for ``goal`` (checked) and the request's outcome; the request is booked, and
        the teacher's availability sets the cost of its strategies (``sgim.requests``)."""
        answer = check_demonstration(teacher, self.teachers[teacher].demonstrate(space, goal, self.rng),
                                     self.env.policy_space, self.env.outcome_spaces)
        outcome = "answered" if isinstance(answer, Demonstration) else answer.reason
        availability = max(self.requests.record(teacher, outcome, self.movements), MIN_AVAILABILITY)
        for i, strategy in enumerate(self.strategies):
            if strategy.teacher == teacher:
                self.mapping.set_kappa(i, self.kappa(strategy) / availability)
        return (answer if outcome == "answered" else None), outcome

    def _credit(self, choice: Choice, as_chosen: bool, request: str, space: str, goal: np.ndarray, gamma2: float,
                prog: float) -> int:
        """Credit the episode (SPEC's update_interest_mapping); return the leaf credited with its progress.

        The goal worked on (τg, or τd for emulation) is credited with the progress to the strategy whose movements
        ran: the chosen one, or ``autonomous`` (when the learner has it) after a request that brought no
        demonstration. When that leaves the chosen (leaf, strategy) pair without credit for its own goal — an
        emulation whose τd fell in another leaf, a request left unanswered — the pair is credited with zero
        progress for τg: choosing that strategy there brought none there (docs/decisions/engine.md).
        """
        credited = choice.strategy if as_chosen else self._autonomous
        chosen_leaf = self.mapping.leaf(choice.space, choice.strategy, choice.goal)
        leaf = same = None
        if credited is not None:
            same = credited == choice.strategy and self.mapping.leaf(space, credited, goal) is chosen_leaf
            leaf = self.mapping.update(space, credited, goal, gamma2, prog, self.rng).id
        if not same and request not in ("stopped", "not asked"):
            gamma = gamma2 if space == choice.space and np.array_equal(goal, choice.goal) else \
                self.policy.competence(choice.space, choice.goal)
            zero = self.mapping.update(choice.space, choice.strategy, choice.goal, gamma, 0.0, self.rng).id
            leaf = zero if leaf is None else leaf
        return -1 if leaf is None else leaf

    # -- using what was learned --------------------------------------------------------------------------

    def infer(self, space: str, goal: np.ndarray) -> np.ndarray:
        """L⁻¹(goal): the policy the learner uses for ``goal`` in ``space`` (no movement is spent).

        Raises ``LookupError`` while no movement has produced an outcome of that type, ``ValueError`` for an
        unknown space or a goal of the wrong size or not finite.
        """
        if space not in self.env.outcome_spaces:
            raise ValueError(f"unknown outcome space {space!r}; known: {sorted(self.env.outcome_spaces)}")
        goal = np.asarray(goal, dtype=float).reshape(-1)
        if goal.shape != (self.env.outcome_spaces[space].dim,):
            raise ValueError(f"a {space!r} goal has {self.env.outcome_spaces[space].dim} values, got {goal.size}")
        if not np.all(np.isfinite(goal)):
            raise ValueError(f"a {space!r} goal must be finite, got {goal.tolist()}")
        policies, known = self.policy.infer(space, goal[None, :])
        if not known[0]:
            raise LookupError(f"no movement has produced a {space!r} outcome yet: L⁻¹ is undefined")
        return policies[0]

    @property
    def episodes(self) -> int:
        """Episodes run so far."""
        return len(self.records)

    @property
    def history(self) -> pd.DataFrame:
        """Per-episode records (SPEC §6) as a DataFrame."""
        return self.records.frame()

    # -- checkpoints ------------------------------------------------------------------------------------------

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """(arrays, meta) capturing the learner exactly: each level's own state, the records, the movement count
        and the random generator. Saved with ``np.savez`` and JSON (never pickle) by ``sgim.experiment``."""
        arrays: dict[str, np.ndarray] = {}
        meta: dict[str, Any] = {"condition": self.condition, "seed_label": self.seed_label,
                                "movements": self.movements, "strategies": [s.name for s in self.strategies],
                                "rng": self.rng.bit_generator.state, "env": self.env.state()}
        for part, level in self._levels():
            part_arrays, meta[part] = level.state()
            arrays.update({f"{part}_{k}": v for k, v in part_arrays.items()})
        return arrays, meta

    def _levels(self) -> tuple[tuple[str, Any], ...]:
        """What saves and restores itself, under the name its arrays are prefixed with."""
        imgep = (("imgep", self.imgep),) if self.imgep is not None else ()
        return (("memory", self.memory), *imgep, ("mapping", self.mapping), ("strategy_level", self.strategy_level),
                ("record", self.records), ("requests", self.requests))

    def restore(self, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> SGIMACTS:
        """Load what ``state`` returned into this freshly built learner (same environment, teachers and config)."""
        if [s.name for s in self.strategies] != meta["strategies"]:
            raise ValueError("the checkpoint was made by a learner with other strategies")
        self.condition, self.seed_label, self.movements = meta["condition"], meta["seed_label"], meta["movements"]
        self.rng.bit_generator.state = meta["rng"]
        self.env.restore(meta["env"])
        for part, level in self._levels():
            prefix = f"{part}_"
            level.restore({k[len(prefix):]: v for k, v in arrays.items() if k.startswith(prefix)}, meta[part])
        return self

    def __repr__(self) -> str:
        return (f"SGIMACTS({self.condition!r}, strategies={[s.name for s in self.strategies]}, "
                f"movements={self.movements})")
