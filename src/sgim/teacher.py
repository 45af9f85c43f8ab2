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
    outcome_spaces: dict[str, OutcomeSpace] — the outcome types it knows; each must be one of the environment's.
    check(policy_space) -> None — raise ``ValueError`` naming the problem when the teacher's demonstrations
        do not fit the learner's policy box (called once, when the learner is built).

The learner never asks a teacher over its budget or before its spacing has passed, and treats a request that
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


@runtime_checkable
class Demonstrator(Protocol):
    """What the learner asks for demonstrations: a name and ``demonstrate`` (see the module docstring)."""

    name: str

    def demonstrate(self, space: str, goal: np.ndarray, rng: np.random.Generator
                    ) -> Demonstration | NoDemonstration | None:
        """A demonstration of an outcome of type ``space`` near ``goal``, or why there is none."""
        ...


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
    """``TypeError``/``ValueError`` naming the problem when ``teacher`` does not follow the contract."""
    if not isinstance(teacher, Demonstrator):
        raise TypeError(f"teachers must have a name and a demonstrate(space, goal, rng) method (see "
                        f"sgim.Demonstrator), got {type(teacher).__name__}")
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


def check_demonstration(teacher: str, demo: Any, policy_space: Box, outcome_spaces: Mapping[str, OutcomeSpace]
                        ) -> Demonstration | NoDemonstration:
    """A teacher's answer, checked: a ``NoDemonstration`` (None becomes "declined"), or a ``Demonstration`` of a
    known type whose arrays are finite and of the right shapes (the outcome as a float array of its space's
    dimension); ``ValueError`` naming the teacher otherwise."""
    if demo is None:
        return NoDemonstration("declined")
    if isinstance(demo, NoDemonstration):
        return demo
    if not isinstance(demo, Demonstration):
        raise ValueError(f"teacher {teacher}: demonstrate must return a sgim.Demonstration, a "
                         f"sgim.NoDemonstration or None, got {type(demo).__name__}")
    space = outcome_spaces.get(demo.space)
    if space is None:
        raise ValueError(f"teacher {teacher}: a demonstration of unknown outcome type {demo.space!r}; known: "
                         f"{sorted(outcome_spaces)}")
    outcome = np.asarray(demo.outcome, dtype=float).reshape(-1)
    for what, value, shape in (("policy", demo.policy, (policy_space.dim,)),
                               ("perceived policy", demo.perceived, (policy_space.dim,)),
                               ("outcome", outcome, (space.dim,))):
        arr = np.asarray(value, dtype=float)
        if arr.shape != shape or not np.isfinite(arr).all():
            raise ValueError(f"teacher {teacher}: the demonstration's {what} must be {shape[0]} finite numbers, got "
                             f"{arr.tolist() if arr.size <= 20 else arr.shape}")
    return Demonstration(np.asarray(demo.policy, dtype=float), demo.space, outcome,
                         np.asarray(demo.perceived, dtype=float))
