"""The physics of ArmToolsToys (shared/design/ARMTOOLSTOYS.md), vectorised over a batch of movements.

A movement θ ∈ [-1, 1]^20 holds 5 Gaussian basis weights for each of 4 motor dimensions, basis-major. The
arm is open-loop: its joint and gripper commands at every step follow from θ alone, so the hand's whole
trajectory is computed at once for the batch. Only the sticks and toys need the steps in order (a grasp
depends on where the stick's handle is); they are followed grasp by grasp in the movements that close the
gripper near a handle at least once, the others leave every stick and toy at rest.

Angles are in units of π. Every length is in the world's units (the arm is 1 long).
"""

from __future__ import annotations

import numpy as np

N_BASES, N_MOTORS = 5, 4
SIGMA = 5.0                                    # basis width, in steps
CENTRES = 9.0 + 10.0 * np.arange(N_BASES)      # 9, 19, 29, 39, 49
OBSERVED = (0, 10, 20, 30, 40)                 # steps observed, after that step's update
LAST_STEP = OBSERVED[-1]                       # steps after it change no observation: they are not simulated
LINKS = np.array([0.5, 0.3, 0.2])
STICK_LENGTH = 0.5
STICK_HANDLES = np.array([[-0.75, 0.25], [0.75, 0.25]])
STICK_ANGLES = np.array([0.75, 0.25])
GRASP_DISTANCE = 0.03
CAPTURE_DISTANCE = 0.01
TOYS = np.array([[-0.3, 1.1], [0.3, 1.1]])     # magnet 1 (moved by stick 1's end), scratch 1 (stick 2's)
STILL_TOYS = np.array([[-0.5, 1.5], [-0.3, 1.5], [0.3, 1.5], [0.5, 1.5]])   # magnets 2, 3; scratches 2, 3
STATICS = np.array([[-0.7, 1.1], [-0.5, 1.1], [0.5, 1.1], [0.7, 1.1]])
ANIMALS = np.array([[-0.1, 1.1], [0.1, 1.1]])  # cat, dog: random walks
ANIMAL_STEP = 0.1                              # standard deviation of each coordinate's step

#: (t, b) basis activations exp(−(t − c_b)² / (2σ²)) of the simulated steps
BASES = np.exp(-((np.arange(LAST_STEP + 1)[:, None] - CENTRES[None, :]) ** 2) / (2 * SIGMA ** 2))


def commands(thetas: np.ndarray) -> np.ndarray:
    """(m, steps, 4) motor commands of (m, 20) policies: Σ_b w_b,d·basis_b(t), clipped to [-1, 1]."""
    weights = thetas.reshape(len(thetas), N_BASES, N_MOTORS)
    return np.clip(np.einsum("tb,mbd->mtd", BASES, weights), -1.0, 1.0)


def arm(motor: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hand positions (..., 2), hand angles h (...) and gripper values ±1 (...) of joint commands (..., 4)."""
    angles = 0.5 + np.cumsum(motor[..., :3], axis=-1)                 # a₁, a₂, a₃
    hand = np.stack([(LINKS * np.cos(np.pi * angles)).sum(-1), (LINKS * np.sin(np.pi * angles)).sum(-1)], -1)
    return hand, np.mod(angles[..., 2] + 1.0, 2.0) - 1.0, np.where(motor[..., 3] >= 0, 1.0, -1.0)


def stick_end(handle: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """The far end of a stick: handle + L·(cos πα, sin πα)."""
    return handle + STICK_LENGTH * np.stack([np.cos(np.pi * angle), np.sin(np.pi * angle)], axis=-1)


def _closes(gripper: np.ndarray) -> np.ndarray:
    """(m, steps) whether the gripper closes (+1 → −1) at each step; it is 0 before the first."""
    before = np.concatenate([np.zeros((len(gripper), 1)), gripper[:, :-1]], axis=1)
    return (before == 1.0) & (gripper == -1.0)


def tools(hand: np.ndarray, angle: np.ndarray, gripper: np.ndarray, handles: bool = False) -> tuple[np.ndarray, ...]:
    """Stick ends (m, steps, 2, 2) and toy positions (m, steps, 2, 2) (magnet 1, scratch 1) at every step, and with
    ``handles`` the sticks' handles (m, steps, 2, 2) too (for drawing).

    Per step, after the arm has moved: a closing gripper within GRASP_DISTANCE of a free stick's handle grasps
    it; a held stick follows the hand (handle = hand, angle = h) while the gripper stays closed and stays
    where it is once it opens; then a toy within CAPTURE_DISTANCE of its stick's end is captured and from
    then on sits at that end.
    """
    m, steps = gripper.shape
    ends = np.broadcast_to(stick_end(STICK_HANDLES, STICK_ANGLES), (m, steps, 2, 2)).copy()
    toys = np.broadcast_to(TOYS, (m, steps, 2, 2)).copy()
    grips = np.broadcast_to(STICK_HANDLES, (m, steps, 2, 2)).copy()
    closes = _closes(gripper)
    near = np.linalg.norm(hand[:, :, None, :] - STICK_HANDLES, axis=-1) <= GRASP_DISTANCE   # (m, steps, 2)
    # until a first grasp every stick is at rest, so a movement with no closing near a rest handle moves nothing
    for i in np.flatnonzero((closes[:, :, None] & near).any(axis=(1, 2))).tolist():
        ends[i], toys[i], grips[i] = _tools_of_one(hand[i], angle[i], gripper[i], closes[i])
    return (ends, toys, grips) if handles else (ends, toys)


def _tools_of_one(hand: np.ndarray, angle: np.ndarray, gripper: np.ndarray,
                  closes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``tools`` for one movement, grasp by grasp rather than step by step (the same values): stick ends, toys
    and the sticks' handles at every step.

    Nothing is held when the gripper closes (it was open the step before). A stick grasped at step c is held
    until the first later step r where the gripper is open: its handle and angle are the hand's on steps
    c … r − 1 and stay those of step r − 1 afterwards, until a later grasp. A toy is captured at the first
    step its stick's end comes within CAPTURE_DISTANCE of it, and then sits at the end.
    """
    steps = len(gripper)
    handles = np.broadcast_to(STICK_HANDLES, (steps, 2, 2)).copy()
    directions = np.broadcast_to(STICK_ANGLES, (steps, 2)).copy()
    handle, direction = STICK_HANDLES.copy(), STICK_ANGLES.copy()      # where each free stick lies
    opened = np.flatnonzero(gripper == 1.0)
    for c in np.flatnonzero(closes).tolist():
        grasped = np.flatnonzero(np.linalg.norm(hand[c] - handle, axis=-1) <= GRASP_DISTANCE)
        if not grasped.size:
            continue
        later = opened[opened > c]
        r = int(later[0]) if later.size else steps
        for j in grasped.tolist():
            handles[c:r, j], directions[c:r, j] = hand[c:r], angle[c:r]
            handle[j], direction[j] = hand[r - 1], angle[r - 1]
            handles[r:, j], directions[r:, j] = handle[j], direction[j]
    ends = stick_end(handles, directions)
    toys = np.broadcast_to(TOYS, (steps, 2, 2)).copy()
    for j in range(2):
        caught = np.flatnonzero(np.linalg.norm(ends[:, j] - TOYS[j], axis=-1) <= CAPTURE_DISTANCE)
        if caught.size:
            toys[caught[0]:, j] = ends[caught[0]:, j]
    return ends, toys, handles


def observe(thetas: np.ndarray, animal_steps: np.ndarray) -> np.ndarray:
    """(m, 5, 31) observations of (m, 20) policies at the observed steps (see ARMTOOLSTOYS.md's order).

    ``animal_steps`` (m, steps, 2, 2) are the cat's and the dog's random-walk increments.
    """
    hand, angle, gripper = arm(commands(thetas))
    ends, toys = tools(hand, angle, gripper)
    at = list(OBSERVED)
    m = len(thetas)
    out = np.empty((m, len(at), 31))
    out[:] = _STILL_OBSERVATION                                   # objects that never move
    out[:, :, 0:2], out[:, :, 2] = hand[:, at], gripper[:, at]
    out[:, :, 3:7] = ends[:, at].reshape(m, len(at), 4)
    out[:, :, 7:9], out[:, :, 13:15] = toys[:, at, 0], toys[:, at, 1]
    out[:, :, 19:23] = (ANIMALS + np.cumsum(animal_steps, axis=1))[:, at].reshape(m, len(at), 4)
    return out


#: one observation's columns of the objects that never move (magnets 2, 3 at 9–12, scratches 2, 3 at 15–18,
#: the four static objects at 23–30); the other columns are overwritten by every movement
_STILL_OBSERVATION = np.zeros(31)
_STILL_OBSERVATION[9:13], _STILL_OBSERVATION[15:19] = STILL_TOYS[:2].reshape(-1), STILL_TOYS[2:].reshape(-1)
_STILL_OBSERVATION[23:31] = STATICS.reshape(-1)
