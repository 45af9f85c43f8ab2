"""One IMGEP decision: a random movement, or a goal with its exploration and exploitation movements.

    first imgep_bootstrap movements, and a share imgep_random of the later decisions: one uniform θ
    otherwise:  module M and goal g from the strategy level (``SpaceChoice``: random, proportional, flat)
                imgep_explorations times (flat: once):                                       exploration
                    θ = nearest θ of M's database for g + N(0, σ²) on its blocks from noise_start; execute
                when the module rule learns from progress (proportional, progress):           exploitation
                    θ = nearest θ of M's database for g; execute; M's progress from its outcome

Each movement asks the database again, so an exploration that moved the object nearer g is the next one's
start; a database still empty gives a uniform θ. Every movement goes to the learner's memory (all its
outcomes) and to the database of every object it moved. A decision cut by the budget of ``run`` goes on at
the next call, so ``run(a); run(b)`` equals ``run(a + b)`` whatever a is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..config import Config
from ..environment import CheckedEnvironment
from ..flat import FLAT
from ..policy.memory import Memory
from ..space_choice import SpaceChoice
from .databases import ModuleDatabases, check_samples
from .nearest import Search

LEARNS_FROM_PROGRESS = ("proportional", "progress")   # module rules that need the exploitation's progress
RANDOM_BATCH = 256      # consecutive random decisions executed in one batch, at most
FLAT_BLOCK = 64         # flat random goal babbling: decisions whose nearest outcomes are searched together


@dataclass
class Decision:
    """A finished decision, as the learner records it: ``space`` and ``goal`` empty for a random movement;
    γ₁, γ₂ the J distance from the goal to its database's nearest outcome before and after (1 while empty);
    ``progress`` the exploitation's (NaN without one); ``end``: after how many of the call's movements it ended."""

    strategy: str
    end: int
    space: str = ""
    goal: np.ndarray = field(default_factory=lambda: np.zeros(0))
    gamma1: float = math.nan
    gamma2: float = math.nan
    progress: float = math.nan
    dropped: int = 0


@dataclass
class _Goal:
    """A goal decision under way."""

    space: str
    goal: np.ndarray
    explorations: int
    exploit: bool
    gamma1: float
    gamma: float
    dropped_before: int
    progress: float = math.nan
    search: Search | None = None            # the goal's search of its database, continued movement by movement


class IMGEP:
    """The published goal-exploration algorithm's decisions (see the module docstring) on the learner's memory.

    Args:
        env: the learner's checked environment; memory: its memory; choice: its strategy level (the module rule);
        config: its ``Config``; rng: its generator; random_only: random motor babbling (every decision random);
        samples: the environment's ``trajectory_samples`` (None: outcomes are not trajectories).
    """

    def __init__(self, env: CheckedEnvironment, memory: Memory, choice: SpaceChoice | Any, config: Config,
                 rng: np.random.Generator, random_only: bool, samples: Any = None):
        self.env, self.memory, self.choice, self.config, self.rng = env, memory, choice, config, rng
        self.box = env.policy_space
        self.random_only = random_only
        samples = check_samples(samples, env.outcome_spaces, self.box.dim, env.name)
        if config.imgep_noise_on == "moved" and samples is None and not random_only and config.space_choice != "flat":
            raise ValueError(f"imgep_noise_on = 'moved' needs an environment whose outcomes are trajectories "
                             f"(a trajectory_samples attribute); {env.name} has none: set imgep_noise_on = 'all'")
        self.databases = ModuleDatabases(memory, env.outcome_spaces, samples, config.imgep_move_threshold)
        self.blocks = samples or 1
        self.sigma = config.imgep_noise * self.box.width / 2
        self.explorations = 1 if config.space_choice == "flat" else config.imgep_explorations
        self.exploit = config.space_choice in LEARNS_FROM_PROGRESS
        self.pending: _Goal | None = None

    # -- the decision ---------------------------------------------------------------------------------------

    def decide(self, budget: int | None = None) -> tuple[int, list[Decision]]:
        """Run decisions, or the rest of one, within ``budget`` movements (None: no limit).

        Returns the movements spent and the decisions that ended (a goal decision cut by the budget goes on at
        the next call). Consecutive random decisions are executed in one batch: their draws (the 10 % coin,
        then θ) come in the order one decision at a time would make them, and no movement's outcome changes
        any of them, so the records are the same.
        """
        budget = math.inf if budget is None else budget
        decisions: list[Decision] = []
        if self.pending is None and self.config.space_choice == "flat" and not self.random_only \
                and len(self.memory) >= self.config.imgep_bootstrap and len(self.databases.index[FLAT]):
            return self._flat_block(int(min(budget, FLAT_BLOCK)))
        if self.pending is None:
            thetas = []
            while len(thetas) < min(budget, RANDOM_BATCH) and self._random_decision(len(thetas)):
                thetas.append(self.box.sample(self.rng))
            if thetas:
                for i, dropped in enumerate(self._move_batch(np.array(thetas))):
                    decisions.append(Decision("random", i + 1, dropped=dropped))
                if len(thetas) == RANDOM_BATCH or len(thetas) == budget or self.random_only:
                    return len(thetas), decisions
            self.pending = self._start()
            budget -= len(thetas)
        done_before = len(decisions)
        spent = 0
        while spent < budget and not self._done(self.pending):
            self._goal_movement(self.pending)
            spent += 1
        if self._done(self.pending):
            decisions.append(self._finish(done_before + spent))
        return done_before + spent, decisions

    def _flat_block(self, n: int) -> tuple[int, list[Decision]]:
        """n decisions of flat random goal babbling at once, the same as one at a time.

        Each is one movement, a random one or one exploration of its goal, and their draws (the coin, then θ, or
        the goal and the exploration noise) depend on no outcome once the flat database holds a movement: they
        are drawn first, in the order one decision at a time makes them. The goals' nearest stored outcomes are
        then searched together (one matrix product over the database instead of n scans), and each decision
        compares that with the outcomes of the block's earlier movements, so it starts from exactly the
        nearest outcome one decision at a time would find.
        """
        entries = []
        for _ in range(n):
            if self._random_decision(0):
                entries.append((None, self.box.sample(self.rng)))
            else:
                goal = self.choice.choose(self.rng).goal
                entries.append((goal, self.rng.normal(0.0, 1.0, self.box.dim) * self.sigma))
        index, space = self.databases.index[FLAT], self.env.outcome_spaces[FLAT]
        goals = [goal for goal, _ in entries if goal is not None]
        found = iter(index.candidates(np.array(goals)) if goals else [])
        start, columns = len(index), index.varying.copy()
        decisions = []
        for end, (goal, draw) in enumerate(entries, start=1):
            dropped = self.env.dropped
            if goal is None:
                self._move(draw)
                decisions.append(Decision("random", end, dropped=self.env.dropped - dropped))
                continue
            candidates = next(found)
            if np.array_equal(index.varying, columns):       # a dimension that starts varying: search again
                rows = np.concatenate([candidates, np.arange(start, len(index))])
                distance, row = index.nearest_among(goal, rows)
            else:
                distance, row = index.nearest(goal)
            gamma = min(distance / space.diagonal, 1.0)
            theta = self.box.clip(self.memory.thetas.view()[int(index.ids.view()[row])] + draw)
            out = self._move(theta)
            reached = float(space.distance(goal, out[FLAT])) if FLAT in out else gamma
            decisions.append(Decision("autonomous", end, FLAT, goal, gamma, min(gamma, reached),
                                      dropped=self.env.dropped - dropped))
        return n, decisions

    def _random_decision(self, drawn: int) -> bool:
        """Whether the next decision (after ``drawn`` random ones not yet executed) is a random movement."""
        c = self.config
        return (self.random_only or len(self.memory) + drawn < c.imgep_bootstrap
                or self.rng.random() < c.imgep_random)

    def _start(self) -> _Goal:
        choice = self.choice.choose(self.rng)
        search = self.databases.search(choice.space, choice.goal)
        nearest = self.databases.nearest(choice.space, search)
        gamma = 1.0 if nearest is None else nearest[0]
        return _Goal(choice.space, choice.goal, self.explorations, self.exploit, gamma, gamma, self.env.dropped,
                     search=search)

    @staticmethod
    def _done(pending: _Goal) -> bool:
        return pending.explorations == 0 and not pending.exploit

    def _goal_movement(self, pending: _Goal) -> None:
        """One exploration (while any is left) or the exploitation, from the database's nearest θ."""
        if pending.search is None:                          # (a decision restored from a checkpoint)
            pending.search = self.databases.search(pending.space, pending.goal)
        nearest = self.databases.nearest(pending.space, pending.search)
        exploring = pending.explorations > 0
        if nearest is None:
            theta = self.box.sample(self.rng)
        elif exploring:
            theta = self._perturbed(pending.space, nearest[1], nearest[2])
        else:
            theta = self.memory.thetas.view()[nearest[1]].copy()
        out = self._move(theta)
        if self.databases.enters(pending.space, out):
            reached = self.env.outcome_spaces[pending.space].distance(pending.goal, out[pending.space])
            pending.gamma = min(pending.gamma, float(reached))
        if exploring:
            pending.explorations -= 1
            return
        pending.exploit = False
        pending.progress = self.choice.update(pending.space, pending.goal, out.get(pending.space))

    def _perturbed(self, space: str, movement: int, outcome: np.ndarray) -> np.ndarray:
        """The stored θ plus Gaussian noise on its blocks from ``noise_start`` on, clipped to the box."""
        theta = self.memory.thetas.view()[movement]
        noise = self.rng.normal(0.0, 1.0, self.box.dim) * self.sigma
        start = 0 if self.config.imgep_noise_on == "all" else self.databases.noise_start(space, outcome)
        if start:
            noise[: start * (self.box.dim // self.blocks)] = 0.0
        return self.box.clip(theta + noise)

    def _move(self, theta: np.ndarray) -> dict[str, np.ndarray]:
        out = self.env.execute(theta)
        self.databases.add(self.memory.add(theta, out), out)
        return out

    def _move_batch(self, thetas: np.ndarray) -> list[int]:
        """Independent movements in one batch, stored in order; the outcomes each had dropped."""
        outs = self.env.execute_batch(thetas)
        for movement, out in zip(self.memory.add_batch(thetas, outs), outs, strict=True):
            self.databases.add(movement, out)
        return list(self.env.dropped_each)

    def _finish(self, end: int) -> Decision:
        pending, self.pending = self.pending, None
        return Decision("autonomous", end, pending.space, pending.goal, pending.gamma1, pending.gamma,
                        pending.progress, self.env.dropped - pending.dropped_before)

    # -- checkpoints ----------------------------------------------------------------------------------------

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """The databases' movement ids and a decision under way (for checkpoints)."""
        databases, meta = self.databases.state()
        arrays = {f"database_{name}": ids for name, ids in databases.items()}
        meta = {"databases": meta, "pending": None}
        if self.pending is not None:
            p = self.pending
            arrays["pending_goal"] = p.goal.copy()
            meta["pending"] = {"space": p.space, "explorations": p.explorations, "exploit": p.exploit,
                               "gamma1": p.gamma1, "gamma": p.gamma, "dropped_before": p.dropped_before}
        return arrays, meta

    def restore(self, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        """Load what ``state`` returned (after the memory it refers to)."""
        prefix = "database_"
        self.databases.restore({k[len(prefix):]: v for k, v in arrays.items() if k.startswith(prefix)},
                               meta["databases"])
        p = meta["pending"]
        self.pending = None if p is None else _Goal(p["space"], arrays["pending_goal"].copy(), int(p["explorations"]),
                                                    bool(p["exploit"]), float(p["gamma1"]), float(p["gamma"]),
                                                    int(p["dropped_before"]))

