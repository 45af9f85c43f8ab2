"""Scripted PenJoysticks primitives: reach an object, grasp it, and carry it to a target.

Used by the teachers (``sgim.teachers.pen_joysticks``) and by the benchmark. A grasp-and-move primitive is
built from two postures found by inverse kinematics — the *grasp posture* (tip on the object's rest
position, the solution nearest the rest posture) and the *final posture* (tip on the target, the solution
nearest the grasp posture) — and a *grasp step* t_g: its final angles are the final posture, and its via
weights make the path pass exactly through the grasp posture at step t_g. Two via weights per joint and
one constraint leave one free direction per joint; the candidates are the least-norm weights plus a few
multiples (``DETOURS``) of that direction, for several grasp steps. A candidate is kept only when executing
it from rest really grasps the object and leaves it within ``TOLERANCE`` of the target.

The joysticks' targets are deflections: inside the lever's disc the tip ends on the target handle
position; on the disc's rim ("pushed to its stop") the tip ends ``RIM_PUSH`` from the lever's base, past
the handle, so that the next primitive does not take the released joystick along (see the grasping rule in
``sgim.envs.pen_joysticks``). The joystick primitives grasp late (``LATE_GRASP_STEPS``): the path's
dependence on the start posture q⁰ is q⁰ (1 − s(τ)), 0.028 at τ = 0.9, so they also grasp their joystick
from other start postures. Among the candidates that work from rest, each joystick's primitive is the one
that also works from the most of the *facing pushes* of the other joystick (the other lever pushed to its
stop on the side facing this one), first in the order of preference among equals: the game teacher's
decomposition executes a push of j2 then a move of j1.
"""

from __future__ import annotations

import itertools
from functools import lru_cache

import numpy as np

from . import pen_joysticks_world as world

IK_ANGLES = 144                    # candidate absolute angles of the last link, over the full turn [ours]
LATE_GRASP_STEPS = (44, 42, 40, 37, 34, 30)            # joysticks: tried in this order [ours]
EARLY_GRASP_STEPS = (20, 25, 15, 30, 12, 35, 40)       # pen: tried in this order [ours]
DETOURS = (0.0, 0.5, -0.5, 1.0, -1.0)  # multiples of the via weights' free direction, in this order [ours]
TOLERANCE = 0.01                   # a kept primitive leaves its object within this of its target [ours]
REACH = 0.98                       # targets of the tip within this of the base (off the arm's singular rim) [ours]
RIM_PUSH = 0.32                    # distance from the lever base where a push to the stop leaves the tip [ours]
PEN_CELL = 0.2                     # grid step of the pen targets [ours]
JOYSTICK_CELL = 0.25               # grid step of the joystick deflection targets [ours]


def wrap(angles: np.ndarray) -> np.ndarray:
    """Angles (units of π) wrapped into [-1, 1)."""
    return np.mod(angles + 1.0, 2.0) - 1.0


def inverse_kinematics(targets: np.ndarray, reference: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each target tip position (n, 2), the posture in [-1, 1]³ reaching it that is nearest (Euclidean,
    in joint space) ``reference`` ((n, 3) or (3,)); and whether one exists (the target is within reach).

    The arm is redundant: the last link's absolute angle is tried at ``IK_ANGLES`` values and both elbows,
    each solved in closed form for the first two links.
    """
    targets = np.asarray(targets, dtype=float).reshape(-1, 2)
    reference = np.broadcast_to(np.asarray(reference, dtype=float), (len(targets), world.N_JOINTS))
    l1, l2, l3 = world.LINKS
    last = np.linspace(-1.0, 1.0, IK_ANGLES, endpoint=False)                               # (k,)
    wrist = targets[:, None, :] - l3 * np.stack([np.cos(np.pi * last), np.sin(np.pi * last)], -1)
    cosine = ((wrist ** 2).sum(-1) - l1 ** 2 - l2 ** 2) / (2 * l1 * l2)
    feasible = np.abs(cosine) <= 1.0
    elbow = np.arccos(np.clip(cosine, -1.0, 1.0)) / np.pi                                  # (n, k)
    candidates = []
    for q2 in (elbow, -elbow):
        a1 = (np.arctan2(wrist[..., 1], wrist[..., 0])
              - np.arctan2(l2 * np.sin(np.pi * q2), l1 + l2 * np.cos(np.pi * q2))) / np.pi
        candidates.append(wrap(np.stack([a1, q2, last[None, :] - a1 - q2], axis=-1)))
    q, ok = np.concatenate(candidates, axis=1), np.concatenate([feasible, feasible], axis=1)  # (n, 2k, 3)
    cost = np.where(ok, ((q - reference[:, None, :]) ** 2).sum(-1), np.inf)
    rows = np.arange(len(targets))
    best = np.argmin(cost, axis=1)
    return q[rows, best], np.isfinite(cost[rows, best])


def via_weights(start: np.ndarray, grasp: np.ndarray, final: np.ndarray, step: int,
                detour: float = 0.0) -> np.ndarray:
    """(n, 6) via weights making the path from ``start`` to ``final`` pass through ``grasp`` (postures
    (n, 3)) at ``step``: the least-norm solution plus ``detour`` times the unit vector that leaves the path at
    ``step`` unchanged (the same for every joint). They may lie outside [-1, 1] (then infeasible)."""
    s = world.SMOOTH[step]
    need = grasp - start * (1.0 - s) - final * s                                            # (n, 3)
    bases = world.VIA_BASES[step]                                                           # (2,)
    free = np.array([bases[1], -bases[0]]) / np.linalg.norm(bases)
    weights = need[..., None] * bases / (bases ** 2).sum() + detour * free                 # (n, 3, 2)
    return weights.reshape(len(need), 2 * world.N_JOINTS)


def _works(obj: int, starts: world.State, thetas: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """(n,) whether each primitive, from its start state, grasps ``obj`` and leaves it within ``TOLERANCE``
    of its target (``obj`` not grasped before in those starts)."""
    states = world.step_states(starts, thetas)
    value = world.outcome_arrays(states)[world.OBJECTS[obj]]
    return states.grasped[:, obj] & (np.linalg.norm(value - targets, axis=1) <= TOLERANCE)


def grasp_and_move(obj: int, targets: np.ndarray, final_tips: np.ndarray, steps: tuple[int, ...],
                   starts: world.State | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Primitives grasping object ``obj`` (0 pen, 1 j1, 2 j2) and ending with the tip at ``final_tips``
    (n, 2), kept when from rest the object's outcome lies within ``TOLERANCE`` of ``targets`` (n, 2).

    Candidates are tried in the order ``steps`` × ``DETOURS``; the first that works from rest is chosen or,
    when ``starts`` (a batch of states) is given, the one working from rest and from the most of them.
    Returns the (m, 9) chosen primitives and the indices of their targets (at most one per target).
    """
    targets = np.asarray(targets, dtype=float).reshape(-1, 2)
    final_tips = np.asarray(final_tips, dtype=float).reshape(-1, 2)
    n = len(final_tips)
    rest = np.broadcast_to(world.REST_POSTURE, (n, world.N_JOINTS))
    grasp, grasp_ok = inverse_kinematics(world.initial_states(1).objects[0, obj][None], world.REST_POSTURE)
    grasp = np.broadcast_to(grasp, (n, world.N_JOINTS))
    final, reachable = inverse_kinematics(final_tips, grasp)
    trials = np.stack([np.concatenate([final, via_weights(rest, grasp, final, step, detour)], axis=1)
                       for step, detour in itertools.product(steps, DETOURS)])                # (c, n, 9)
    feasible = np.all(np.abs(trials) <= 1.0, axis=2) & reachable & grasp_ok[0]
    score = np.zeros(feasible.shape)
    c_idx, t_idx = np.nonzero(feasible)
    chosen = trials[c_idx, t_idx]
    from_rest = _works(obj, world.initial_states(len(chosen)), chosen, targets[t_idx])
    score[c_idx, t_idx] = from_rest
    if starts is not None and from_rest.any():
        c_idx, t_idx, chosen = c_idx[from_rest], t_idx[from_rest], chosen[from_rest]
        k = len(starts.grasped)
        works = _works(obj, starts[np.tile(np.arange(k), len(chosen))], np.repeat(chosen, k, axis=0),
                       np.repeat(targets[t_idx], k, axis=0)).reshape(len(chosen), k)
        score[c_idx, t_idx] += works.sum(axis=1)
    best = np.argmax(score, axis=0)                     # the first candidate among the best-scoring ones
    kept = np.flatnonzero(score[best, np.arange(n)] > 0)
    return trials[best[kept], kept], kept


def disc_grid(step: float, radius: float = 1.0, offset: float = 0.0) -> np.ndarray:
    """Points offset + k·step of [-radius, radius]² within ``radius`` of the origin."""
    axis = np.arange(-radius + offset, radius + 1e-9, step)
    points = np.stack(np.meshgrid(axis, axis, indexing="ij"), axis=-1).reshape(-1, 2)
    return points[np.linalg.norm(points, axis=1) <= radius + 1e-9]


def rim_points(cell: float) -> np.ndarray:
    """Unit vectors of the lever's rim whose x or y is on the grid of step ``cell`` through 0."""
    values = np.arange(-1.0, 1.0 + 1e-9, cell)
    other = np.sqrt(np.clip(1.0 - values ** 2, 0.0, None))
    points = np.concatenate([np.stack([values, other], -1), np.stack([values, -other], -1),
                             np.stack([other, values], -1), np.stack([-other, values], -1)])
    return np.unique(np.round(points, 12), axis=0)


def on_rim(deflections: np.ndarray) -> np.ndarray:
    """Whether each deflection (n, 2) is on the lever's rim (its stop)."""
    return np.linalg.norm(deflections, axis=-1) >= 1.0 - 1e-9


def facing(lever: int, deflections: np.ndarray) -> np.ndarray:
    """Whether deflections of ``lever`` (0 or 1) do not point away from the other lever (x ≥ 0 for j1, x ≤ 0
    for j2)."""
    return deflections[:, 0] * (1.0 if lever == 0 else -1.0) >= -1e-9


def lever_tips(lever: int, deflections: np.ndarray) -> np.ndarray:
    """Where a move to each deflection (n, 2) of ``lever`` leaves the tip: on the handle inside the disc,
    ``RIM_PUSH`` from the base in the deflection's direction on the rim."""
    deflections = np.asarray(deflections, dtype=float).reshape(-1, 2)
    unit = deflections / np.maximum(np.linalg.norm(deflections, axis=1, keepdims=True), 1e-12)
    radius = np.where(on_rim(deflections)[:, None], RIM_PUSH * unit, world.LEVER_REACH * deflections)
    return world.LEVER_BASES[lever] + radius


def pen_moves(targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Primitives carrying the pen from rest to each target (n, 2) within ``REACH``; (thetas, target indices)."""
    targets = np.asarray(targets, dtype=float).reshape(-1, 2)
    inside = np.flatnonzero(np.linalg.norm(targets, axis=1) <= REACH)
    thetas, kept = grasp_and_move(world.PEN, targets[inside], targets[inside], EARLY_GRASP_STEPS)
    return thetas, inside[kept]


def joystick_moves(lever: int, deflections: np.ndarray,
                   starts: world.State | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Primitives moving joystick ``lever`` (0 or 1) from rest to each deflection (n, 2) whose tip
    (``lever_tips``) is within ``REACH``; (thetas, deflection indices). ``starts``: see ``grasp_and_move``."""
    deflections = np.asarray(deflections, dtype=float).reshape(-1, 2)
    tips = lever_tips(lever, deflections)
    inside = np.flatnonzero(np.linalg.norm(tips, axis=1) <= REACH)
    thetas, kept = grasp_and_move(world.J1 + lever, deflections[inside], tips[inside], LATE_GRASP_STEPS, starts)
    return thetas, inside[kept]


def teacher_deflections(cell: float) -> np.ndarray:
    """The deflections a joystick teacher aims at: the grid of step ``cell`` through 0 strictly inside the
    disc, and ``rim_points``."""
    inside = disc_grid(cell)
    return np.concatenate([inside[~on_rim(inside)], rim_points(cell)])


@lru_cache(maxsize=8)
def pen_primitives(cell: float = PEN_CELL) -> np.ndarray:
    """(m, 9) primitives carrying the pen to the points of a grid of step ``cell`` through 0."""
    thetas, _ = pen_moves(disc_grid(cell))
    thetas.setflags(write=False)
    return thetas


@lru_cache(maxsize=8)
def joystick_primitives(lever: int, cell: float = JOYSTICK_CELL) -> np.ndarray:
    """(m, 9) primitives moving joystick ``lever`` (0 or 1) to ``teacher_deflections(cell)``, each the
    candidate that works from rest and from the most of the other lever's facing pushes."""
    other = teacher_deflections(cell)
    other = other[on_rim(other) & facing(1 - lever, other)]
    pushes, _ = joystick_moves(1 - lever, other)
    # every candidate of a target has the same final posture and handle: the pushes' ends depend on the
    # targets only, not on which candidate joystick_moves chose
    ends = world.step_states(world.initial_states(len(pushes)), pushes)
    thetas, _ = joystick_moves(lever, teacher_deflections(cell), ends)
    thetas.setflags(write=False)
    return thetas
