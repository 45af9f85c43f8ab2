"""The learner's book of requests to its teachers: what it asked whom, what came back, and whom it may ask now.

Per teacher it counts the requests and their outcomes (answered, declined, timed out, no outcome, stopped) and
keeps the teacher's **availability**: an exponential moving average, at rate 1/δ, of 1 for a demonstration and
0 for a request that brought none ("stopped", the session ending, counts neither way). It starts at 1: a teacher
never asked is taken to be willing. The learner divides the teacher's cost κ by it, so the interest of every pair
of that teacher falls with each request it leaves unanswered (after 6 in a row with δ = 6, to a third; after
20, to a fortieth) and recovers as it answers again. A scripted teacher, who always answers, keeps 1, and its
strategies keep the paper's κ.

A teacher may declare limits (``sgim.teacher``): a ``budget`` of demonstrations, and a ``spacing`` in movements
and/or ``spacing_seconds`` between two requests. A teacher over its budget or inside its spacing is not
available: the strategy level does not choose its strategies.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from .config import Strategy
from .teacher import check_limits

OUTCOMES = ("answered", "declined", "timed out", "no outcome", "stopped")


class Requests:
    """Counts, availability and limits of every teacher, by name."""

    def __init__(self, teachers: dict[str, Any], delta: int):
        self.rate = 1.0 / delta
        self.limits = {name: check_limits(name, getattr(t, "budget", None), getattr(t, "spacing", 0),
                                          getattr(t, "spacing_seconds", 0.0)) for name, t in teachers.items()}
        self.counts = {name: dict.fromkeys(OUTCOMES, 0) for name in teachers}
        self.availability = dict.fromkeys(teachers, 1.0)
        self.last_movement: dict[str, int | None] = dict.fromkeys(teachers)
        self.last_time: dict[str, float | None] = dict.fromkeys(teachers)
        self.limited = any(budget is not None or spacing or seconds for budget, spacing, seconds in
                           self.limits.values())

    def asked(self, teacher: str) -> int:
        """Requests made to ``teacher`` so far."""
        return sum(self.counts[teacher].values())

    def available(self, teacher: str, movements: int, now: float) -> bool:
        """Whether ``teacher`` may be asked at ``movements`` (and monotonic time ``now``)."""
        budget, spacing, seconds = self.limits[teacher]
        if budget is not None and self.counts[teacher]["answered"] >= budget:
            return False
        last = self.last_movement[teacher]
        if spacing and last is not None and movements - last < spacing:
            return False
        last_time = self.last_time[teacher]
        return not (seconds and last_time is not None and now - last_time < seconds)

    def allowed(self, strategies: list[Strategy], movements: int) -> np.ndarray | None:
        """Which strategies may be chosen now (None: all of them, the usual case, decided without the clock)."""
        if not self.limited:
            return None
        now = time.monotonic()
        mask = np.array([not s.social or self.available(s.teacher, movements, now) for s in strategies])
        return None if mask.all() else mask

    def record(self, teacher: str, outcome: str, movements: int) -> float:
        """Book one request's outcome (one of ``OUTCOMES``); return the teacher's availability after it."""
        self.counts[teacher][outcome] += 1
        self.last_movement[teacher] = movements
        self.last_time[teacher] = time.monotonic()
        if outcome != "stopped":
            a = self.availability[teacher]
            self.availability[teacher] = a + self.rate * ((outcome == "answered") - a)
        return self.availability[teacher]

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Plain JSON values (for checkpoints; the clock is not saved: spacing in seconds restarts)."""
        return {}, {"counts": self.counts, "availability": self.availability, "last_movement": self.last_movement}

    def restore(self, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        """Load what ``state`` returned."""
        self.counts = {name: {k: int(v) for k, v in counts.items()} for name, counts in meta["counts"].items()}
        self.availability = {name: float(a) for name, a in meta["availability"].items()}
        self.last_movement = {name: (None if m is None else int(m)) for name, m in meta["last_movement"].items()}
