"""MujocoArm's three teachers (needs the mujoco extra), in the paper's spirit: thrower, placer, placer_miscorresponding.

thrower — demonstrations from our own SAGG-RIAC run on throwing goals only (``thrower_movements``
    movements, fixed seed), thinned to one per ``thrower_cell`` of the throwing box (the BallArm thrower's
    procedure, ``sgim.teachers.paper.thrower_policies``); movements that also place are left out: it does
    not know how to place. Built in memory each time (nothing is cached on disk).
placer — scripted: for points along the shelf (half a benchmark step off the placing benchmark), the hand
    is driven straight to the posture pointing down 2 mm over the point and lets go at the end of the
    movement; its demonstrations that do leave the ball there at rest are kept. It shows the rare outcome:
    random movements leave the ball on the shelf in 0.07 % of movements.
placer_miscorresponding — the placer's demonstrations, but the learner perceives the elbow mirrored: the
    elbow's basis weights (its displacement from the start posture) with the opposite sign, as when
    watching a robot whose elbow bends the other way. Mimicry repeats the mirrored movement, which puts the
    hand elsewhere; emulation uses only the demonstrated outcome and is unaffected.
"""

from __future__ import annotations

import numpy as np

from ..checks import number
from ..envs.mujoco.arm import PLACE_STEP, MujocoArm
from .paper import thrower_policies
from .scripted import Teacher

ELBOW = 1                  # actuator index of the elbow in arm.xml
THROWER_MOVEMENTS = 600    # [unpublished] length of the thrower's own SAGG-RIAC run (kept small: real physics)
THROWER_CELL = 0.5         # [unpublished] thinning cell of the thrower's demonstrations (m)


def mirrored_elbow(env: MujocoArm):
    """The correspondence of placer_miscorresponding: the elbow's weights perceived with the opposite sign."""
    columns = np.arange(ELBOW * env.basis, (ELBOW + 1) * env.basis)

    def perceive(theta: np.ndarray) -> np.ndarray:
        seen = np.array(theta, dtype=float)
        seen[columns] *= -1
        return seen

    return perceive


def placer_policies(env: MujocoArm) -> np.ndarray:
    """The scripted placer's demonstrations that really leave the ball at rest where they aim."""
    points = env.shelf_points(offset=PLACE_STEP / 2)
    thetas = env.placing_policies(points)
    outs = env.execute_batch(thetas)
    placed = [i for i, (out, aim) in enumerate(zip(outs, points, strict=True))
              if "place" in out and abs(out["place"][0] - aim) < 0.01]
    return thetas[placed]


def mujoco_arm_teachers(env: MujocoArm | None = None, seed: int = 0, thrower_movements: int = THROWER_MOVEMENTS,
                        thrower_cell: float = THROWER_CELL) -> list[Teacher]:
    """[thrower, placer, placer_miscorresponding] for a MujocoArm; deterministic in ``seed``."""
    env = env if env is not None else MujocoArm()
    if not isinstance(env, MujocoArm):
        raise TypeError(f"mujoco_arm_teachers needs a sgim.envs.MujocoArm, got {type(env).__name__}")
    number(thrower_movements, "thrower_movements", low=20, integer=True)
    placing = placer_policies(env)
    thrower = thrower_policies(env, seed, movements=thrower_movements, cell=thrower_cell)
    return [Teacher("thrower", thrower, env=env), Teacher("placer", placing, env=env),
            Teacher("placer_miscorresponding", placing, env=env, correspondence=mirrored_elbow(env))]

