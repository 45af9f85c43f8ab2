"""Policy level over sequences: memory, L⁻¹ and episodes for an environment that executes sequences of 1 to
``max_length`` primitives (SGIM-PB; shared/design/PROCEDURES.md §1–2).

A policy is a sequence, an (L, dim) array of primitives; a movement is one primitive, so a sequence of length L
spends L of an episode's nbA movements. The memory (``SequenceMemory``) keeps every executed sequence padded to
``max_length · dim`` with zeros, with its length, and besides the index of all outcomes of a type one index per
length. L⁻¹(τ) first chooses a length — the length of the stored solution of least cost J · length_penalty^(L − 1)
among the nearest of each length — then regresses exactly as the single-primitive model does (``inverse.infer``)
on the stored sequences of that length alone, seen through ``LengthView`` as a memory of (L · dim)-vectors:
sequences of different lengths are different policy spaces, and a regression across them would mean nothing.

Episodes are those of ``PolicyLevel`` with lengths: random sequences have a length uniform in 1 … max_length (at
most what the episode has left); goal-directed optimisation starts from L⁻¹(τg) and searches the space of
sequences of its length (Nelder–Mead in a random subspace of R^(L·dim)); mimicry repeats the demonstrated sequence
with small variations. The last sequence of an episode is cut to the movements left (its first primitives).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._growable import Growable
from ..config import Config
from ..environment import CheckedEnvironment, Outcomes
from ..spaces import Box, OutcomeSpace
from .inverse import infer
from .level import N_LOCAL, Competence, LocalSearch, gamma, p_global
from .memory import Memory, OutcomeIndex


class _Columns:
    """The first ``n`` columns of a ``Growable`` of rows, read like one (``view()``)."""

    def __init__(self, rows: Growable, n: int):
        self.rows, self.n = rows, n

    def view(self) -> np.ndarray:
        """The filled rows' first ``n`` columns (a view)."""
        return self.rows.view()[:, : self.n]


class LengthView:
    """The stored sequences of one length, as a memory of (L · dim)-vectors for ``inverse.infer`` (ids are the
    memory's movement ids)."""

    nearest = Memory.nearest
    count = Memory.count

    def __init__(self, memory: SequenceMemory, length: int):
        self.index = memory.by_length[length]
        self.thetas = _Columns(memory.thetas, length * memory.dim)


class SequenceMemory(Memory):
    """Every executed sequence: θ padded to ``max_length · dim`` (zeros past its length), its ``lengths``, the
    movements (primitives) ``spent`` when it ended, and per outcome type the index of all outcomes (``index``) and
    one per length (``by_length[L]``)."""

    def __init__(self, dim: int, spaces: dict[str, OutcomeSpace], max_length: int):
        super().__init__(max_length * dim, spaces)
        self.dim, self.max_length = dim, max_length
        self.lengths = Growable(dtype=np.int64)
        self.spent = Growable(dtype=np.int64)
        self.by_length = {length: {name: OutcomeIndex(space) for name, space in spaces.items()}
                          for length in range(1, max_length + 1)}
        self._views = {length: LengthView(self, length) for length in self.by_length}

    def add(self, sequence: np.ndarray, outcomes: dict[str, np.ndarray]) -> int:
        """Store a sequence (L, dim) and the outcomes it produced; return its id."""
        length = len(sequence)
        padded = np.zeros(self.max_length * self.dim)
        padded[: length * self.dim] = sequence.reshape(-1)
        movement = super().add(padded, outcomes)
        self.lengths.append(length)
        self.spent.append(length + (self.spent.view()[-1] if self.spent.n else 0))
        for name, value in outcomes.items():
            self.by_length[length][name].add(value, movement)
        return movement

    def sequence(self, movement: int) -> np.ndarray:
        """The stored sequence ``movement``, shape (L, dim)."""
        length = int(self.lengths.view()[movement])
        return self.thetas.view()[movement, : length * self.dim].reshape(length, self.dim).copy()

    def view(self, length: int) -> LengthView:
        """The stored sequences of ``length`` as a memory (``LengthView``)."""
        return self._views[length]

    def draw(self, space: str, bound: int, rng: np.random.Generator) -> np.ndarray | None:
        """An outcome of ``space`` drawn uniformly among those of stored sequences no longer than ``bound`` (None
        when there is none)."""
        counts = np.array([len(self.by_length[length][space]) for length in range(1, bound + 1)])
        total = int(counts.sum())
        if not total:
            return None
        i = int(rng.integers(total))
        length = int(np.searchsorted(np.cumsum(counts), i, side="right")) + 1
        return self.by_length[length][space].points.view()[i - int(counts[: length - 1].sum())].copy()

    def movement_numbers(self, ids: np.ndarray) -> np.ndarray:
        """The movements (primitives) spent when each stored sequence ``ids`` ended."""
        return self.spent.view()[np.asarray(ids)]

    def state(self) -> tuple[dict[str, np.ndarray], dict]:
        """``Memory.state`` with the lengths (the per-length indices are rebuilt from them)."""
        arrays, meta = super().state()
        arrays["lengths"] = self.lengths.view().copy()
        return arrays, meta

    def restore(self, arrays: dict[str, np.ndarray], meta: dict) -> None:
        """Load what ``state`` returned, rebuilding every index as the appends did."""
        super().restore(arrays, meta)
        lengths = np.asarray(arrays["lengths"], dtype=np.int64)
        self.lengths.extend(lengths)
        self.spent.extend(np.cumsum(lengths))
        for name, index in self.index.items():
            owner = lengths[index.ids.view()]
            for length, by_length in self.by_length.items():
                mine = owner == length
                by_length[name].points.extend(index.points.view()[mine])
                by_length[name].ids.extend(index.ids.view()[mine])
                by_length[name].rebuild()


@dataclass
class Used:
    """What an episode's movement nearest its goal was (among those producing the goal's type): its distance, its
    length (0: no movement of the episode produced the type) and, when a procedure produced it, the procedure's
    pair of outcome spaces."""

    distance: float = np.inf
    length: int = 0
    pair: tuple[str, str] = ("", "")


class SequenceLevel:
    """Executes episodes of sequences for the learner (the counterpart of ``PolicyLevel``; see the module
    docstring). ``used`` describes the last episode's movement nearest its goal, for the records."""

    sequences = True

    def __init__(self, env: CheckedEnvironment, memory: SequenceMemory, config: Config, rng: np.random.Generator):
        self.env, self.memory, self.config, self.rng = env, memory, config, rng
        self.box = env.policy_space
        self.dim, self.max_length = self.box.dim, memory.max_length
        self.spaces = env.outcome_spaces
        self.k = max(N_LOCAL, config.k_neighbours)
        self.boxes = {length: Box(np.tile(self.box.low, length), np.tile(self.box.high, length))
                      for length in range(1, self.max_length + 1)}
        self.used = Used()

    # -- L⁻¹ over sequences ---------------------------------------------------------------------------------

    def lengths(self, space: str, goals: np.ndarray, bound: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """For each goal, the length whose nearest stored solution costs least (J · length_penalty^(L − 1)), among
        lengths up to ``bound``; and a mask of the goals with any stored solution that short."""
        bound = self.max_length if bound is None else bound
        cost = np.full((len(goals), bound), np.inf)
        for length in range(1, bound + 1):
            if len(self.memory.by_length[length][space]):
                d, _ = self.memory.by_length[length][space].nearest(goals, 1)
                cost[:, length - 1] = d[:, 0] * self.config.length_penalty ** (length - 1)
        return np.argmin(cost, axis=1) + 1, np.isfinite(cost).any(axis=1)

    def infer(self, space: str, goals: np.ndarray, bound: int | None = None) -> tuple[list[np.ndarray], np.ndarray]:
        """L⁻¹ for a batch of goals: one sequence (L, dim) per goal (a zero primitive where none is known), and a
        mask of the goals with a stored solution (of length at most ``bound``)."""
        goals = np.atleast_2d(np.asarray(goals, dtype=float))
        lengths, known = self.lengths(space, goals, bound)
        found = [np.zeros((1, self.dim)) for _ in goals]
        for length in np.unique(lengths[known]):
            rows = np.flatnonzero(known & (lengths == length))
            policies, _ = infer(self.memory.view(int(length)), space, goals[rows], self.config, self.boxes[int(length)])
            for row, policy in zip(rows, policies, strict=True):
                found[row] = policy.reshape(int(length), self.dim)
        return found, known

    def sequence_for(self, space: str, goal: np.ndarray, bound: int) -> np.ndarray:
        """L⁻¹(goal) among sequences no longer than ``bound``; a random primitive when none is known."""
        found, known = self.infer(space, goal[None, :], bound)
        return found[0] if known[0] else self.box.sample(self.rng, 1)

    def competence(self, space: str, goal: np.ndarray) -> float:
        """γ(goal): the distance to the nearest stored outcome of ``space`` (1 if none); no movement is spent."""
        return gamma(self.memory, space, goal)

    # -- executing ------------------------------------------------------------------------------------------

    def begin(self, space: str, goal: np.ndarray, k: int) -> Competence:
        """Start an episode for ``goal``: its competence neighbours (k), and ``used`` reset."""
        self.used = Used()
        return Competence(self.memory, space, goal, k)

    def run(self, space: str, goal: np.ndarray, competence: Competence, sequences: list[np.ndarray],
            pairs: list[tuple[str, str]] | None = None) -> tuple[list[float], list[Outcomes]]:
        """Execute ``sequences`` (one call), store each with its outcomes, keep ``competence`` and ``used`` exact;
        return their scores (J to the goal, 1 when the type was not produced) and outcomes. ``pairs``: the
        procedure each sequence executes, if any."""
        outs = self.env.execute_sequences(sequences)
        scores = []
        for i, (sequence, out) in enumerate(zip(sequences, outs, strict=True)):
            movement = self.memory.add(sequence, out)
            value = out.get(space)
            score = 1.0 if value is None else float(self.spaces[space].distance(goal, value))
            if value is not None:
                competence.add(score, movement)
                if score < self.used.distance:
                    self.used = Used(score, len(sequence), pairs[i] if pairs else ("", ""))
            scores.append(score)
        return scores, outs

    def random_sequence(self, bound: int) -> np.ndarray:
        """A sequence of uniform primitives, of a length uniform in 1 … ``bound``."""
        return self.box.sample(self.rng, int(self.rng.integers(1, bound + 1)))

    def random(self, space: str, goal: np.ndarray, n: int) -> tuple[float, float]:
        """Random sequences until n movements are spent (random motor babbling); returns (γ₁, γ₂) for the goal."""
        competence = self.begin(space, goal, 1)
        gamma1 = competence.gamma
        sequences, spent = [], 0
        while spent < n:
            sequences.append(self.random_sequence(min(self.max_length, n - spent)))
            spent += len(sequences[-1])
        self.run(space, goal, competence, sequences)
        return gamma1, competence.gamma

    def mimic(self, space: str, goal: np.ndarray, perceived: np.ndarray, n: int) -> tuple[float, float]:
        """The perceived demonstration (a primitive or a sequence) exactly, then copies perturbed by U(−ε, ε)
        (clipped) until n movements are spent."""
        competence = self.begin(space, goal, 1)
        gamma1 = competence.gamma
        demo = np.asarray(perceived, dtype=float).reshape(-1, self.dim)
        half = self.config.epsilon * self.box.width / 2
        sequences, spent = [demo[:n]], min(len(demo), n)
        while spent < n:
            sequences.append(self.box.clip(demo + self.rng.uniform(-half, half, size=demo.shape))[: n - spent])
            spent += len(sequences[-1])
        self.run(space, goal, competence, sequences)
        return gamma1, competence.gamma

    def goal_directed(self, space: str, goal: np.ndarray, n: int) -> tuple[float, float]:
        """L⁻¹(goal) first (a random sequence while none is known); then Nelder–Mead over the sequences of its
        length, mixed with global random sequences by ``PolicyLevel``'s local/global rule. A local movement needs
        the whole sequence to fit in what the episode has left; otherwise the movement is global."""
        competence = self.begin(space, goal, self.k)
        gamma1 = competence.gamma
        bound = min(self.max_length, n)
        found, known = self.infer(space, goal[None, :], bound) if competence.dist else ([None], [False])
        start = found[0] if known[0] else self.random_sequence(bound)
        (score,), _ = self.run(space, goal, competence, [start])
        length = spent = len(start)
        search = LocalSearch(start.reshape(-1), score, self.config.simplex_step * self.boxes[length].width / 2,
                             self.boxes[length], self.config.simplex_dim)
        while spent < n:
            local = length <= n - spent and self.rng.random() >= p_global(self.config, competence.mean_nearest())
            sequence = search.ask(self.rng).reshape(length, self.dim) if local else \
                self.random_sequence(min(self.max_length, n - spent))
            (score,), _ = self.run(space, goal, competence, [sequence])
            spent += len(sequence)
            if local:
                search.tell(score)
        return gamma1, competence.gamma
