"""PlanarArm's two teachers: an expert who reaches everywhere exactly, a novice who knows the front half, roughly."""

from __future__ import annotations

import numpy as np

from ..checks import number
from ..envs.planar_arm import PlanarArm, grid
from .scripted import Teacher


def planar_teachers(env: PlanarArm | None = None, seed: int = 0, expert_cell: float = 0.1,
                    novice_cell: float = 0.25, novice_noise: float = 0.1) -> list[Teacher]:
    """[expert, novice] for a PlanarArm; deterministic in ``seed``.

    expert: one demonstration per ``expert_cell`` cell of the whole hand box (cell centres half a cell off
        the benchmark grid, kept when reachable), each reaching its centre exactly at full gain; ``seed``
        picks among the redundant postures (elbow up or down) of each.
    novice: knows only the half of the workspace in front of the base (x ≥ 0), on a coarser grid
        (``novice_cell``), and is imprecise: it executes its intended policy plus Gaussian noise of
        standard deviation ``novice_noise`` (in units of the policy box's half-width), so its
        demonstrations land off its grid (their outcomes are what they really produce).
    """
    env = env if env is not None else PlanarArm()
    if not isinstance(env, PlanarArm):
        raise TypeError(f"planar_teachers needs a sgim.envs.PlanarArm, got {type(env).__name__}")
    for name, value in (("expert_cell", expert_cell), ("novice_cell", novice_cell)):
        number(value, name, low=0.0, low_open=True, accepted="a positive number of metres")
    number(novice_noise, "novice_noise", low=0.0)
    rng = np.random.default_rng(seed)
    hand = env.outcome_spaces["hand"]

    def reaching(cell: float, keep) -> np.ndarray:
        centres = grid(hand.low, hand.high, cell, offset=cell / 2)
        centres = centres[keep(centres)]
        q, reached = env.solve_hand(centres, rng, candidates=8)
        return env.policy_for(q[reached])

    expert = reaching(expert_cell, lambda c: np.ones(len(c), bool))
    intended = reaching(novice_cell, lambda c: c[:, 0] >= 0)
    novice = env.policy_space.clip(intended + novice_noise * rng.standard_normal(intended.shape))
    return [Teacher("expert", expert, env=env), Teacher("novice", novice, env=env)]
