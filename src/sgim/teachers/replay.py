"""Replaying a person: a scripted teacher made from a demonstration log of ``HumanTeacher``.

``ReplayTeacher(path, env)`` answers its k-th request
as the person answered theirs: the same θ and outcome, or no demonstration where the person declined or
did not answer. A learner built with the same configuration and seed therefore repeats the run exactly,
without the person. Should a request differ from the recorded one (another seed or configuration), the
replay has diverged: from then on the teacher answers like a scripted ``Teacher`` holding the answered
demonstrations (the nearest outcome to the goal), and ``diverged_at`` says at which request.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..environment import CheckedEnvironment
from ..teacher import Demonstration, NoDemonstration, check_kappa, check_limits, check_teacher_name
from .human import NO_DEMONSTRATION_OF, read_log
from .scripted import Teacher


class ReplayTeacher:
    """The teacher recorded in a demonstration log, replayed request by request (a ``sgim.Demonstrator``)."""

    def __init__(self, path: str | Path, env: Any):
        rows, meta = read_log(path)
        self.name = check_teacher_name(meta.get("teacher"))
        self.kappa = check_kappa(self.name, meta.get("kappa"))
        self.budget, self.spacing, self.spacing_seconds = check_limits(
            self.name, meta.get("budget"), meta.get("spacing", 0), meta.get("spacing_seconds", 0.0))
        checked = CheckedEnvironment(env)
        self.outcome_spaces = dict(checked.outcome_spaces)
        self.rows = rows
        answered = [row for row in rows if row["status"] == "answered"]
        self.policies = np.array([row["theta"] for row in answered], dtype=float).reshape(-1, checked.policy_space.dim)
        for row in answered:
            if row["outcome_space"] not in self.outcome_spaces:
                raise ValueError(f"{path}: request {row['request']} has outcome {row['outcome_space']!r}, unknown to "
                                 f"{checked.name} ({sorted(self.outcome_spaces)})")
        self.scripted = Teacher(self.name, self.policies, env=env) if len(answered) else None
        self.asked = 0
        self.diverged_at: int | None = None

    @property
    def spaces(self) -> list[str]:
        """The outcome types the recorded demonstrations produced."""
        return sorted({row["outcome_space"] for row in self.rows if row["status"] == "answered"})

    def __len__(self) -> int:
        return len(self.policies)

    def demonstrate(self, space: str, goal: np.ndarray, rng: np.random.Generator
                    ) -> Demonstration | NoDemonstration:
        """The recorded answer to this request; a scripted teacher's answer once the replay has diverged."""
        k, self.asked = self.asked, self.asked + 1
        if self.diverged_at is None:
            row = self.rows[k] if k < len(self.rows) else None
            if row is not None and row["space"] == space and np.array_equal(row["goal"], goal):
                if row["status"] != "answered":
                    return NoDemonstration(NO_DEMONSTRATION_OF[row["status"]])
                theta = np.array(row["theta"])
                return Demonstration(theta, row["outcome_space"], np.array(row["outcome"]), theta)
            self.diverged_at = k
        return self.scripted.demonstrate(space, goal, rng) if self.scripted is not None else NoDemonstration()

    def __repr__(self) -> str:
        return f"ReplayTeacher({self.name!r}, {len(self.rows)} requests, {len(self)} demonstrations)"
