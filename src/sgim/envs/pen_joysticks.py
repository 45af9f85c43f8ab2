"""PenJoysticks: SGIM-PB's world of a pen, two joysticks and a video-game character
(shared/design/PROCEDURES.md §3).

A planar 3-link arm (links 0.5, 0.3, 0.2; base at the origin; rest posture pointing straight up, tip at
(0, 1)) executes **sequences** of 1 to ``max_length`` primitives. A primitive θ ∈ [-1, 1]⁹ is, for each
joint, a final angle and two via weights, over 50 steps. The tip can grasp a pen lying at (−0.4, 0.6) or
one of two joysticks whose handles rest at (∓0.3, 0.9), each on a lever of reach 0.2 around a base 0.1
below its handle; both joysticks together drive a game character.

Outcome spaces (a type is absent from the outcome when its object did not move; every box is [-1, 1]ⁿ):

- ``tip`` (2): the tip's final position; always produced.
- ``pen`` (2): the pen's final position; produced when the pen was grasped in the sequence.
- ``draw`` (4): (start x, start y, end x, end y) of the last stroke the pen drew; produced with ``pen``.
- ``j1``, ``j2`` (2 each): the joystick's final deflection, (handle − lever base) / lever reach, in the unit
  disc (at rest (0, 0.5)); produced when that joystick was grasped in the sequence.
- ``game`` (2): the character's position (j1's x deflection, j2's y deflection); produced only when both
  joysticks were grasped in the sequence. One primitive holds at most one object, so one primitive can
  never produce it.

Where PROCEDURES.md leaves the rule open, this module decides [ours]:

- **Layout of θ**: θ[0:3] are the final angles q₁ᶠ, q₂ᶠ, q₃ᶠ (units of π); θ[3:9] the via weights joint by
  joint, (w₁,₁, w₁,₂, w₂,₁, w₂,₂, w₃,₁, w₃,₂).
- **Trajectory**: qⱼ(τ) = qⱼ⁰ (1 − s) + qⱼᶠ s + 0.5 (wⱼ,₁ sin πτ + wⱼ,₂ sin 2πτ), s = 3τ² − 2τ³, τ = t/49,
  clipped to [-1, 1]: PROCEDURES.md's qⱼ⁰ + (qⱼᶠ − qⱼ⁰) s written so that both ends are exact in floating
  point, with sin πτ and sin 2πτ exactly 0 at τ = 0 and 1. So a primitive's first step is its start
  posture and its last step its final angles θ[0:3], where the next primitive starts.
- **Grasping** is tested at every step of every primitive, the first included, after the tip has moved:
  when the arm holds nothing, the nearest object within ``GRASP_DISTANCE`` (≤; ties in the order pen, j1,
  j2) is grasped. Until that step nothing moves, so the grasp is decided on the objects' positions at the
  start of the primitive. Testing the first step means that an object released under the tip at the end of
  one primitive is grasped again by the next: that is what lets two "move the pen" primitives draw a stroke
  from the first one's end to the second one's (the draw teacher's decomposition). It also means that once
  the pen has been grasped, every later primitive of the sequence starts on it and takes it along: the pen
  then ends at the final tip, and ``draw`` is the last primitive's stroke, from its start to its end. A
  joystick released with the tip on its handle is likewise taken along by the next primitive, so a
  sequence that must leave a joystick deflected and go on ends that primitive with the tip off the
  handle: the lever pushed to its stop, the tip past the handle (the game teacher's decomposition,
  ``sgim.teachers.pen_joysticks``).
- **Holding**: from the grasp step on, the pen is at the tip (it snaps to it) and a joystick's handle is
  the tip projected onto its lever's disc. Both are released at the end of the primitive and stay (no
  spring): a held object's final position is that of the primitive's last tip, or its projection.
- **Stroke**: the pen draws while held; a stroke runs from the pen's position at the grasp step (the tip's)
  to where it is dropped. ``draw`` is the last stroke of the sequence.
- **Moved**: an object moved in a sequence when it was grasped at least once in it (a grasp puts it at
  the tip, which is then always off its former position but for a set of measure zero).

The sequence contract (the learner relies on these names): ``policy_space`` is the primitive box,
``max_length`` the longest sequence; ``execute_sequence`` runs one sequence from the initial state,
``execute_sequences`` a batch (vectorised, one group per length), ``execute``/``execute_batch``
one-primitive sequences. The state is exposed: ``execute_sequence(thetas)`` is exactly ``initial_state()``
folded through ``step`` over the primitives, then ``outcomes``.

    >>> import numpy as np
    >>> env = PenJoysticks()
    >>> env.execute(np.r_[0.5, 0.0, 0.0, np.zeros(6)])["tip"].round(12).tolist()   # stay at rest
    [0.0, 1.0]
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import numpy as np

from ..spaces import Box, OutcomeSpace
from . import pen_joysticks_moves as moves
from . import pen_joysticks_world as world
from .pen_joysticks_world import MAX_LENGTH, SPACE_DIMS, State

BENCHMARK_STEP = 0.25        # grid step of the 2-D spaces' goals, half a step off 0 [ours]
DRAW_POINTS = 0.5            # grid step (through 0) of the strokes' ends among the draw goals [ours]
GAME_FREE_J1_Y = 0.0         # the game decomposition's free coordinate of j1 (its y deflection) [ours]

Outcomes = dict[str, np.ndarray]


def game_decomposition(goal: np.ndarray) -> tuple[str, np.ndarray, str, np.ndarray]:
    """ω_game = (x, y) → (j2 at (−√(1 − y²), y), then j1 at (x, 0)).

    j2 goes first, pushed to its stop on the side facing j1: the tip ends past the handle, so the second
    primitive does not take j2 along, and its way to j1 leads away from j2's handle. j1 comes second; its
    free coordinate, the y deflection, is ``GAME_FREE_J1_Y`` (centred, reachable for every x).
    """
    x, y = np.clip(np.asarray(goal, dtype=float), -1.0, 1.0)
    return "j2", np.array([-np.sqrt(1.0 - y * y), y]), "j1", np.array([x, GAME_FREE_J1_Y])


def draw_decomposition(goal: np.ndarray) -> tuple[str, np.ndarray, str, np.ndarray]:
    """ω_draw = (a, b) → (pen at a, then pen at b): the second primitive takes the pen up where the first
    dropped it, under the tip, and draws the stroke a → b."""
    goal = np.asarray(goal, dtype=float)
    return "pen", goal[:2].copy(), "pen", goal[2:].copy()


class PenJoysticks:
    """The pen-and-joysticks world; sequences of up to ``max_length`` primitives (see the module docstring).

    Args:
        max_length: the longest sequence ``execute_sequence`` accepts [4, ours].
    """

    max_length: int = MAX_LENGTH

    def __init__(self, max_length: int = MAX_LENGTH):
        if isinstance(max_length, bool) or not isinstance(max_length, int | np.integer) or max_length < 1:
            raise ValueError(f"max_length must be an integer >= 1, got {max_length!r}")
        self.max_length = int(max_length)
        self.policy_space = Box(-np.ones(9), np.ones(9))
        self.outcome_spaces = {name: OutcomeSpace(-np.ones(dim), np.ones(dim)) for name, dim in SPACE_DIMS.items()}

    def params(self) -> dict[str, int]:
        """The constructor arguments, for records and manifests."""
        return {"max_length": self.max_length}

    def initial_state(self) -> State:
        """The state every sequence starts from: rest posture, every object at rest, nothing grasped."""
        return world.initial_states(1)[0]

    def step(self, state: State, theta: np.ndarray) -> State:
        """The state after one primitive θ (shape (9,)) from ``state``; pure (``state`` is not changed)."""
        theta = self._primitive(theta)
        return world.step_states(_batch(state), theta[None])[0]

    def outcomes(self, state: State) -> Outcomes:
        """The outcomes of the sequence that led to ``state`` (the types not produced left out)."""
        return world.outcome_dicts(_batch(state))[0]

    def execute_sequence(self, thetas: np.ndarray) -> Outcomes:
        """Run a sequence of primitives, shape (L, 9) with 1 ≤ L ≤ ``max_length``, from the initial state."""
        return self.execute_sequences([thetas])[0]

    def execute_sequences(self, sequences: Sequence[np.ndarray]) -> list[Outcomes]:
        """Run a batch of sequences (each (L, 9), lengths may differ); vectorised over the sequences of
        each length."""
        arrays = [self._sequence(thetas, i) for i, thetas in enumerate(sequences)]
        lengths = np.array([len(a) for a in arrays], dtype=int)
        results: list[Outcomes] = [{} for _ in arrays]
        for length in np.unique(lengths):
            members = np.flatnonzero(lengths == length)
            batch = np.stack([arrays[i] for i in members])
            states = world.initial_states(len(members))
            for k in range(length):
                states = world.step_states(states, batch[:, k])
            for i, out in zip(members, world.outcome_dicts(states), strict=True):
                results[i] = out
        return results

    def execute(self, theta: np.ndarray) -> Outcomes:
        """One primitive θ (shape (9,)) as a sequence of length 1: ``execute_sequence(theta[None])``."""
        return self.execute_sequence(self._primitive(theta)[None])

    def execute_batch(self, thetas: np.ndarray) -> list[Outcomes]:
        """``execute`` for each row of an (n, 9) array, vectorised."""
        thetas = self.policy_space.check(thetas).reshape(-1, self.policy_space.dim)
        return world.outcome_dicts(world.step_states(world.initial_states(len(thetas)), thetas))

    def benchmark(self) -> dict[str, np.ndarray]:
        """Evaluation goals on grids, restricted to what the teachers' scripted moves show reachable.

        The grid of the 2-D spaces is the points (k + ½)·``BENCHMARK_STEP`` of [-1, 1]², half a step off the
        teachers' grids; a goal is kept when the teachers' scripted grasp-and-move primitive
        (``pen_joysticks_moves``) aimed at it, executed from rest, reaches it:

        - ``tip`` and ``pen``: the points to which the pen can be carried (the tip carries it): 52 goals each.
        - ``j1``, ``j2``: the deflections strictly inside the disc to which the joystick can be moved: 44 each.
        - ``draw``: the strokes a → b, a ≠ b, between the 9 points of the grid of step ``DRAW_POINTS``
          through 0 to which the pen can be carried: 72 goals.
        - ``game``: the character positions whose two sub-goals of ``game_decomposition`` (j2 pushed to its
          stop, then j1) can each be reached that way: 48 goals (y ≤ 0.375: higher, j2's stop is out of
          the arm's reach with the tip past the handle).

        312 goals in all, never "what random babbling reached"; fixed; computed once (cached).
        """
        return {k: v.copy() for k, v in _benchmark().items()}

    def _primitive(self, theta: np.ndarray) -> np.ndarray:
        values = np.asarray(theta, dtype=float)
        if values.shape != (self.policy_space.dim,):
            raise ValueError(f"a primitive has shape ({self.policy_space.dim},), got {values.shape}")
        return self.policy_space.check(values)

    def _sequence(self, thetas: np.ndarray, index: int) -> np.ndarray:
        values = np.asarray(thetas, dtype=float)
        if values.ndim != 2 or values.shape[1] != self.policy_space.dim or not 1 <= len(values) <= self.max_length:
            raise ValueError(f"sequence {index} must have shape (L, {self.policy_space.dim}) with 1 <= L <= "
                             f"max_length = {self.max_length}, got {values.shape}")
        return self.policy_space.check(values, name=f"sequence {index}")

    def __repr__(self) -> str:
        return f"PenJoysticks(max_length={self.max_length})"


def _batch(state: State) -> State:
    """One sequence's state as a batch of one."""
    return State(state.posture[None], state.objects[None], state.grasped[None], state.stroke[None])


@lru_cache(maxsize=1)
def _benchmark() -> dict[str, np.ndarray]:
    axis = np.arange(-1.0 + BENCHMARK_STEP / 2, 1.0, BENCHMARK_STEP)
    square = np.stack(np.meshgrid(axis, axis, indexing="ij"), axis=-1).reshape(-1, 2)
    _, carried = moves.pen_moves(square)
    goals = {"tip": square[carried], "pen": square[carried]}
    inside = square[np.linalg.norm(square, axis=1) < 1.0]
    for lever, name in ((0, "j1"), (1, "j2")):
        _, moved = moves.joystick_moves(lever, inside)
        goals[name] = inside[moved]
    ends = moves.disc_grid(DRAW_POINTS)
    ends = ends[moves.pen_moves(ends)[1]]
    goals["draw"] = np.array([np.concatenate([a, b]) for i, a in enumerate(ends) for j, b in enumerate(ends)
                              if i != j])
    parts = [game_decomposition(goal) for goal in square]
    first = np.zeros(len(square), dtype=bool)
    first[moves.joystick_moves(1, np.array([p[1] for p in parts]))[1]] = True
    second = np.zeros(len(square), dtype=bool)
    second[moves.joystick_moves(0, np.array([p[3] for p in parts]))[1]] = True
    goals["game"] = square[first & second]
    return {name: goals[name] for name in SPACE_DIMS}
