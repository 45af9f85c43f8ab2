"""ArmToolsToys drawn for a person demonstrating in the web room (``sgim teach``; docs/your-own-environment.md §8).

The person drags the hand; the drag's time is stretched over the 40 observed steps. Each point becomes the arm's
link angles by damped least squares (warm-started point after point from the arm held straight up, so the path
chooses the elbows), and each joint's 5 basis weights are the bounded least squares fit of its commands at the
points' steps. With ``grasp``, the gripper closes at the step where the drag passes nearest a stick's handle
(within ``SNAP``): that point is moved onto the handle and weighted heavily, so the hand is there when the gripper
closes, and the stick then moves with the hand (pointing along the last link) until the end. The gripper's
weights are the ±1 pattern closing between two basis centres, the one nearest the grasp solved so that it closes
at that very step. Without ``grasp`` the gripper stays open.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from . import armtoolstoys_world as world
from .drawing import box, circle, cross, path_with_marks

SNAP = 0.12           # [ours] a drag passing this near a stick's handle grasps it (world units; the arm is 1 long)
IK_STEPS = 80         # damped least squares steps per point
DAMPING = 0.02        # λ of the damped least squares (world units)
GRASP_WEIGHT = 50.0   # weight of the grasp point in the basis fit


def _bases(steps: np.ndarray) -> np.ndarray:
    """Basis activations at (fractional) steps, (len(steps), bases)."""
    t = np.asarray(steps, dtype=float).reshape(-1, 1)
    return np.exp(-((t - world.CENTRES[None, :]) ** 2) / (2 * world.SIGMA ** 2))


def _links(a: np.ndarray) -> np.ndarray:
    """Joint positions (4, 2) — base, elbows, hand — of absolute link angles ``a`` (units of π)."""
    steps = world.LINKS[:, None] * np.stack([np.cos(np.pi * a), np.sin(np.pi * a)], axis=1)
    return np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)])


def follow_hand(points: np.ndarray) -> np.ndarray:
    """Motor commands (n, 3) of the arm's joints putting the hand at each of ``points`` (n, 2) as nearly as it
    reaches, each solved from the previous one (the first from the arm straight up)."""
    motor = np.zeros(3)
    out = []
    for target in np.asarray(points, dtype=float).reshape(-1, 2):
        for _ in range(IK_STEPS):
            a = 0.5 + np.cumsum(motor)
            px, py = world.LINKS * np.cos(np.pi * a), world.LINKS * np.sin(np.pi * a)
            residual = target - np.array([px.sum(), py.sum()])
            # d hand / d a_i = π·L_i·(−sin, cos); a_i = 0.5 + Σ_{j ≤ i} m_j, so d / d m_j sums the links from j on
            jac_a = np.pi * np.stack([-py, px])
            jacobian = np.cumsum(jac_a[:, ::-1], axis=1)[:, ::-1]
            step = jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + DAMPING ** 2 * np.eye(2), residual)
            motor = np.clip(motor + step, -1.0, 1.0)
            if np.abs(step).max() < 1e-10:
                break
        out.append(motor.copy())
    return np.array(out)


def closing_gripper(step: int) -> np.ndarray:
    """Gripper weights whose command is ≥ 0 (open) before ``step`` and < 0 (closed) from it to the last observed
    step; ``ValueError`` when none of the patterns tried closes there."""
    steps = np.arange(world.LAST_STEP + 1)
    bases = _bases(steps)
    want = steps >= step
    centres = world.CENTRES
    base = np.where(centres < step - 0.5, 1.0, -1.0)
    for k in np.argsort(np.abs(centres - step)):
        for x in np.linspace(-1.0, 1.0, 401):
            w = base.copy()
            w[k] = x
            if np.array_equal(bases @ w < 0, want):
                return w
    raise ValueError(f"the gripper cannot close at step {step}")


class Drawing:
    """The drawing methods of ``ArmToolsToys`` (a mixin: it reads ``animal_steps`` and ``outcome_spaces``)."""

    def fit_sketch(self, points: np.ndarray, times: np.ndarray, grasp: bool = False) -> np.ndarray:
        """The policy θ of a dragged trace of the hand (see the module docstring)."""
        points = np.array(points, dtype=float).reshape(-1, 2)
        times = np.asarray(times, dtype=float).reshape(-1)
        if len(points) < 2 or times.shape != (len(points),):
            raise ValueError("a trace needs at least 2 points, each with a time")
        span = times[-1] - times[0]
        last = world.LAST_STEP
        steps = (times - times[0]) / span * last if span > 0 else np.linspace(0.0, last, len(points))
        weights = np.ones(len(points))
        gripper = np.ones(world.N_BASES)                       # open throughout
        if grasp:
            gaps = np.linalg.norm(points[:, None, :] - world.STICK_HANDLES[None], axis=-1)    # (n, sticks)
            i, stick = np.unravel_index(np.argmin(gaps), gaps.shape)
            if gaps[i, stick] <= SNAP:
                close = int(min(max(round(steps[i]), 1), last))
                points[i], steps[i], weights[i] = world.STICK_HANDLES[stick], close, GRASP_WEIGHT
                gripper = closing_gripper(close)
        motor = follow_hand(points)
        from scipy.optimize import lsq_linear

        design = _bases(steps) * weights[:, None]
        joints = np.stack([lsq_linear(design, motor[:, d] * weights, bounds=(-1.0, 1.0), method="bvls").x
                           for d in range(3)], axis=1)                                   # (bases, 3)
        return np.concatenate([joints, gripper[:, None]], axis=1).reshape(-1)

    def _world(self, theta: np.ndarray) -> dict[str, np.ndarray]:
        """Everything at every simulated step of movement θ."""
        th = self.policy_space.check(theta).reshape(1, -1)
        motor = world.commands(th)
        hand, angle, gripper = world.arm(motor)
        ends, toys, handles = world.tools(hand, angle, gripper, handles=True)
        animals = world.ANIMALS + np.cumsum(self.animal_steps(th), axis=1)
        return {"links": 0.5 + np.cumsum(motor[0, :, :3], axis=1), "gripper": gripper[0], "ends": ends[0],
                "toys": toys[0], "handles": handles[0], "animals": animals[0]}

    def sketch(self, theta: np.ndarray, fps: float = 30.0) -> list[list[list[tuple[float, float]]]]:
        """What movement θ does, one frame per step up to the last observed one: the arm and its gripper (open:
        a fork; closed: a dot), the sticks, the two toys they can move, the cat and the dog."""
        w = self._world(theta)
        frames = []
        for t in range(world.LAST_STEP + 1):
            joints = _links(w["links"][t])
            hx, hy = joints[-1]
            h = math.pi * w["links"][t, -1]
            if w["gripper"][t] > 0:
                grip = [[(hx + 0.05 * math.cos(h + s), hy + 0.05 * math.sin(h + s)), (hx, hy),
                         (hx + 0.05 * math.cos(h - s), hy + 0.05 * math.sin(h - s))] for s in (0.5,)]
            else:
                grip = [circle(hx, hy, 0.02, 8)]
            sticks = [[tuple(w["handles"][t, k]), tuple(w["ends"][t, k])] for k in range(2)]
            toys = [circle(*w["toys"][t, 0], 0.03, 8), box(*(w["toys"][t, 1] - 0.03), *(w["toys"][t, 1] + 0.03))]
            animals = [circle(*w["animals"][t, k], 0.04, 10) for k in range(2)]
            frames.append([[tuple(p) for p in joints], *grip, *sticks, *toys, *animals])
        return frames

    def sketch_trail(self, theta: np.ndarray) -> list[list[tuple[float, float]]]:
        """The hand's path and each stick end's, over the observed steps."""
        w = self._world(theta)
        hand = [tuple(_links(a)[-1]) for a in w["links"]]
        return [hand, *[[tuple(p) for p in w["ends"][:, k]] for k in range(2)]]

    def sketch_scene(self) -> dict[str, Any]:
        """The base, the reach, the toys and objects that never move; view, units, the grasp option."""
        still = [circle(0.0, 0.0, 1.0, 72), box(-0.05, -0.05, 0.05, 0.05)]
        still += [circle(x, y, 0.03, 8) for x, y in world.STILL_TOYS[:2]]
        still += [box(x - 0.03, y - 0.03, x + 0.03, y + 0.03) for x, y in world.STILL_TOYS[2:]]
        still += [cross(x, y, 0.03)[0] for x, y in world.STATICS]
        path = {"labels": ["x", "y"], "units": ["", ""], "path": 2}
        outcomes = {name: dict(path) for name in self.outcome_spaces}
        outcomes["hand"] = {"labels": ["x", "y", "gripper"], "units": ["", "", ""], "path": 3}
        return {"view": [-1.6, -0.5, 1.6, 1.7], "focus": [-1.6, -0.5, 1.6, 1.7],
                "axes": {"x": "x (the arm is 1 long)", "y": "y"}, "still": still, "handle": None,
                "outcomes": outcomes,
                "options": [{"name": "grasp", "label": "grasp the stick whose handle the drag passes nearest",
                             "default_for": [n for n in self.outcome_spaces if n.startswith(("stick", "magnet",
                                                                                             "scratch"))]}],
                "hint": "Drag the hand along a path: its 40 steps follow your drag. With grasp on, pass over a "
                        "stick's handle (the end near the arm) to pick the stick up; it then moves with the hand."}

    def sketch_outcome(self, space: str, value: np.ndarray) -> list[list[tuple[float, float]]]:
        """A goal or outcome: the object's path over the 5 observed steps (small circles, a cross at the end)."""
        v = np.asarray(value, dtype=float).reshape(len(world.OBSERVED), -1)
        return path_with_marks(v[:, :2], 0.025)
