"""Teachers who know tools, for ArmToolsToys: two stick users and one who only moves the hand.

- ``stick1_user`` grasps stick 1 and sweeps its end to each point of a grid over the stick's reach, once
  directly and once through magnet 1 (which it then carries to that point): it can demonstrate stick-1 and
  magnet-1 outcomes.
- ``stick2_user`` does the same with stick 2 and scratch 1.
- ``hand_only`` demonstrates hand movements that touch no stick: uniform movements that leave both sticks at
  rest, one per cell of the hand's final position.

The stick users' demonstrations are scripted (``sgim.envs.armtoolstoys_moves``) and do not depend on the
seed; ``seed`` draws the hand-only teacher's movements. Every demonstration's outcomes are what executing it
gives.
"""

from __future__ import annotations

import math

import numpy as np

from ..checks import number
from ..envs.armtoolstoys import ArmToolsToys, scripted_movements
from .scripted import Teacher

STICK_CELL = 0.15          # [unpublished] grid step of the stick users' sweep targets
HAND_CANDIDATES = 4000     # [unpublished] uniform movements the hand-only teacher chooses from
HAND_CELL = 0.1            # [unpublished] one hand-only demonstration per cell of the final hand position


def hand_only_policies(env: ArmToolsToys, seed: int, candidates: int = HAND_CANDIDATES,
                       cell: float = HAND_CELL) -> np.ndarray:
    """Uniform movements moving no stick, thinned to the first one per ``cell`` of the hand's last position."""
    thetas = env.policy_space.sample(np.random.default_rng(seed), candidates)
    rest = env.execute(np.zeros(env.policy_space.dim))
    outs = env.execute_batch(thetas)
    still = np.array([np.array_equal(o["stick1"], rest["stick1"]) and np.array_equal(o["stick2"], rest["stick2"])
                      for o in outs])
    last = np.array([o["hand"][12:14] for o in outs])
    cells = np.floor((last + 1.0) / cell).astype(int)
    cell_id = cells[:, 0] * (math.ceil(2.0 / cell) + 1) + cells[:, 1]
    kept = np.flatnonzero(still)
    _, first = np.unique(cell_id[kept], return_index=True)
    return thetas[np.sort(kept[first])]


def armtoolstoys_teachers(env: ArmToolsToys | None = None, seed: int = 0, stick_cell: float = STICK_CELL,
                          hand_cell: float = HAND_CELL) -> list[Teacher]:
    """[stick1_user, stick2_user, hand_only] for ArmToolsToys; deterministic in ``seed``."""
    env = env if env is not None else ArmToolsToys()
    if not isinstance(env, ArmToolsToys):
        raise TypeError(f"armtoolstoys_teachers needs a sgim.envs.ArmToolsToys, got {type(env).__name__}")
    for name, value in (("stick_cell", stick_cell), ("hand_cell", hand_cell)):
        number(value, name, low=0.0, low_open=True)
    return [Teacher("stick1_user", scripted_movements(0, stick_cell, 0.0), env=env),
            Teacher("stick2_user", scripted_movements(1, stick_cell, 0.0), env=env),
            Teacher("hand_only", hand_only_policies(env, seed, cell=hand_cell), env=env)]
