"""Scripted ArmToolsToys movements: grasp a stick, then sweep its end through given points.

Used by the benchmark (reachable stick and toy goals) and by the tool-using teachers. The gripper weights
are fixed to (1, −1, −1, −1, −1): the gripper is open until step 13 and closes at step 14 for good, so a
grasp can only happen at step 14. The 15 joint weights are found by least squares (projected
Levenberg–Marquardt, all targets at once) on the kinematics: the hand at the stick's handle at step 14, the
held stick's end through the via point at step 27 and at the target at step 40. Only fits within a
tolerance of every point are kept; what a policy really does is what executing it gives (a teacher's
demonstration outcomes, the benchmark's goals).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .armtoolstoys_world import BASES, N_BASES, N_MOTORS, STICK_HANDLES, arm, stick_end

GRIPPER = np.array([1.0, -1.0, -1.0, -1.0, -1.0])   # basis weights of the gripper: it closes at step 14
GRASP_STEP = 14
VIA_STEP = 27                                        # when the end passes through a via point (a toy)
TARGET_STEP = 40
REGULARISE = 1e-3                                    # pull towards small weights (smooth, unclipped moves)
ITERATIONS = 60                                      # Levenberg–Marquardt iterations


def policy(joint_weights: np.ndarray, gripper: np.ndarray = GRIPPER) -> np.ndarray:
    """The 20-D policy of (5, 3) joint weights and 5 gripper weights (basis-major)."""
    weights = np.concatenate([np.asarray(joint_weights).reshape(N_BASES, 3), gripper[:, None]], axis=1)
    return weights.reshape(N_BASES * N_MOTORS)


def _residuals(x: np.ndarray, stick: int, marks: list[tuple[int, np.ndarray]]) -> np.ndarray:
    """(n, 2 + 2·marks + 15) residuals of n sets of joint weights; ``marks`` hold (step, (n, 2) points)."""
    steps = [GRASP_STEP] + [t for t, _ in marks]
    motor = np.clip(np.einsum("sb,nbd->nsd", BASES[steps], x.reshape(len(x), N_BASES, 3)), -1.0, 1.0)
    hand, angle, _ = arm(np.concatenate([motor, -np.ones((*motor.shape[:2], 1))], axis=-1))
    ends = stick_end(hand[:, 1:], angle[:, 1:])
    errors = [hand[:, 0] - STICK_HANDLES[stick]] + [ends[:, j] - p for j, (_, p) in enumerate(marks)]
    return np.concatenate([*errors, REGULARISE * x], axis=1)


def _fit(stick: int, marks: list[tuple[int, np.ndarray]], n: int) -> tuple[np.ndarray, np.ndarray]:
    """Projected Levenberg–Marquardt on n problems at once (forward-difference Jacobians, weights in [-1, 1]).

    Returns the (n, 15) joint weights and each fit's largest position error.
    """
    dim, h = N_BASES * 3, 1e-7
    x = np.zeros((n, dim))
    damping = np.full(n, 1e-3)
    r = _residuals(x, stick, marks)
    rows = np.arange(n).repeat(dim)
    for _ in range(ITERATIONS):
        probes = (x[:, None, :] + h * np.eye(dim)).reshape(-1, dim)
        jac = ((_residuals(probes, stick, [(t, p[rows]) for t, p in marks]).reshape(n, dim, -1)
                - r[:, None, :]) / h).transpose(0, 2, 1)                     # (n, residuals, dim)
        normal = jac.transpose(0, 2, 1) @ jac + damping[:, None, None] * np.eye(dim)
        step = np.linalg.solve(normal, -(jac.transpose(0, 2, 1) @ r[..., None]))[..., 0]
        trial = np.clip(x + step, -1.0, 1.0)
        r_trial = _residuals(trial, stick, marks)
        better = (r_trial ** 2).sum(1) < (r ** 2).sum(1)
        x, r = np.where(better[:, None], trial, x), np.where(better[:, None], r_trial, r)
        damping = np.clip(np.where(better, damping / 3, damping * 4), 1e-9, 1e6)
    return x, np.abs(r[:, : 2 + 2 * len(marks)]).max(axis=1)


def sweeps(stick: int, targets: np.ndarray, via: Sequence[float] | None = None,
           tolerance: float = 0.004) -> np.ndarray:
    """Policies grasping stick ``stick`` (0 or 1) at step 14 whose end passes ``via`` at step 27 (if given) and
    reaches each target at step 40; only those whose fit is within ``tolerance`` of every point."""
    targets = np.asarray(targets, dtype=float).reshape(-1, 2)
    marks = [(VIA_STEP, np.broadcast_to(np.asarray(via, dtype=float), targets.shape))] if via is not None else []
    marks.append((TARGET_STEP, targets))
    x, error = _fit(stick, marks, len(targets))
    return np.array([policy(w) for w in x[error <= tolerance]]).reshape(-1, N_BASES * N_MOTORS)


def grid(step: float, offset: float = 0.0, reach: float = 1.5) -> np.ndarray:
    """Points offset + k·step of [−reach, reach]² within ``reach`` of the base (where a stick's end can go)."""
    axis = np.arange(-reach + offset, reach + 1e-9, step)
    points = np.stack(np.meshgrid(axis, axis, indexing="ij"), axis=-1).reshape(-1, 2)
    return points[np.linalg.norm(points, axis=1) <= reach - 0.05]
