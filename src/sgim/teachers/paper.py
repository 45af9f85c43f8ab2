"""The paper's three teachers for BallArm (SPEC §4): thrower, placer, placer_miscorresponding."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..environment import OutcomeSubset, execute_batch
from ..envs.ballarm import N_SEGMENTS, BallArm
from .scripted import Teacher

#: [unpublished] the placer's acceleration shape: net velocity zero, 6th and 7th entries non-zero
PLACER_SHAPE = (1.0, 1.0, 1.0, 0.0, 0.0, -1.5, -1.5)
N_PLACER_DEMOS = 32          # [unpublished] placing demonstrations, angles off the benchmark's
THROWER_MOVEMENTS = 5000     # [unpublished] length of the thrower's own SAGG-RIAC run
THROWER_CELL = 1.0           # [unpublished] thinning cell (metres); one demonstration per cell
MISPERCEIVED = (10, 12)      # θ indices of φ̈₆ and φ̈₇, perceived with the opposite sign
#: [unpublished] the thrower's own SAGG-RIAC run, written out so that tuning the learner's defaults never
#: changes the teacher (docs/decisions/ballarm.md, "Teachers")
THROWER_CONFIG = {"strategies": ["autonomous"], "inverse_model": "lwlr", "lwlr_policy_width": 0.1, "delta": 5,
                  "simplex_dim": 14, "lwlr_density": "fixed"}


def placer_policies(env: BallArm, angles: np.ndarray, shape: tuple[float, ...] = PLACER_SHAPE) -> np.ndarray:
    """Policies placing at each angle with null final velocity: equal durations T, accelerations s·shape.

    With every t_i = T, φ = s·T²·Σ_i (P_{i−1} + p_i/2) (P the running sum of the shape) and φ̇ = s·T·Σp = 0,
    so s follows from the angle in closed form.
    """
    p = np.asarray(shape, dtype=float)
    if p.shape != (N_SEGMENTS,) or abs(p.sum()) > 1e-12 or p[5] == 0 or p[6] == 0:
        raise ValueError(f"the placer's shape needs {N_SEGMENTS} entries summing to 0 with non-zero "
                         f"6th and 7th entries, got {list(shape)}")
    before = np.concatenate([[0.0], np.cumsum(p)[:-1]])
    gain = env.T ** 2 * float(np.sum(before + p / 2))
    scale = np.asarray(angles, dtype=float) / gain
    thetas = np.ones((len(scale), 2 * N_SEGMENTS))
    thetas[:, 0::2] = scale[:, None] * p[None, :] / env.A
    if np.abs(thetas).max() > 1:
        raise ValueError("the placer's accelerations exceed the policy box for these angles")
    return thetas


def miscorrespond(theta: np.ndarray) -> np.ndarray:
    """What the learner perceives of placer_miscorresponding: φ̈₆ and φ̈₇ with the opposite sign."""
    seen = np.array(theta, dtype=float)
    seen[list(MISPERCEIVED)] *= -1
    return seen


def thrower_policies(env: Any, seed: int, movements: int = THROWER_MOVEMENTS,
                     cell: float = THROWER_CELL) -> np.ndarray:
    """Demonstrations from our own SAGG-RIAC run on throwing goals, thinned to cover the throwing box.

    ``env`` is BallArm or any environment with a 2-D ``throw`` outcome (and optionally ``place``).

    The box is cut into cells of ``cell`` metres whose centres sit half a cell off the benchmark grid; in
    each cell the movement landing nearest its centre is kept. Movements that also place are left out:
    the thrower does not know how to place.
    """
    from ..config import Config
    from ..learner import SGIMACTS

    learner = SGIMACTS(OutcomeSubset(env, ["throw"]), [], Config(**THROWER_CONFIG), seed=seed)
    learner.run(movements)
    thetas = learner.memory.thetas.view().copy()
    outs = execute_batch(env, thetas)
    thrown = [i for i, out in enumerate(outs) if "throw" in out]        # a ball may also never land
    thetas, outs = thetas[thrown], [outs[i] for i in thrown]
    throws = np.array([out["throw"] for out in outs])
    space = env.outcome_spaces["throw"]
    keep = np.array(["place" not in out for out in outs]) & space.contains(throws)
    cells = np.minimum(np.floor((throws - space.low) / cell), np.ceil(space.width / cell) - 1).astype(int)
    n_cols = math.ceil(space.width[1] / cell)
    cell_id = cells[:, 0] * n_cols + cells[:, 1]
    centre = space.low + (cells + 0.5) * cell
    gap = space.distance(throws, centre)
    candidates = np.flatnonzero(keep)
    order = candidates[np.lexsort((gap[candidates], cell_id[candidates]))]
    first = np.concatenate([[True], cell_id[order][1:] != cell_id[order][:-1]])
    return thetas[np.sort(order[first])]


def paper_teachers(env: BallArm | None = None, seed: int = 0) -> list[Teacher]:
    """[thrower, placer, placer_miscorresponding] for BallArm; deterministic in ``seed``."""
    env = env if env is not None else BallArm()
    if not isinstance(env, BallArm):
        raise TypeError(f"paper_teachers needs a sgim.envs.BallArm, got {type(env).__name__}")
    angles = -math.pi + 2 * math.pi * (np.arange(N_PLACER_DEMOS) + 0.25) / N_PLACER_DEMOS
    placing = placer_policies(env, angles)
    return [
        Teacher("thrower", thrower_policies(env, seed), env=env),
        Teacher("placer", placing, env=env),
        Teacher("placer_miscorresponding", placing, env=env, correspondence=miscorrespond),
    ]
