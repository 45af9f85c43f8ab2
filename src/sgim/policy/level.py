"""Policy level: one episode of movements for a goal — goal-directed optimisation, mimicry or random.

Competence ``γ(τ) = min over memory of J(τ, τ_stored)`` costs no movement. An episode queries the memory
once for the goal's K nearest outcomes and then keeps them exact as its own movements arrive, so neither
γ nor the local/global rule's 5-neighbour mean ever rescans the memory.
"""

from __future__ import annotations

import math
from bisect import bisect_right

import numpy as np

from ..config import Config
from ..environment import CheckedEnvironment, Outcomes
from .inverse import distinct, from_neighbours, infer, neighbours
from .memory import Memory
from .neighbourhood import WIDEN
from .simplex import NelderMead

N_LOCAL = 5  # d̄₅: the local/global rule averages the distances of the 5 nearest stored outcomes


class Competence:
    """The K stored outcomes nearest one goal (distances and movement ids), kept sorted and exact."""

    def __init__(self, memory: Memory, space: str, goal: np.ndarray, k: int):
        d, ids, points = memory.nearest(space, goal[None, :], k)
        found = np.isfinite(d[0])
        self.k = k
        self.dist: list[float] = d[0, found].tolist()
        self.ids: list[int] = ids[0, found].tolist()
        self.points = points[0, found]          # the outcomes as first queried (``add`` does not extend it)

    @property
    def gamma(self) -> float:
        """γ: the distance to the nearest stored outcome, 1 if there is none."""
        return self.dist[0] if self.dist else 1.0

    def mean_nearest(self, m: int = N_LOCAL) -> float:
        """Mean distance of the m nearest, counting missing neighbours as 1."""
        near = self.dist[:m]
        return (sum(near) + (m - len(near))) / m

    def add(self, distance: float, movement: int) -> None:
        """A new stored outcome at ``distance`` from the goal."""
        if len(self.dist) < self.k or distance < self.dist[-1]:
            at = bisect_right(self.dist, distance)
            self.dist.insert(at, distance)
            self.ids.insert(at, movement)
            del self.dist[self.k:], self.ids[self.k:]


class LocalSearch:
    """Nelder–Mead on the k-dimensional affine subspace θ(y) = θ₀ + step ⊙ (y · D) through a start point θ₀.

    D holds k orthonormal directions of policy space, drawn at the first ``ask``. The initial simplex is
    y = 0 (θ₀, already executed) and y = e_i (θ₀ + step ⊙ d_i), each of those k vertices one real movement;
    Nelder–Mead then proposes points in y, executed clipped to the policy box. With k = n the subspace is the
    whole policy space, and an episode must spend n movements before the first Nelder–Mead step.
    """

    def __init__(self, start: np.ndarray, score: float, step: np.ndarray, box, k: int):
        self.start, self.step, self.box, self.k = start, step, box, min(k, box.dim)
        self.points, self.scores = [np.zeros(self.k)], [score]
        self.frame: np.ndarray | None = None
        self.simplex: NelderMead | None = None
        self._asked = np.zeros(self.k)

    def _theta(self, y: np.ndarray) -> np.ndarray:
        return self.box.clip(self.start + self.step * (y @ self.frame))

    def ask(self, rng: np.random.Generator) -> np.ndarray:
        """The next policy to execute."""
        if self.frame is None:
            self.frame = np.linalg.qr(rng.normal(size=(self.box.dim, self.k)))[0].T
        if self.simplex is not None:
            self._asked = self.simplex.ask()
        else:
            self._asked = np.eye(self.k)[len(self.points) - 1]
        return self._theta(self._asked)

    def tell(self, score: float) -> None:
        """The score of the policy last asked."""
        if self.simplex is not None:
            self.simplex.tell(self._asked, score)
            return
        self.points.append(self._asked)
        self.scores.append(score)
        if len(self.points) == self.k + 1:
            unbounded = np.full(self.k, np.inf)
            self.simplex = NelderMead(np.array(self.points), np.array(self.scores), -unbounded, unbounded)


class PolicyLevel:
    """Executes episodes for the learner: every movement goes to memory with all outcomes it produced."""

    def __init__(self, env: CheckedEnvironment, memory: Memory, config: Config, rng: np.random.Generator):
        self.env, self.memory, self.config, self.rng = env, memory, config, rng
        self.box = env.policy_space
        self.spaces = env.outcome_spaces
        # the adaptive LWLR wants k distinct outcomes, and copies (a re-executed θ) are common among the nearest:
        # the episode's one query reads as many as the LWLR's first widening would (``neighbourhood``)
        self.k = max(N_LOCAL, config.k_neighbours * (WIDEN if distinct(config) else 1))

    def infer(self, space: str, goals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """L⁻¹ for a batch of goals: (policies, mask of goals with any stored outcome of ``space``)."""
        return infer(self.memory, space, goals, self.config, self.box)

    def competence(self, space: str, goal: np.ndarray) -> float:
        """γ(goal): the distance to the nearest stored outcome of ``space`` (1 if none); no movement is spent."""
        return gamma(self.memory, space, goal)

    def _score(self, space: str, goal: np.ndarray, out: Outcomes) -> float:
        value = out.get(space)
        return 1.0 if value is None else self.spaces[space].distance(goal, value)

    def _store(self, theta: np.ndarray, out: Outcomes, space: str, goal: np.ndarray,
               competence: Competence) -> float:
        movement = self.memory.add(theta, out)
        score = self._score(space, goal, out)
        if space in out:
            competence.add(score, movement)
        return score

    def _run_batch(self, space: str, goal: np.ndarray, thetas: np.ndarray) -> tuple[float, float]:
        """Independent movements executed in one batch; γ₂ from their distances computed at once."""
        gamma1 = gamma(self.memory, space, goal)
        outs = self.env.execute_batch(thetas)
        self.memory.add_batch(thetas, outs)
        hits = [out[space] for out in outs if space in out]
        if not hits:
            return gamma1, gamma1
        scores = np.atleast_1d(self.spaces[space].distance(np.array(hits), goal))
        return gamma1, min(gamma1, float(scores.min()))

    def random(self, space: str, goal: np.ndarray, n: int) -> tuple[float, float]:
        """n uniform movements (random motor babbling); returns (γ₁, γ₂) for the goal."""
        return self._run_batch(space, goal, self.box.sample(self.rng, n))

    def mimic(self, space: str, goal: np.ndarray, perceived: np.ndarray, n: int) -> tuple[float, float]:
        """The perceived demonstration exactly, then n − 1 copies perturbed by U(−ε, ε) (clipped)."""
        half = self.config.epsilon * self.box.width / 2
        noise = self.rng.uniform(-half, half, size=(n - 1, self.box.dim))
        thetas = np.vstack([perceived, self.box.clip(perceived + noise)])
        return self._run_batch(space, goal, thetas)

    def goal_directed(self, space: str, goal: np.ndarray, n: int) -> tuple[float, float]:
        """L⁻¹(goal) first; then Nelder–Mead on f(θ) = J(goal, M(θ)) mixed with global random movements.

        Each further movement is global (uniform θ) with probability
        ``0.8·(sigmoid((d̄₅ − tol)/scale) − 0.5) + 0.5``, else the next simplex evaluation. The simplex is
        started around θ₀ = L⁻¹(goal): θ₀ and θ₀ + step·d_i along a random orthonormal frame d_1…d_n,
        each vertex costing one real movement, then Nelder–Mead proper. A movement that does not produce
        the goal's type scores 1.
        """
        competence = Competence(self.memory, space, goal, self.k)
        gamma1 = competence.gamma
        start = self._inverse(space, goal, competence) if competence.dist else self.box.sample(self.rng)
        start_score = self._store(start, self.env.execute(start), space, goal, competence)
        search = LocalSearch(start, start_score, self.config.simplex_step * self.box.width / 2, self.box,
                             self.config.simplex_dim)
        for _ in range(n - 1):
            local = self.rng.random() >= self._p_global(competence.mean_nearest())
            theta = search.ask(self.rng) if local else self.box.sample(self.rng)
            score = self._store(theta, self.env.execute(theta), space, goal, competence)
            if local:
                search.tell(score)
        return gamma1, competence.gamma

    def _inverse(self, space: str, goal: np.ndarray, competence: Competence) -> np.ndarray:
        """L⁻¹(goal) from the episode's neighbours (the same computation as ``infer``; a second query only when
        the adaptive LWLR needs more distinct neighbours than the episode holds)."""
        first = (np.array([competence.dist]), np.array([competence.ids]), competence.points[None])
        dists, ids, outcomes = neighbours(self.memory, space, goal[None, :], self.config, first)
        return from_neighbours(self.spaces[space], goal[None, :], dists, outcomes,
                               self.memory.thetas.view()[np.maximum(ids, 0)], self.config, self.box)[0]

    def _p_global(self, mean_distance: float) -> float:
        return p_global(self.config, mean_distance)


def gamma(memory: Memory, space: str, goal: np.ndarray) -> float:
    """γ(goal) = min over memory of J(goal, τ): the distance to the nearest stored outcome of ``space``, 1 if none."""
    distance = memory.nearest_distance(space, goal)
    return 1.0 if distance == np.inf else distance


def p_global(config: Config, mean_distance: float) -> float:
    """The probability that the next movement is global (random): ``0.8·(sigmoid((d̄₅ − tol)/scale) − 0.5) + 0.5``."""
    z = min(max((mean_distance - config.local_tolerance) / config.local_scale, -700.0), 700.0)   # exp stays finite
    return 0.8 * (1.0 / (1.0 + math.exp(-z)) - 0.5) + 0.5
