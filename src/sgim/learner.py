"""SGIMACTS: the learner, whose main loop reads line by line like SPEC §3.

    regions ← one root region per T_i; memory ← ∅
    while movements < budget:
        τg, σ, mode ← select_goal_and_strategy(regions)            # strategy level  (strategy.py)
        if σ is social: ζd, τd ← teacher.demonstrate(...); θd ← correspondence(ζd)
                        (a teacher may give none: the episode is then autonomous, see ``episode``)
        if σ is emulate: τg ← τd
        γ1, γ2 ← episode of nbA movements for τg with σ            # policy level    (policy/)
                 (σ procedural: through procedures, pairs of sub-goals)    #    procedures (procedures/)
        prog ← progress(γ1, γ2)
        update_interest_mapping(regions, τg, σ, prog, γ2)           # outcome level   (outcome/)

Requests to teachers are booked (``requests.py``): a teacher's budget and spacing decide whether its strategies
may be chosen, and the requests it leaves unanswered raise its cost.

Every baseline is this learner with another strategy list: ``["random"]`` is random motor babbling,
``["autonomous"]`` is SAGG-RIAC, ``["mimic:placer"]`` mimics one teacher with interest-driven goals.

On an environment that executes sequences (``max_length`` > 1) the policies are sequences of primitives
(``policy/sequences.py``) and two more strategies execute procedures (``procedures/``): ``autonomous-procedures``
and ``procedure:<teacher>``, a procedural teacher's decomposition (SGIM-PB; ``["autonomous",
"autonomous-procedures"]`` is IM-PB). A movement is always one primitive.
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
from .policy.sequences import SequenceLevel, SequenceMemory
from .procedures import ProceduralMemory, ProcedureLevel
from .requests import Requests
from .space_choice import SpaceChoice
from .strategy import Choice, InterestChoice, StrategyLevel
from .teacher import (
    Decomposer,
    Demonstration,
    Demonstrator,
    Procedure,
    check_demonstration,
    check_procedure,
    check_teacher,
    is_procedural,
)

if TYPE_CHECKING:
    import pandas as pd

SeedLike = int | np.random.SeedSequence | np.random.Generator | None
AUTONOMOUS = Strategy("autonomous", "autonomous")
MIN_AVAILABILITY = 1e-9  # a teacher's cost is divided by its availability, which only tends to 0


def condition_name(strategies: Sequence[str], teacher_names: Sequence[str] = (),
                   procedural: Sequence[str] = ()) -> str:
    """The papers' name of a strategy list: 'random', 'sagg-riac', 'mimic:<t>', 'sgim-acts', 'im-pb', 'sgim-pb', ...
    (``procedural``: the names among ``teacher_names`` of procedural teachers)."""
    names = list(strategies)
    if names == ["random"]:
        return "random"
    if names == ["autonomous"]:
        return "sagg-riac"
    if len(names) == 1:
        return names[0]
    if sorted(names) == ["autonomous", "autonomous-procedures"]:
        return "im-pb"
    policy_teachers = [t for t in teacher_names if t not in procedural]
    if policy_teachers and sorted(names) == sorted(default_strategies(policy_teachers)):
        return "sgim-acts"
    if sorted(names) == sorted(default_strategies(list(teacher_names), list(procedural))):
        return "sgim-pb"
    return "+".join(names)


class SGIMACTS:
    """Socially Guided Intrinsic Motivation with Active Choice of Teacher and Strategy.

    Args:
        env: any object following ``sgim.Environment``.
        teachers: the teachers the social strategies may ask (by name): ``sgim.Teacher`` or any
            ``sgim.Demonstrator``, and procedural teachers (``sgim.Decomposer``) for ``procedure:<teacher>``.
        config: ``sgim.Config``; its ``strategies`` (None: autonomous + mimic/emulate of every teacher, and with
            procedural teachers and sequences autonomous-procedures + procedure:<teacher> of each).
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
        self.max_length = self._max_length()
        procedural = [name for name, t in self.teachers.items() if is_procedural(t)]
        names = list(self.config.strategies or default_strategies(
            [t for t in self.teachers if t not in procedural], procedural if self.max_length > 1 else None))
        self.strategies: list[Strategy] = [self._check_strategy(parse_strategy(name)) for name in names]
        check_flat(self.config.space_choice, names)
        self.rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.condition = condition or condition_name(names, list(self.teachers), procedural)
        self.seed_label = seed_label if seed_label is not None else (seed if isinstance(seed, int) else -1)
        spaces = self.env.outcome_spaces
        self.sequences = self.env.max_length > 1          # the environment executes sequences: policies are sequences
        if self.sequences:
            self.memory = SequenceMemory(self.env.policy_space.dim, spaces, self.max_length)
            self.policy = SequenceLevel(self.env, self.memory, self.config, self.rng)
        else:
            self.memory = Memory(self.env.policy_space.dim, spaces)
            self.policy = PolicyLevel(self.env, self.memory, self.config, self.rng)
        self.procedures = ProcedureLevel(self.policy, ProceduralMemory(spaces), self.config, self.rng) \
            if any(s.procedural for s in self.strategies) else None
        self.mapping = InterestMapping(spaces, [self.kappa(s) for s in self.strategies], self.config)
        self.strategy_level: StrategyLevel = (
            InterestChoice(self.mapping, len(self.strategies), self.config) if self.config.space_choice == "interest"
            else SpaceChoice(spaces, self.config, len(self.strategies)))
        self.movements = 0
        self.records = History(max(space.dim for space in spaces.values()), self.sequences)
        self.requests = Requests(self.teachers, self.config.delta)
        self._autonomous = next((i for i, s in enumerate(self.strategies) if s.kind == "autonomous"), None)
        # the published goal-exploration algorithm's decisions instead of SGIM-ACTS's episodes (sgim.imgep)
        check_policy_level(self.config.policy_level, self.config.space_choice, names)
        self.imgep = IMGEP(self.env, self.memory, self.strategy_level, self.config, self.rng, names == ["random"],
                           getattr(env, "trajectory_samples", None)) if self.config.policy_level == "imgep" else None

    def _max_length(self) -> int:
        """The longest sequence this learner executes: ``Config.max_length``, at most the environment's."""
        own, env = self.config.max_length, self.env.max_length
        if own is not None and own > env:
            raise ConfigError("max_length", own, f"at most environment {self.env.name}'s max_length ({env})")
        return env if own is None else own

    def _check_strategy(self, strategy: Strategy) -> Strategy:
        """``ConfigError`` for a strategy this learner cannot run: an unknown teacher, a teacher of the other kind
        (demonstrations for mimicry and emulation, decompositions for procedures), procedures without sequences."""
        if strategy.procedural and self.max_length < 2:
            raise ConfigError("strategies", strategy.name,
                              f"strategies without procedures: {strategy.name} needs sequences of at least 2 "
                              f"primitives (environment {self.env.name}'s max_length is {self.env.max_length}, the "
                              f"learner's {self.max_length})")
        if strategy.social:
            teacher = self.teachers.get(strategy.teacher)
            if teacher is None:
                raise ConfigError("strategies", strategy.name,
                                  f"a teacher among {sorted(self.teachers) or 'none (no teachers were given)'}")
            if (strategy.kind == "procedure") != is_procedural(teacher):
                kind = "a procedural teacher (it decomposes)" if is_procedural(teacher) else \
                    "a teacher who demonstrates"
                use = f"procedure:{strategy.teacher}" if is_procedural(teacher) else \
                    f"mimic:{strategy.teacher} or emulate:{strategy.teacher}"
                raise ConfigError("strategies", strategy.name, f"{use}: {strategy.teacher} is {kind}")
        return strategy

    def _check_teachers(self, teachers: Sequence[Demonstrator | Decomposer]) -> dict[str, Demonstrator | Decomposer]:
        if isinstance(teachers, Demonstrator | Decomposer):
            teachers = [teachers]
        found: dict[str, Demonstrator | Decomposer] = {}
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
        space, goal, explorer, perceived, procedure, request = choice.space, choice.goal, chosen, None, None, ""
        if chosen.social:
            answer, request = (None, "not asked") if blocked else self._ask(chosen, space, goal)
            if answer is None:                   # no demonstration: the episode explores on its own
                explorer = AUTONOMOUS
            elif isinstance(answer, Procedure):
                procedure = answer
            else:
                perceived = self.env.policy_space.clip(answer.perceived)
                if chosen.kind == "emulate":
                    space, goal = answer.space, answer.outcome.copy()
        dropped, produced = self.env.dropped, self.memory.count(space)
        if explorer.procedural:
            gamma1, gamma2 = self.procedures.episode(space, goal, procedure, n)
        elif explorer.kind == "mimic":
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
                         space, choice.mode, goal, gamma1, gamma2, prog, leaf, choice.space, self.env.dropped - dropped,
                         self.policy.used if self.sequences else None)

    def _imgep_decision(self, budget: int | None) -> None:
        """IMGEP decisions (or the rest of one), one row each as it ends: see ``sgim.imgep`` and ``sgim.history``."""
        spent, decisions = self.imgep.decide(budget)
        for d in decisions:
            self.records.add(self.condition, self.seed_label, self.movements + d.end, d.strategy, "", "", d.space, 0,
                             d.goal, d.gamma1, d.gamma2, d.progress, -1, d.space, d.dropped)
        self.movements += spent

    def _ask(self, strategy: Strategy, space: str, goal: np.ndarray) -> tuple[Demonstration | Procedure | None, str]:
        """The teacher's demonstration (a procedural teacher's procedure) for ``goal``, checked, and the request's
        outcome; the request is booked, and the teacher's availability sets the cost of its strategies
        (``sgim.requests``)."""
        teacher, asked = strategy.teacher, self.teachers[strategy.teacher]
        if strategy.kind == "procedure":
            answer = check_procedure(teacher, asked.decompose(space, goal, self.rng), self.env.outcome_spaces)
        else:
            answer = check_demonstration(teacher, asked.demonstrate(space, goal, self.rng), self.env.policy_space,
                                         self.env.outcome_spaces, self.max_length)
        outcome = "answered" if isinstance(answer, Demonstration | Procedure) else answer.reason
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
        """L⁻¹(goal): the policy the learner uses for ``goal`` in ``space`` (no movement is spent); for an
        environment that executes sequences, a sequence of shape (L, dim).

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
        procedures = (("procedures", self.procedures.memory),) if self.procedures is not None else ()
        imgep = (("imgep", self.imgep),) if self.imgep is not None else ()
        return (("memory", self.memory), *imgep, ("mapping", self.mapping), ("strategy_level", self.strategy_level),
                ("record", self.records), ("requests", self.requests), *procedures)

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
