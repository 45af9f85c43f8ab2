"""BallArm drawn for a person demonstrating in the web room (``sgim teach``; docs/your-own-environment.md §8).

Two ways to demonstrate, both fitted to policies with every duration T (θ_dur = 1, a 3.5 s movement), where
φ(t) and φ̇(t) are linear in the 7 accelerations:

* drag: the pointer's angle about the pivot along the drag (unwrapped) is the arm's angle; the drag's time is
  stretched over the movement, so only its shape in time matters. With ``rest`` (placing), the movement must
  end where the drag ends, at rest: two exact equalities, so the ball is placed at the angle let go at.
* aim (``aim``, throwing): two handles give the release state itself — the first, on the arm, its angle φ_r;
  the second, the head of an arrow from the tip, the tip's velocity (``ARROW`` metres of arrow per m/s along
  the tangent). The accelerations are the smoothest ones (least squares) reaching exactly (φ_r, φ̇_r): no
  millisecond of the pointer's timing enters the throw.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .drawing import circle, landing

ARROW = 0.2          # [ours] metres of arrow per m/s of the tip's speed: 5 m/s is an arm's length
BALL = 0.12          # radius of the drawn ball (m)
EXACT = 1e-9         # the release state is met to this (rad, rad/s) when it is reachable


def _release_rows(T: float, n: int) -> np.ndarray:
    """(2, n): final angle and final speed of accelerations a with every duration T (φ = T²Σc_i a_i, φ̇ = TΣa_i)."""
    c = n - np.arange(n) - 0.5
    return np.stack([T * T * c, np.full(n, T)])


def _meet(design: np.ndarray, target: np.ndarray, rows: np.ndarray, values: np.ndarray, bound: float) -> np.ndarray:
    """Least squares ``design @ a ≈ target`` with |a| ≤ bound, subject to ``rows @ a = values`` when reachable
    (heavily weighted rows, then exact corrections on the accelerations left unsaturated)."""
    from scipy.optimize import lsq_linear

    weight = 1e4 * max(1.0, float(np.abs(design).max(initial=1.0)))
    a = lsq_linear(np.vstack([design, weight * rows]), np.concatenate([target, weight * values]),
                   bounds=(-bound, bound), method="bvls").x
    for _ in range(len(a)):
        residual = values - rows @ a
        free = np.abs(a) < bound * (1 - 1e-12)
        if np.abs(residual).max() < EXACT or not free.any():
            break
        step, *_ = np.linalg.lstsq(rows[:, free], residual, rcond=None)
        a[free] = np.clip(a[free] + step, -bound, bound)
    return a


class Drawing:
    """The drawing methods of ``BallArm`` (a mixin: it reads the arm's L, H, A, T, g, wall, v_max)."""

    def angles(self, theta: np.ndarray, times: np.ndarray) -> np.ndarray:
        """φ(t) along movement θ at ``times`` (seconds from its start; held at the final angle after the end)."""
        th = self.policy_space.check(theta)
        return self._angles(self.A * th[0::2], 0.5 * self.T * (th[1::2] + 1.0), np.asarray(times, dtype=float))

    def _angles(self, accelerations: np.ndarray, durations: np.ndarray, times: np.ndarray) -> np.ndarray:
        starts = np.concatenate([[0.0], np.cumsum(durations)[:-1]])
        phi = np.zeros_like(times)
        velocity = 0.0
        for acc, start, dur in zip(accelerations, starts, durations, strict=True):
            tau = np.clip(times - start, 0.0, dur)              # time spent in this segment so far
            phi = phi + velocity * tau + 0.5 * acc * tau * tau
            velocity = velocity + acc * dur
        return phi

    def _release(self, theta: np.ndarray) -> tuple[float, float]:
        sim = self.simulate(np.asarray(theta, dtype=float)[None, :])
        return float(sim["phi"][0]), float(sim["velocity"][0])

    def _flight_path(self, phi: float, velocity: float, fps: float) -> list[tuple[float, float]]:
        """Ball centres from the release to the landing, mirrored at the wall as ``execute``'s bounce."""
        x0, z0 = self.L * math.cos(phi), self.H + self.L * math.sin(phi)
        vx, vz = -self.L * velocity * math.sin(phi), self.L * velocity * math.cos(phi)
        t_land = (vz + math.sqrt(vz * vz + 2 * self.g * z0)) / self.g
        points = []
        for t in np.linspace(0.0, t_land, max(2, math.ceil(t_land * fps) + 1)).tolist():
            x = x0 + vx * t
            points.append((x - 2 * max(x - self.wall, 0.0), max(z0 + vz * t - 0.5 * self.g * t * t, 0.0)))
        return points

    def sketch(self, theta: np.ndarray, fps: float = 30.0) -> list[list[list[tuple[float, float]]]]:
        """What movement θ looks like: per frame (``fps`` per second), the arm and the ball on its tip; then, for a
        throw, the ball's flight (bouncing off the wall) to where ``execute`` says it lands. A placed ball
        (|φ̇| < v_max at the end) stays on the tip."""
        th = self.policy_space.check(theta)
        total = float(np.sum(0.5 * self.T * (th[1::2] + 1.0)))
        times = np.linspace(0.0, total, max(2, math.ceil(total * fps) + 1))
        frames = []
        for phi in self.angles(th, times).tolist():
            arm = self._arm(phi)
            frames.append([arm, circle(*arm[1], BALL)])
        phi, velocity = self._release(th)
        if abs(velocity) >= self.v_max:
            arm = self._arm(phi)
            frames += [[arm, circle(x, z, BALL)] for x, z in self._flight_path(phi, velocity, fps)[1:]]
        return frames

    def sketch_trail(self, theta: np.ndarray) -> list[list[tuple[float, float]]]:
        """The ball's path in flight (none for a placed ball): drawn behind the animation."""
        phi, velocity = self._release(self.policy_space.check(theta))
        return [self._flight_path(phi, velocity, 60.0)] if abs(velocity) >= self.v_max else []

    def sketch_handles(self, theta: np.ndarray) -> list[tuple[float, float]]:
        """Where the aiming handles sit for θ: the tip at release, and the head of the arrow of its velocity."""
        phi, velocity = self._release(self.policy_space.check(theta))
        tip = self._arm(phi)[1]
        speed = ARROW * self.L * velocity
        return [tip, (tip[0] - speed * math.sin(phi), tip[1] + speed * math.cos(phi))]

    def _arm(self, phi: float) -> list[tuple[float, float]]:
        return [(0.0, self.H), (self.L * math.cos(phi), self.H + self.L * math.sin(phi))]

    def sketch_scene(self) -> dict[str, Any]:
        """The still scene (ground, wall, stand), the view, what to zoom on, units, the handles and the options."""
        throw = self.outcome_spaces["throw"]
        low, high = float(throw.low[0]) - 1.0, max(float(throw.high[0]), self.wall) + 1.0
        top = float(throw.high[1]) + 0.5
        reach = 1.3 * self.L
        launch = math.pi / 4                                   # the handles start on a 45° throw at 5 m/s
        tip = (self.L * math.cos(launch - math.pi / 2), self.H + self.L * math.sin(launch - math.pi / 2))
        head = (tip[0] + ARROW * 5.0 * math.cos(launch), tip[1] + ARROW * 5.0 * math.sin(launch))
        return {
            "view": [low, -0.5, high, top],
            "focus": [-reach, -0.2, reach, self.H + reach],
            "axes": {"x": "x (m)", "y": "height (m)"},
            "still": [[(low, 0.0), (high, 0.0)], [(self.wall, 0.0), (self.wall, top)], [(0.0, 0.0), (0.0, self.H)]],
            "handle": {"pivot": [0.0, self.H], "length": self.L},
            "outcomes": {"throw": {"labels": ["lands at x", "apex height"], "units": ["m", "m"]},
                         "place": {"labels": ["angle"], "units": ["rad"], "degrees": True}},
            "options": [{"name": "rest", "label": "end at rest (place the ball where you let go)",
                         "default_for": ["place"]},
                        {"name": "aim", "label": "aim the throw with handles (release angle and speed)",
                         "default_for": ["throw"]}],
            "aim": {"option": "aim", "points": [tip, head], "names": ["release angle", "release speed"],
                    "hint": f"Drag the round handle to turn the arm to where it lets go, and the arrow's head to set "
                            f"the ball's speed and direction at release ({ARROW * 5:g} m of arrow = 5 m/s).",
                    "scale": ARROW},
            "hint": "Grab the arm by its tip and drag it through a movement; let go where it should stop. The "
                    "learner gets a 3.5 s movement of the same shape, whatever your speed.",
        }

    def sketch_outcome(self, space: str, value: np.ndarray) -> list[list[tuple[float, float]]]:
        """A goal or outcome drawn in the scene: a throw's landing cross and apex height; a placing angle's ray."""
        v = np.asarray(value, dtype=float).reshape(-1).tolist()
        if space == "throw":
            x, h = v
            return landing(x, h, 0.25, 0.2)
        reach = 1.25 * self.L
        return [[(0.0, self.H), (reach * math.cos(v[0]), self.H + reach * math.sin(v[0]))]]

    def fit_sketch(self, points: np.ndarray, times: np.ndarray, rest: bool = False, aim: bool = False) -> np.ndarray:
        """The policy θ of a dragged trace of the arm, or of the aiming handles (see the module docstring).

        ``points`` (n, 2) are pointer positions in the scene, ``times`` (n,) their time stamps. Drag: each point
        gives an angle about the pivot; the accelerations are the bounded least squares fit (|φ̈_i| ≤ A) of φ at
        the trace's times stretched over the movement, with ``rest`` ending exactly at the last angle with
        φ̇ = 0. Aim: the two points are the handles (the release angle, the arrow's head).
        """
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        times = np.asarray(times, dtype=float).reshape(-1)
        if len(points) < 2 or times.shape != (len(points),):
            raise ValueError("a trace needs at least 2 points, each with a time")
        n = self.policy_space.dim // 2
        rows = _release_rows(self.T, n)
        if aim:
            acc = self._aimed(points[:2], rows)
        else:
            phi = np.unwrap(np.arctan2(points[:, 1] - self.H, points[:, 0]))
            span = times[-1] - times[0]
            total = n * self.T
            s = (times - times[0]) / span * total if span > 0 else np.linspace(0.0, total, len(points))
            durations = np.full(n, self.T)
            design = np.stack([self._angles(np.eye(n)[j], durations, s) for j in range(n)], axis=1)
            if rest:
                acc = _meet(design, phi, rows, np.array([phi[-1], 0.0]), self.A)
            else:
                from scipy.optimize import lsq_linear

                acc = lsq_linear(design, phi, bounds=(-self.A, self.A), method="bvls").x
        theta = np.ones(2 * n)
        theta[0::2] = np.clip(acc / self.A, -1.0, 1.0)
        return theta

    def _aimed(self, handles: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """The smoothest accelerations releasing at the handles' state (of φ_r and its turns, the reachable one)."""
        (x0, y0), (x1, y1) = handles
        phi = math.atan2(y0 - self.H, x0)
        tip = np.array([self.L * math.cos(phi), self.H + self.L * math.sin(phi)])
        tangent = np.array([-math.sin(phi), math.cos(phi)])
        velocity = float(np.dot(np.array([x1, y1]) - tip, tangent)) / ARROW / self.L
        n = rows.shape[1]
        best = None
        for turns in (0, 1, -1, 2, -2):
            acc = _meet(1e-3 * np.eye(n), np.zeros(n), rows, np.array([phi + 2 * math.pi * turns, velocity]), self.A)
            miss = float(np.abs(rows @ acc - [phi + 2 * math.pi * turns, velocity]).max())
            if best is None or miss < best[0] - EXACT:
                best = (miss, acc)
            if miss < EXACT:
                break
        return best[1]
