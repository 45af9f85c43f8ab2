"""ArmToolsToys: the 2-D tool-use world of the goal-exploration literature (shared/design/ARMTOOLSTOYS.md).

A 3-link arm with a gripper can grasp one of two sticks; stick 1's end captures magnet 1 and stick 2's end
captures scratch 1, which then follow it. Four toys and four objects never move; a cat and a dog walk at
random. A policy θ ∈ [-1, 1]^20 is 5 Gaussian basis weights for each of 4 motor dimensions over 50 steps.

Every movement produces every outcome space ("module"): each object's trajectory at steps 0, 10, 20, 30
and 40, sample-major — ``hand`` (x, y, gripper) × 5 in [-1, 1]^15 and, in [-1.5, 1.5]^10, (x, y) × 5 of
``stick1``, ``stick2`` (the sticks' ends), ``magnet1``–``magnet3``, ``scratch1``–``scratch3``, ``cat``,
``dog`` and ``static1``–``static4``.

The cat's and dog's steps are random, yet ``execute`` is deterministic: a movement's increments come from
its own generator, ``np.random.default_rng([seed, *w])`` with ``w`` the four 32-bit words of the BLAKE2b-128
digest of θ's float64 bytes (−0.0 read as 0.0) and ``seed`` the environment's ``seed``. The same θ and seed
always give the same walk; another seed gives the distractors other walks.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..checks import number
from ..exploration import Grid
from ..spaces import Box, OutcomeSpace
from . import armtoolstoys_moves as moves
from .armtoolstoys_drawing import Drawing
from .armtoolstoys_walks import Walks
from .armtoolstoys_world import ANIMAL_STEP, LAST_STEP, N_BASES, N_MOTORS, OBSERVED, TOYS, observe

#: module name → its columns in one observation of 31 numbers
MODULES: dict[str, tuple[int, ...]] = {
    "hand": (0, 1, 2), "stick1": (3, 4), "stick2": (5, 6),
    "magnet1": (7, 8), "magnet2": (9, 10), "magnet3": (11, 12),
    "scratch1": (13, 14), "scratch2": (15, 16), "scratch3": (17, 18),
    "cat": (19, 20), "dog": (21, 22),
    "static1": (23, 24), "static2": (25, 26), "static3": (27, 28), "static4": (29, 30),
}
#: where each module's sample-major trajectory sits in one observation's 5 × 31 numbers, modules in order
_GATHER = np.concatenate([(np.arange(len(OBSERVED))[:, None] * 31 + np.array(cols)).reshape(-1)
                          for cols in MODULES.values()])
_ENDS = np.cumsum([len(cols) * len(OBSERVED) for cols in MODULES.values()]).tolist()
_SLICES = {name: (end - len(cols) * len(OBSERVED), end)
           for (name, cols), end in zip(MODULES.items(), _ENDS, strict=True)}
EXTENT = 1.5                                   # objects' boxes [-1.5, 1.5]²; the hand's is [-1, 1]
GRID_CELLS = 100
BENCHMARK_RANDOM = 32                          # [unpublished] random movements of the benchmark
BENCHMARK_STEP = 0.4                           # [unpublished] grid step of the benchmark's stick targets
BENCHMARK_CAP = 64                             # [unpublished] most goals per module (a fixed subsample)


class ArmToolsToys(Drawing):
    """The tool-use world; ``seed`` chooses the distractors' random walks (see the module docstring). It draws
    itself for ``sgim teach`` (``sgim.envs.armtoolstoys_drawing``).

    Args:
        seed: seed of the cat's and dog's walks, combined with each movement's θ [0].
    """

    #: every outcome is 5 samples in time order and θ is 5 blocks of weights in time order (``sgim.imgep``)
    trajectory_samples = len(OBSERVED)

    def __init__(self, seed: int = 0):
        self.seed = number(seed, "seed", low=0, integer=True)
        self.policy_space = Box(-np.ones(N_BASES * N_MOTORS), np.ones(N_BASES * N_MOTORS))
        samples = len(OBSERVED)
        self.outcome_spaces = {
            name: OutcomeSpace(-np.ones(3 * samples), np.ones(3 * samples)) if name == "hand"
            else OutcomeSpace(np.full(2 * samples, -EXTENT), np.full(2 * samples, EXTENT))
            for name in MODULES}
        self._walks = Walks(self.seed, ANIMAL_STEP, (LAST_STEP + 1, 2, 2))

    def params(self) -> dict[str, int]:
        """The constructor arguments, for records and manifests."""
        return {"seed": self.seed}

    def animal_steps(self, thetas: np.ndarray) -> np.ndarray:
        """(m, steps, 2, 2) random-walk increments of the cat and the dog, one generator per movement."""
        return self._walks(thetas)

    def observe(self, thetas: np.ndarray) -> np.ndarray:
        """(m, 5, 31) observations of an (m, 20) array of policies."""
        thetas = self.policy_space.check(thetas).reshape(-1, self.policy_space.dim)
        return observe(thetas, self.animal_steps(thetas))

    def execute_batch(self, thetas: np.ndarray) -> list[dict[str, np.ndarray]]:
        """``execute`` for each row of an (m, 20) array, vectorised over the batch."""
        observations = self.observe(thetas)
        flat = observations.reshape(len(observations), -1)[:, _GATHER]     # every module, contiguous
        return [{name: row[start:stop] for name, (start, stop) in _SLICES.items()} for row in flat]

    def execute(self, theta: np.ndarray) -> dict[str, np.ndarray]:
        """One movement θ (shape (20,), in [-1, 1]) → every module's 5-sample trajectory."""
        values = np.asarray(theta, dtype=float)
        if values.shape != (self.policy_space.dim,):
            self.policy_space.check(values)
            raise ValueError(f"execute takes one policy of shape ({self.policy_space.dim},), got {values.shape}")
        return self.execute_batch(values[None, :])[0]

    def outcome_range(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Bounds every outcome satisfies: the hand within reach 1 (gripper ±1), sticks and toys within 1.5 of
        the base; the cat's and dog's random walks are unbounded."""
        ranges = {name: (space.low.copy(), space.high.copy()) for name, space in self.outcome_spaces.items()}
        ranges["cat"] = ranges["dog"] = (np.full(10, -np.inf), np.full(10, np.inf))
        return ranges

    def exploration_grids(self) -> dict[str, Grid]:
        """Per module, 100 × 100 cells over [-1.5, 1.5]² of the object's (x, y) at the last sample (step 40)."""
        grids = {}
        for name, cols in MODULES.items():
            last = len(cols) * (len(OBSERVED) - 1)
            grids[name] = Grid((last, last + 1), [-EXTENT] * 2, [EXTENT] * 2, [GRID_CELLS] * 2)
        return grids

    def benchmark(self) -> dict[str, np.ndarray]:
        """Reachable evaluation goals: per module, the distinct outcomes of a fixed set of movements.

        The movements are ``BENCHMARK_RANDOM`` uniform policies (generator seeded 0) and, for each stick,
        scripted sweeps (``armtoolstoys_moves``) to a grid of targets of step ``BENCHMARK_STEP``, half a step off
        the teachers' grid, directly and through the stick's toy. So the hand has varied goals, the sticks
        and the two movable toys reachable moved trajectories plus their rest, and an object that never moves
        its rest trajectory alone; a module with more than ``BENCHMARK_CAP`` distinct outcomes keeps a fixed
        subsample of that many. Fixed for a given ``seed``; computed once (cached).
        """
        return {k: v.copy() for k, v in _benchmark(self.seed).items()}

    def __repr__(self) -> str:
        return f"ArmToolsToys(seed={self.seed})"


def scripted_movements(stick: int, step: float, offset: float) -> np.ndarray:
    """Sweeps of stick ``stick`` (0 or 1) to the targets of ``moves.grid(step, offset)``, directly and through
    its toy (magnet 1 for stick 1, scratch 1 for stick 2)."""
    targets = moves.grid(step, offset)
    return np.concatenate([moves.sweeps(stick, targets, via) for via in (None, TOYS[stick])])


@lru_cache(maxsize=4)
def _benchmark(seed: int) -> dict[str, np.ndarray]:
    env = ArmToolsToys(seed)
    thetas = np.concatenate([env.policy_space.sample(np.random.default_rng(0), BENCHMARK_RANDOM),
                             *(scripted_movements(stick, BENCHMARK_STEP, BENCHMARK_STEP / 2) for stick in (0, 1))])
    outs = env.execute_batch(thetas)
    rng = np.random.default_rng(0)
    goals = {}
    for name in MODULES:
        distinct = np.unique(np.array([out[name] for out in outs]), axis=0)
        keep = np.sort(rng.choice(len(distinct), BENCHMARK_CAP, replace=False)) if len(distinct) > BENCHMARK_CAP \
            else np.arange(len(distinct))
        goals[name] = distinct[keep]
    return goals
