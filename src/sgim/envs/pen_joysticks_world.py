"""The physics of PenJoysticks, vectorised over a batch of sequences (the rules are stated in
``sgim.envs.pen_joysticks``).

Angles are in units of π; lengths in the world's units (the arm is 1 long). A batch of states is a
``State`` whose arrays have a leading batch axis; ``step_states`` runs one primitive for each.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

N_JOINTS = 3
LINKS = np.array([0.5, 0.3, 0.2])                      # link lengths [ours]
REST_POSTURE = np.array([0.5, 0.0, 0.0])               # joint angles in units of π: pointing up [ours]
N_STEPS = 50                                           # steps of a primitive, τ = t / 49 [ours]
VIA_GAIN = 0.5                                         # scale of the via terms [ours]
MAX_LENGTH = 4                                         # primitives in the longest sequence [ours]
PEN_REST = np.array([-0.4, 0.6])                       # [ours]
HANDLES_REST = np.array([[-0.3, 0.9], [0.3, 0.9]])     # joystick handles at rest, J₁ and J₂ [ours]
LEVER_REACH = 0.2                                      # a handle moves in the disc of this radius [ours]
LEVER_BASES = HANDLES_REST - np.array([0.0, 0.1])      # J_k − (0, 0.1) [ours]
GRASP_DISTANCE = 0.02                                  # [ours] (0.05 made game 3.7 % of random sequences)
OBJECTS = ("pen", "j1", "j2")                          # object order: state rows, grasp ties
PEN, J1, J2 = range(3)

TAU = np.arange(N_STEPS) / (N_STEPS - 1)
SMOOTH = 3 * TAU ** 2 - 2 * TAU ** 3                   # exactly 0 and 1 at the ends
_SINES = np.stack([np.sin(np.pi * TAU), np.sin(2 * np.pi * TAU)], axis=-1)
_SINES[[0, -1]] = 0.0                                  # sin π and sin 2π are 1e-16 in floating point
VIA_BASES = VIA_GAIN * _SINES                          # (steps, 2): 0.5 sin πτ, 0.5 sin 2πτ

SPACE_DIMS = {"tip": 2, "pen": 2, "draw": 4, "j1": 2, "j2": 2, "game": 2}


@dataclass(frozen=True)
class State:
    """The world between primitives: what the next primitive starts from.

    One sequence's state has the shapes below; a batch of states has one more leading axis. Nothing is
    held between primitives (every primitive releases at its end), so the state needs no "held" field.

    Attributes:
        posture: (3,) joint angles in units of π.
        objects: (3, 2) positions of the pen and the two joystick handles.
        grasped: (3,) whether each object was grasped so far in the sequence (the object "moved").
        stroke: (4,) start (x, y) and end (x, y) of the pen's last stroke (zeros before the first).
    """

    posture: np.ndarray
    objects: np.ndarray
    grasped: np.ndarray
    stroke: np.ndarray

    def __getitem__(self, index) -> State:
        """The state(s) of a batch at ``index`` (an int or an index array)."""
        return State(self.posture[index], self.objects[index], self.grasped[index], self.stroke[index])


def initial_states(n: int) -> State:
    """``n`` copies of the initial state: rest posture, every object at rest, nothing grasped."""
    return State(np.broadcast_to(REST_POSTURE, (n, N_JOINTS)).copy(),
                 np.broadcast_to(np.concatenate([PEN_REST[None], HANDLES_REST]), (n, 3, 2)).copy(),
                 np.zeros((n, 3), dtype=bool), np.zeros((n, 4)))


def postures(start: np.ndarray, thetas: np.ndarray) -> np.ndarray:
    """(n, 50, 3) joint angles of primitives (n, 9) started from postures (n, 3)."""
    final = thetas[:, None, :N_JOINTS]
    via = thetas[:, None, N_JOINTS:]
    joints = start[:, None, :] * (1.0 - SMOOTH)[None, :, None]
    joints += final * SMOOTH[None, :, None]
    joints += via[..., 0::2] * VIA_BASES[None, :, None, 0]
    joints += via[..., 1::2] * VIA_BASES[None, :, None, 1]
    return np.clip(joints, -1.0, 1.0, out=joints)


def tip(posture: np.ndarray) -> np.ndarray:
    """Tip positions (..., 2) of postures (..., 3): Σ lᵢ (cos πaᵢ, sin πaᵢ), aᵢ = q₁ + … + qᵢ."""
    angles = np.pi * np.cumsum(posture, axis=-1)
    return np.stack([(LINKS * np.cos(angles)).sum(-1), (LINKS * np.sin(angles)).sum(-1)], axis=-1)


def on_lever(point: np.ndarray, lever: int) -> np.ndarray:
    """``point`` (..., 2) projected onto the disc of joystick ``lever`` (0 or 1): where its handle goes."""
    offset = point - LEVER_BASES[lever]
    norm = np.linalg.norm(offset, axis=-1, keepdims=True)
    return LEVER_BASES[lever] + offset * np.minimum(1.0, LEVER_REACH / np.maximum(norm, 1e-300))


def step_states(states: State, thetas: np.ndarray) -> State:
    """The states after one primitive each: (n,) states and (n, 9) primitives → (n,) new states.

    No loop over steps: until the grasp nothing moves, so the grasp step is the first at which the tip is
    within ``GRASP_DISTANCE`` of an object's start position; after it only the held object moves and its
    final position is that of the last tip (the pen's) or its projection onto the lever's disc.
    """
    joints = postures(states.posture, thetas)
    path = tip(joints)                                                                       # (n, 50, 2)
    offset = path[:, :, None, :] - states.objects[:, None, :, :]
    distance = offset[..., 0] ** 2 + offset[..., 1] ** 2                                     # (n, 50, 3), squared
    near = distance <= GRASP_DISTANCE ** 2
    touched = near.any(axis=2)
    rows = np.flatnonzero(touched.any(axis=1))
    when = np.argmax(touched[rows], axis=1)
    which = np.argmin(np.where(near[rows, when], distance[rows, when], np.inf), axis=1)
    last = path[rows, -1]
    objects = states.objects.copy()
    moved = np.where((which == PEN)[:, None], last,
                     np.where((which == J1)[:, None], on_lever(last, 0), on_lever(last, 1)))
    objects[rows, which] = moved
    grasped = states.grasped.copy()
    grasped[rows, which] = True
    stroke = states.stroke.copy()
    pen = rows[which == PEN]
    stroke[pen] = np.concatenate([path[pen, when[which == PEN]], path[pen, -1]], axis=1)
    return State(joints[:, -1].copy(), objects, grasped, stroke)


def outcome_arrays(states: State) -> dict[str, np.ndarray]:
    """Every outcome type for every state of a batch, (n, dim) each, whether produced or not."""
    deflection = (states.objects[:, 1:] - LEVER_BASES) / LEVER_REACH                        # (n, 2, 2)
    return {"tip": tip(states.posture), "pen": states.objects[:, PEN].copy(), "draw": states.stroke.copy(),
            "j1": deflection[:, 0], "j2": deflection[:, 1],
            "game": np.stack([deflection[:, 0, 0], deflection[:, 1, 1]], axis=-1)}


def produced(states: State) -> dict[str, np.ndarray]:
    """(n,) bool per outcome type: whether each state's sequence produced it."""
    g = states.grasped
    return {"tip": np.ones(len(g), dtype=bool), "pen": g[:, PEN], "draw": g[:, PEN], "j1": g[:, J1],
            "j2": g[:, J2], "game": g[:, J1] & g[:, J2]}


def outcome_dicts(states: State) -> list[dict[str, np.ndarray]]:
    """One outcome dict per state of a batch, the types not produced left out."""
    values, present = outcome_arrays(states), produced(states)
    return [{name: values[name][i] for name in SPACE_DIMS if present[name][i]} for i in range(len(states.grasped))]
