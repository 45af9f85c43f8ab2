"""Teachers for PenJoysticks: a policy teacher per object, and the procedural teachers of ``game`` and ``draw``.

Policy teachers (``sgim.Teacher``; one-primitive demonstrations, scripted in ``sgim.envs.pen_joysticks_moves``):

- ``pen_user`` grasps the pen and carries it to each point of a grid of step ``pen_cell`` within reach.
- ``j1_user`` and ``j2_user`` grasp their joystick and move it to each deflection of a grid of step
  ``joystick_cell`` strictly inside the lever's disc (the tip ends on the handle), and push it to its stop
  at the rim points whose x or y is on that grid (the tip ends past the handle). Their primitives grasp
  late and are chosen to work also from where the other joystick user's pushes towards them leave the arm.

Every demonstration is kept only when executing it from rest leaves its object within 0.01 of its target;
its outcomes are what executing it gives. The demonstrations do not depend on ``seed`` (accepted for the
teacher-factory protocol).

Procedural teachers (``sgim.teachers.ProceduralTeacher``; they answer a goal with a decomposition into two
sub-goals, which the learner reaches with its own policies):

- ``game_expert``: ω_game = (x, y) → (j2 at (−√(1 − y²), y), then j1 at (x, 0)) — j2 pushed to its stop
  on the side facing j1, so that the move of j1 neither takes j2 along nor passes its handle; j1's free
  coordinate centred (``sgim.envs.pen_joysticks.game_decomposition``).
- ``draw_expert``: (a, b) → (pen at a, then pen at b); the second move takes the pen up where the first
  dropped it (``draw_decomposition``).

``pen_joysticks_teachers`` gives all five (``procedural=False``: the three policy teachers only).
"""

from __future__ import annotations

import math

from ..envs import pen_joysticks_moves as moves
from ..envs.pen_joysticks import PenJoysticks, draw_decomposition, game_decomposition
from .procedural import ProceduralTeacher
from .scripted import Teacher

MIN_CELL = 0.05            # smaller target grids would hold thousands of demonstrations


def _check_env(env: PenJoysticks | None, who: str) -> PenJoysticks:
    env = env if env is not None else PenJoysticks()
    if not isinstance(env, PenJoysticks):
        raise TypeError(f"{who} needs a sgim.envs.PenJoysticks, got {type(env).__name__}")
    return env


def pen_joysticks_teachers(env: PenJoysticks | None = None, seed: int = 0, pen_cell: float = moves.PEN_CELL,
                           joystick_cell: float = moves.JOYSTICK_CELL,
                           procedural: bool = True) -> list[Teacher | ProceduralTeacher]:
    """[pen_user, j1_user, j2_user, game_expert, draw_expert] for PenJoysticks (without the last two when
    ``procedural`` is False; scripted: ``seed`` changes nothing)."""
    env = _check_env(env, "pen_joysticks_teachers")
    for name, value in (("pen_cell", pen_cell), ("joystick_cell", joystick_cell)):
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value) \
                or not MIN_CELL <= value <= 1.0:
            raise ValueError(f"{name} must be a number in [{MIN_CELL}, 1], got {value!r}")
    if not isinstance(procedural, bool):
        raise ValueError(f"procedural must be true or false, got {procedural!r}")
    policy = [Teacher("pen_user", moves.pen_primitives(float(pen_cell)), env=env),
              Teacher("j1_user", moves.joystick_primitives(0, float(joystick_cell)), env=env),
              Teacher("j2_user", moves.joystick_primitives(1, float(joystick_cell)), env=env)]
    return [*policy, *(pen_joysticks_procedural_teachers(env) if procedural else [])]


def pen_joysticks_procedural_teachers(env: PenJoysticks | None = None) -> list[ProceduralTeacher]:
    """[game_expert, draw_expert] for PenJoysticks."""
    env = _check_env(env, "pen_joysticks_procedural_teachers")
    return [ProceduralTeacher("game_expert", {"game": lambda goal, rng: game_decomposition(goal)}, env.outcome_spaces),
            ProceduralTeacher("draw_expert", {"draw": lambda goal, rng: draw_decomposition(goal)}, env.outcome_spaces)]
