"""The teacher contract: what the learner asks a teacher, and what comes back. No base class to inherit.

A teacher is any object with (``sgim.Demonstrator``):

Required:
    name: str — used in strategy names ``"mimic:<name>"`` and ``"emulate:<name>"``: non-empty, no ':' and no
        whitespace.
    demonstrate(space, goal, rng) -> Demonstration | NoDemonstration | None — asked for an outcome of type
        ``space`` near ``goal`` (an array of that space's dimension), answer with one ``Demonstration``, or with
        ``NoDemonstration(reason)`` for none (a person declined, did not answer in time, ...; None means
        "declined"). ``rng`` is the learner's generator: draw from nothing else.

Optional:
    kappa: float | None — this teacher's own cost κ for mimicking and emulating it (None or absent:
        ``Config.kappa_mimic`` and ``kappa_emulate``).
    budget: int | None — the most demonstrations this teacher gives in a run (None or absent: no limit).
    spacing: int — movements the learner lets pass between two requests to this teacher (default 0).
    spacing_seconds: float — seconds between two requests (default 0; a run that uses it depends on the clock,
        so a replay of it is exact only while the same requests fall due).
    available(movements) -> bool — whether the teacher can be asked now, at ``movements`` movements (a person
        whose page is closed cannot); asked before every episode. Absent: always, within budget and spacing.
        A teacher whose answer depends on the clock should record it, so that a replay can give it back.
    outcome_spaces: dict[str, OutcomeSpace] — the outcome types it knows; each must be one of the environment's.
    check(policy_space) -> None — raise ``ValueError`` naming the problem when the teacher's demonstrations
        do not fit the learner's policy box (called once, when the learner is built).

The learner never asks a teacher over its budget, before its spacing has passed or while it says it is not
available, and treats a request that
brings no demonstration as evidence about that teacher (``sgim.requests``).

A worked example, a teacher who always shows the same movement::

    import numpy as np, sgim

    class Lazy:
        name = "lazy"

        def demonstrate(self, space, goal, rng):
            theta = np.zeros(14)
            return sgim.Demonstration(theta, "place", np.array([0.0]), theta)

``sgim.Teacher`` (a fixed set of demonstrations, answering with the one nearest the goal) is the teacher most
users need; ``sgim.teachers`` also has people (``HumanTeacher``) and their replays. What the learner checks:
at construction, the name, ``demonstrate``, ``kappa`` and ``outcome_spaces``; at every answer, that the
demonstration names a known outcome type and holds finite numbers of the right shapes (``check_demonstration``).
For an environment that executes sequences, a demonstration's policy may be a sequence, shape (L, dim) with
1 ≤ L ≤ the learner's ``max_length``.

**A procedural teacher** (SGIM-PB's, strategy ``"procedure:<name>"``; a ``sgim.Decomposer``) does not
demonstrate: it shows how a goal decomposes into two easier ones. It has ``name`` (and optionally ``kappa``,
``budget``, ``spacing``, ``spacing_seconds``, as above) and

    decompose(space, goal, rng) -> Procedure | NoDemonstration | None — reach ``goal_a`` in ``space_a``, then
        ``goal_b`` in ``space_b``: the learner executes its own policy for each, one after the other.

Its answers are checked like demonstrations (``check_procedure``): known outcome types, finite sub-goals of
their spaces' dimensions.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from .checks import number
from .spaces import Box, OutcomeSpace


@dataclass(frozen=True)
class Demonstration:
    """One answer of a teacher: its policy ζd, the outcome τd (of type ``space``) and what the learner perceives."""

    policy: np.ndarray
    space: str
    outcome: np.ndarray
    perceived: np.ndarray


#: why a request brought no demonstration; all but "stopped" (the session is ending) count against the teacher
NO_DEMONSTRATION = ("declined", "timed out", "no outcome", "stopped")


@dataclass(frozen=True)
class NoDemonstration:
    """A teacher's answer without a demonstration, and why (one of ``NO_DEMONSTRATION``)."""

    reason: str = "declined"

    def __post_init__(self) -> None:
        if self.reason not in NO_DEMONSTRATION:
            raise ValueError(f"NoDemonstration reason {self.reason!r} is invalid: expected one of "
                             f"{', '.join(map(repr, NO_DEMONSTRATION))}")


@dataclass(frozen=True)
class Procedure:
    """A decomposition of a goal: reach ``goal_a`` (of type ``space_a``), then ``goal_b`` (of type ``space_b``)."""

    space_a: str
    goal_a: np.ndarray
    space_b: str
    goal_b: np.ndarray

    @property
    def pair(self) -> tuple[str, str]:
        """(space_a, space_b): the procedural space the procedure belongs to."""
        return self.space_a, self.space_b


@runtime_checkable
class Demonstrator(Protocol):
    """What the learner asks for demonstrations: a name and ``demonstrate`` (see the module docstring)."""

    name: str

    def demonstrate(self, space: str, goal: np.ndarray, rng: np.random.Generator
                    ) -> Demonstration | NoDemonstration | None:
        """A demonstration of an outcome of type ``space`` near ``goal``, or why there is none."""
        ...


@runtime_checkable
class Decomposer(Protocol):
    """A procedural teacher: a name and ``decompose`` (see the module docstring)."""

    name: str

    def decompose(self, space: str, goal: np.ndarray, rng: np.random.Generator) -> Procedure | NoDemonstration | None:
        """How to reach ``goal`` of type ``space``: two sub-goals to reach one after the other, or why none."""
        ...


def is_procedural(teacher: Any) -> bool:
    """Whether ``teacher`` is a procedural teacher (it decomposes and does not demonstrate)."""
    return isinstance(teacher, Decomposer) and not callable(getattr(teacher, "demonstrate", None))


def check_teacher_name(name: Any) -> str:
    """A teacher name usable in strategy names ``mimic:<name>``: non-empty, no ':' and no whitespace."""
    if not isinstance(name, str) or not name or ":" in name or any(c.isspace() for c in name):
        raise ValueError(f"teacher name must be a non-empty string without ':' or spaces, got {name!r}")
    return name


def check_kappa(name: str, kappa: Any) -> float | None:
    """A teacher's own cost κ: None, or a positive finite number."""
    if kappa is None:
        return None
    return number(kappa, f"teacher {name}: kappa", low=0.0, low_open=True, accepted="a positive number (or None)")


def check_limits(name: str, budget: Any, spacing: Any, spacing_seconds: Any) -> tuple[int | None, int, float]:
    """A teacher's budget (None or an integer >= 0), spacing in movements (an integer >= 0) and in seconds (>= 0)."""
    return (None if budget is None else number(budget, f"teacher {name}: budget", low=0, integer=True),
            number(spacing, f"teacher {name}: spacing", low=0, integer=True),
            number(spacing_seconds, f"teacher {name}: spacing_seconds", low=0.0))


def check_teacher(teacher: Any, policy_space: Box, outcome_spaces: Mapping[str, OutcomeSpace], env_name: str) -> None:
    """``TypeError``/``ValueError`` naming the problem when ``teacher`` does not follow the contract (of a
    ``Demonstrator``, or of a ``Decomposer``)."""
    if not isinstance(teacher, Demonstrator) and not isinstance(teacher, Decomposer):
        raise TypeError(f"teachers must have a name and a demonstrate(space, goal, rng) method (see "
                        f"sgim.Demonstrator), or a decompose(space, goal, rng) method (a procedural teacher, see "
                        f"sgim.Decomposer), got {type(teacher).__name__}")
    check_teacher_name(teacher.name)
    check_kappa(teacher.name, getattr(teacher, "kappa", None))
    check_limits(teacher.name, getattr(teacher, "budget", None), getattr(teacher, "spacing", 0),
                 getattr(teacher, "spacing_seconds", 0.0))
    unknown = sorted(set(getattr(teacher, "outcome_spaces", {})) - set(outcome_spaces))
    if unknown:
        raise ValueError(f"teacher {teacher.name} knows outcome spaces {unknown} that environment {env_name} does "
                         f"not have ({sorted(outcome_spaces)})")
    check = getattr(teacher, "check", None)
    if callable(check):
        check(policy_space)


def _no_answer(teacher: str, answer: Any, expected: type, method: str) -> NoDemonstration | None:
    """None becomes "declined", a ``NoDemonstration`` stays; anything else that is not ``expected`` is refused."""
    if answer is None:
        return NoDemonstration("declined")
    if isinstance(answer, NoDemonstration):
        return answer
    if not isinstance(answer, expected):
        raise ValueError(f"teacher {teacher}: {method} must return a sgim.{expected.__name__}, a "
                         f"sgim.NoDemonstration or None, got {type(answer).__name__}")
    return None


def _finite(teacher: str, what: str, value: Any, shapes: tuple[tuple[int, ...], ...]) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape not in shapes or not np.isfinite(arr).all():
        shape = " or ".join(f"{s}" for s in shapes)
        raise ValueError(f"teacher {teacher}: the {what} must be finite numbers of shape {shape}, got "
                         f"{arr.tolist() if arr.size <= 20 else arr.shape}")
    return arr


def check_procedure(teacher: str, answer: Any,
                    outcome_spaces: Mapping[str, OutcomeSpace]) -> Procedure | NoDemonstration:
    """A procedural teacher's answer, checked: a ``NoDemonstration`` (None becomes "declined"), or a ``Procedure``
    whose sub-goals are of known types and finite, of their spaces' dimensions; ``ValueError`` naming the teacher
    otherwise."""
    refused = _no_answer(teacher, answer, Procedure, "decompose")
    if refused is not None:
        return refused
    goals = []
    for part, space_name, goal in (("a", answer.space_a, answer.goal_a), ("b", answer.space_b, answer.goal_b)):
        space = outcome_spaces.get(space_name) if isinstance(space_name, str) else None
        if space is None:
            raise ValueError(f"teacher {teacher}: a procedure's space_{part} {space_name!r} is not an outcome type; "
                             f"known: {sorted(outcome_spaces)}")
        goals.append(_finite(teacher, f"procedure's goal_{part}", np.asarray(goal, dtype=float).reshape(-1),
                             ((space.dim,),)))
    return Procedure(answer.space_a, goals[0], answer.space_b, goals[1])


def check_demonstration(teacher: str, demo: Any, policy_space: Box, outcome_spaces: Mapping[str, OutcomeSpace],
                        max_length: int = 1) -> Demonstration | NoDemonstration:
    """A teacher's answer, checked: a ``NoDemonstration`` (None becomes "declined"), or a ``Demonstration`` of a
    known type whose arrays are finite and of the right shapes (the outcome as a float array of its space's
    dimension; with ``max_length`` > 1 the policies may be sequences (L, dim), L ≤ max_length); ``ValueError``
    naming the teacher otherwise."""
    refused = _no_answer(teacher, demo, Demonstration, "demonstrate")
    if refused is not None:
        return refused
    space = outcome_spaces.get(demo.space)
    if space is None:
        raise ValueError(f"teacher {teacher}: a demonstration of unknown outcome type {demo.space!r}; known: "
                         f"{sorted(outcome_spaces)}")
    dim = policy_space.dim
    policies = ((dim,), *((length, dim) for length in range(1, max_length + 1))) if max_length > 1 else ((dim,),)
    policy = _finite(teacher, "demonstration's policy", demo.policy, policies)
    perceived = _finite(teacher, "demonstration's perceived policy", demo.perceived, policies)
    outcome = _finite(teacher, "demonstration's outcome", np.asarray(demo.outcome, dtype=float).reshape(-1),
                      ((space.dim,),))
    return Demonstration(policy, demo.space, outcome, perceived)
