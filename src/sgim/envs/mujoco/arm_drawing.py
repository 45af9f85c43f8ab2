"""MujocoArm drawn for a person demonstrating in the web room (``sgim teach``; docs/your-own-environment.md §8).

The scene is the arm's plane, x–z (the model's side view). The person drags the palm (where the ball is held);
the fit is the model's own kinematics: the palm's position is planar in the three joint angles, so damped least
squares (warm-started point after point from the start posture: the path chooses how the elbow bends) turns the
drag into joint angles, and the 4 basis weights of each servo are the bounded least squares fit of those angles
over the movement (the drag's time stretched over it), the last posture weighted heavily. The ball is let go at
the end of the movement. With ``set_down`` (placing), the drag fills the first ``SET_DOWN`` of the movement and
the basis functions centred from there on hold its last posture exactly, as the placer's constant targets do, so
the servos have settled when the ball is let go; that posture puts the ball just above the shelf (or the floor)
below the drag's end, the hand pointing down (``pointing_down``) as the placer's. Previews are the real MuJoCo
``execute``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..drawing import box, circle, cross, landing

SET_DOWN = 1 / 3      # [ours] fraction of the movement a set-down drag fills (the servos then settle)
LIFT = 0.002          # m above the surface at which a set-down ball is let go (as the placer's)
IK_STEPS = 60         # damped least squares steps per point
DAMPING = 0.02        # λ (m) of the damped least squares
END_WEIGHT = 20.0     # weight of the last posture in the basis fit


class Drawing:
    """The drawing methods of ``MujocoArm`` (a mixin: it reads the model, q0, amplitude, ranges and shelf)."""

    def _links(self) -> tuple[np.ndarray, np.ndarray]:
        m = self.model
        lengths = np.array([m.body("fore").pos[0], m.body("hand").pos[0], m.site("palm").pos[0]], dtype=float)
        return m.body("upper").pos[[0, 2]].astype(float), lengths

    def palm(self, q: np.ndarray) -> np.ndarray:
        """Palm (x, z) of joint angles (n, 3): the model's kinematics in its plane (as ``hand_positions``)."""
        base, lengths = self._links()
        a = np.cumsum(np.asarray(q, dtype=float).reshape(-1, 3), axis=1)
        return base + np.stack([(lengths * np.cos(a)).sum(1), (lengths * np.sin(a)).sum(1)], axis=1)

    def follow_palm(self, points: np.ndarray) -> np.ndarray:
        """Joint angles (n, 3) putting the palm at each of ``points`` (n, 2) as nearly as the ranges allow, each
        solved from the previous one (the first from the start posture)."""
        _, lengths = self._links()
        q = np.clip(self.q0.astype(float), self.ctrl_low, self.ctrl_high)
        out = []
        for target in np.asarray(points, dtype=float).reshape(-1, 2):
            for _ in range(IK_STEPS):
                a = np.cumsum(q)
                px, pz = lengths * np.cos(a), lengths * np.sin(a)
                residual = target - self.palm(q)[0]
                jacobian = np.stack([-np.cumsum(pz[::-1])[::-1], np.cumsum(px[::-1])[::-1]])     # (2, 3)
                step = jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + DAMPING ** 2 * np.eye(2), residual)
                q = np.clip(q + step, self.ctrl_low, self.ctrl_high)
                if np.abs(step).max() < 1e-10:
                    break
            out.append(q.copy())
        return np.array(out)

    def _surface(self, x: float) -> float:
        """Height of what lies under x: the shelf's top over the shelf, else the floor."""
        low, high, top = self.shelf
        return top if low <= x <= high else 0.0

    def fit_sketch(self, points: np.ndarray, times: np.ndarray, set_down: bool = False) -> np.ndarray:
        """The policy θ of a dragged trace of the palm (see the module docstring)."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        times = np.asarray(times, dtype=float).reshape(-1)
        if len(points) < 2 or times.shape != (len(points),):
            raise ValueError("a trace needs at least 2 points, each with a time")
        points = points[np.linspace(0, len(points) - 1, min(len(points), 40)).round().astype(int)]
        times = times[np.linspace(0, len(times) - 1, min(len(times), 40)).round().astype(int)]
        q = self.follow_palm(points)
        if set_down:
            x = float(points[-1, 0])
            end, ok = self.pointing_down(np.array([[x, self._surface(x) + self.radius + LIFT]]))
            if ok[0]:
                q[-1] = end[0]
        span = times[-1] - times[0]
        fill = self.duration * (SET_DOWN if set_down else 1.0)
        s = (times - times[0]) / span * fill if span > 0 else np.linspace(0.0, fill, len(points))
        design = self.basis_at(np.append(s, self.duration))   # the last posture is also the one held at the end
        weights = np.ones(len(s) + 1)
        weights[-2:] = END_WEIGHT
        # set down: the basis functions centred from the drag's end on hold the last posture exactly, as the
        # placer's constant targets do, so the servos have settled when the ball is let go
        centres = np.linspace(0.0, self.duration, self.basis)
        held = centres >= fill - 1e-9 if set_down else np.zeros(self.basis, bool)
        from scipy.optimize import lsq_linear

        theta = np.empty(self.policy_space.dim)
        for j in range(3):
            target = (np.append(q[:, j], q[-1, j]) - self.q0[j]) / self.amplitude[j]
            w = np.full(self.basis, float(np.clip(target[-1], -1.0, 1.0)))
            if (~held).any():
                rest = target - design[:, held] @ w[held]
                w[~held] = lsq_linear(design[:, ~held] * weights[:, None], rest * weights, bounds=(-1.0, 1.0),
                                      method="bvls").x
            theta[j * self.basis:(j + 1) * self.basis] = w
        theta[-1] = 1.0                                  # let go at the end of the movement
        return np.clip(theta, -1.0, 1.0)

    def sketch(self, theta: np.ndarray, fps: float = 30.0) -> list[list[list[tuple[float, float]]]]:
        """What movement θ does in MuJoCo: per frame, the arm (shoulder, elbow, wrist, palm) and the ball."""
        t = self.simulate(np.asarray(theta, dtype=float)[None, :])[0]
        steps = np.unique(np.linspace(0, len(t) - 1, max(2, math.ceil((self.duration + self.settle) * fps) + 1))
                          .round().astype(int))
        joints = [t.body("upper"), t.body("fore"), t.body("hand"), t.site("palm")]
        ball = t.joint("ball")
        return [[[(float(j[i, 0]), float(j[i, 2])) for j in joints],
                 circle(float(ball[i, 0]), float(ball[i, 2]), self.radius)] for i in steps]

    def sketch_trail(self, theta: np.ndarray) -> list[list[tuple[float, float]]]:
        """The ball's path after it is let go."""
        t = self.simulate(np.asarray(theta, dtype=float)[None, :])[0]
        ball = t.joint("ball")[t.step_at(t.releases["grip"]):: 10]
        return [[(float(x), float(z)) for x, z in ball[:, [0, 2]]]]

    def sketch_scene(self) -> dict[str, Any]:
        """The floor, pedestal and shelf in the x–z plane, the view, what to zoom on, units and the option."""
        low, high, top = self.shelf
        throw = self.outcome_spaces["throw"]
        x0, x1 = float(throw.low[0]) - 0.3, float(throw.high[0]) + 0.3
        return {
            "view": [x0, -0.1, x1, float(throw.high[1]) + 0.3],
            "focus": [-1.05, -0.05, 1.05, 1.8],
            "axes": {"x": "x (m)", "y": "height z (m)"},
            "still": [[(x0, 0.0), (x1, 0.0)], box(-0.07, 0.0, 0.07, 0.75), box(low, 0.0, high, top)],
            "handle": None,
            "outcomes": {"throw": {"labels": ["lands at x", "apex height"], "units": ["m", "m"]},
                         "place": {"labels": ["x on the shelf"], "units": ["m"]},
                         "reach": {"labels": ["palm x", "palm height"], "units": ["m", "m"]}},
            "options": [{"name": "set_down", "label": "set the ball down where you let go (on the shelf or floor)",
                         "default_for": ["place"]}],
            "hint": "Drag the hand (where the ball is held) along a path; the ball is let go at the end of the "
                    "movement. MuJoCo plays what the servos really do.",
        }

    def sketch_outcome(self, space: str, value: np.ndarray) -> list[list[tuple[float, float]]]:
        """A goal or outcome in the scene: a throw's landing cross and apex; a spot on the shelf; a palm position."""
        v = np.asarray(value, dtype=float).reshape(-1).tolist()
        if space == "throw":
            x, h = v
            return landing(x, h, 0.06, 0.05)
        if space == "place":
            _, _, top = self.shelf
            return [circle(v[0], top + self.radius, self.radius), [(v[0], top), (v[0], top + 0.15)]]
        return cross(v[0], v[1], 0.03)
