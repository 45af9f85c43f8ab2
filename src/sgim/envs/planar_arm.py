"""PlanarArm: an n-joint planar arm that reaches with its hand and points with its last link.

The base is at the origin; joint angles are relative (q₁ from the +x axis, q_i from link i−1). Each joint is
a servo with a proportional controller: from its rest angle r_i it is driven towards a target angle a_i with
gain k_i (1/s) for the movement's duration D. Its first-order response has a closed form, so the final
posture needs no time stepping:

    q_i = r_i + (a_i − r_i)·(1 − exp(−k_i·D)).

A policy θ ∈ [-1, 1]^(2n) reads as (a₁, k₁, …, a_n, k_n) with a_i = max_angle_i·θ_{2i−1} and
k_i = max_gain·(θ_{2i} + 1)/2: for every joint a target and how firmly it is driven there. A joint with
k ≈ 0 stays at rest whatever its target, so the map θ → posture is redundant and non-linear, as in BallArm.

Outcomes (every movement produces both):
    hand (x, y) — the tip of the last link, x = Σ l_i cos(q₁ + … + q_i), y = Σ l_i sin(q₁ + … + q_i);
        Euclidean distance over the box [−R, R]², R = Σ l_i.
    direction (φ,) — the absolute direction of the last link, q₁ + … + q_n wrapped into (−π, π]; periodic.

As in BallArm, the kinematics is written once on operators that floats and numpy arrays share: ``execute``
runs it on Python floats, ``execute_batch`` on arrays.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache

import numpy as np

from ..checks import number
from ..spaces import Box, OutcomeSpace
from .ballarm import _ArrayMath, _ScalarMath, wrap_angle
from .drawing import circle, cross

POSTURE_GRID = 60_000      # [unpublished] postures of the grid the inverse kinematics starts from
IK_ITERATIONS = 200        # damped least-squares steps (points near the workspace boundary converge slowly)
IK_DAMPING = 1e-3          # λ of the damped least squares, in units of R (keeps steps finite at singularities)
REACHED = 1e-6             # a hand target counts as reachable when the IK ends within REACHED·R of it


class _Scalar(_ScalarMath):
    exp = math.exp


class _Array(_ArrayMath):
    exp = np.exp


def _per_joint(value: float | Sequence[float], n: int, name: str) -> tuple[float, ...]:
    values = np.asarray(value, dtype=float)
    if values.ndim == 0:
        values = np.full(n, float(values))
    if values.shape != (n,):
        raise ValueError(f"{name} needs one value per joint ({n}), got {len(values)}")
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{name} must be finite, got {values.tolist()}")
    return tuple(float(v) for v in values)


class PlanarArm:
    """An n-joint planar arm with servoed joints; outcomes ``hand`` (x, y) and ``direction`` (φ,).

    Args:
        n_joints: number of joints n; the policy space is [-1, 1]^(2n) [3].
        link_lengths: one length per link in metres [equal links summing to 1].
        max_angle: joint limit(s) in radians, one value for every joint or one per joint: targets lie in
            [−max_angle_i, max_angle_i] [2.0].
        max_gain: largest servo gain k in 1/s [10].
        duration: movement duration D in seconds [0.5]; only max_gain·duration matters (it bounds the
            fraction 1 − exp(−k·D) of the way to its target a joint can cover).
        rest_angles: the posture every movement starts from, inside the joint limits [all 0: arm along +x].
        benchmark_step: grid step of the hand benchmark, in metres [0.1].
        n_direction_benchmark: number of evenly spaced direction benchmark angles [64].
    """

    def __init__(self, n_joints: int = 3, link_lengths: Sequence[float] | None = None,
                 max_angle: float | Sequence[float] = 2.0, max_gain: float = 10.0, duration: float = 0.5,
                 rest_angles: Sequence[float] | None = None, benchmark_step: float = 0.1,
                 n_direction_benchmark: int = 64):
        number(n_joints, "n_joints", low=1, integer=True)
        self.n = n_joints
        self.lengths = _per_joint(link_lengths if link_lengths is not None else 1.0 / n_joints, n_joints,
                                  "link_lengths")
        self.max_angle = _per_joint(max_angle, n_joints, "max_angle")
        self.rest = _per_joint(rest_angles if rest_angles is not None else 0.0, n_joints, "rest_angles")
        for name, values in (("link_lengths", self.lengths), ("max_angle", self.max_angle)):
            if min(values) <= 0:
                raise ValueError(f"{name} must be positive, got {list(values)}")
        for name, value in (("max_gain", max_gain), ("duration", duration), ("benchmark_step", benchmark_step)):
            number(value, name, low=0.0, low_open=True)
        outside = [i for i in range(n_joints) if abs(self.rest[i]) > self.max_angle[i]]
        if outside:
            raise ValueError(f"rest_angles {[self.rest[i] for i in outside]} of joints {outside} are outside the "
                             f"joint limits ±max_angle {[self.max_angle[i] for i in outside]}")
        number(n_direction_benchmark, "n_direction_benchmark", low=1, integer=True)
        self.max_gain, self.duration = float(max_gain), float(duration)
        self.benchmark_step, self.n_direction_benchmark = float(benchmark_step), int(n_direction_benchmark)
        self.reach = float(sum(self.lengths))
        self.policy_space = Box(-np.ones(2 * n_joints), np.ones(2 * n_joints))
        self.outcome_spaces = {
            "hand": OutcomeSpace([-self.reach, -self.reach], [self.reach, self.reach]),
            "direction": OutcomeSpace([-math.pi], [math.pi], periodic=True),
        }

    def params(self) -> dict[str, int | float | list[float]]:
        """The constructor arguments, for records and manifests."""
        return {"n_joints": self.n, "link_lengths": list(self.lengths), "max_angle": list(self.max_angle),
                "max_gain": self.max_gain, "duration": self.duration, "rest_angles": list(self.rest),
                "benchmark_step": self.benchmark_step, "n_direction_benchmark": self.n_direction_benchmark}

    # -- kinematics (one code path for floats and arrays) ------------------------------------------------

    def _posture(self, theta, xp) -> list:
        """Final joint angles q_i of θ (``theta[j]`` is θ_j: a float, or an array over movements)."""
        half_gain_time = 0.5 * self.max_gain * self.duration
        return [r + (limit * theta[2 * i] - r) * (1.0 - xp.exp(-half_gain_time * (theta[2 * i + 1] + 1.0)))
                for i, (r, limit) in enumerate(zip(self.rest, self.max_angle, strict=True))]

    def _forward(self, q, xp):
        """(x, y, wrapped direction) of the hand for joint angles ``q[i]`` (floats or arrays)."""
        x = y = angle = 0.0
        for length, qi in zip(self.lengths, q, strict=True):
            angle = angle + qi
            x = x + length * xp.cos(angle)
            y = y + length * xp.sin(angle)
        return x, y, wrap_angle(angle, xp)

    # -- the Environment contract -------------------------------------------------------------------------

    def execute(self, theta: np.ndarray) -> dict[str, np.ndarray]:
        """One movement θ (shape (2n,), in [-1, 1]) → {"hand": (x, y), "direction": (φ,)}."""
        values = np.asarray(theta, dtype=float)
        if values.shape != (2 * self.n,):
            self.policy_space.check(values)
            raise ValueError(f"execute takes one policy of shape ({2 * self.n},), got {values.shape}")
        th = values.tolist()
        if not all(-1.0 <= v <= 1.0 for v in th):
            self.policy_space.check(values)
        x, y, direction = self._forward(self._posture(th, _Scalar), _Scalar)
        return {"hand": np.array((x, y)), "direction": np.array((direction,))}

    def joint_angles(self, thetas: np.ndarray) -> np.ndarray:
        """Final joint angles of an (m, 2n) array of policies, as an (m, n) array."""
        th = self.policy_space.check(thetas).reshape(-1, 2 * self.n)
        return np.stack(self._posture(th.T, _Array), axis=1)

    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hand positions (m, 2) and wrapped directions (m,) of an (m, n) array of joint angles."""
        x, y, direction = self._forward(np.asarray(q, dtype=float).reshape(-1, self.n).T, _Array)
        return np.stack([x, y], axis=1), direction

    def execute_batch(self, thetas: np.ndarray) -> list[dict[str, np.ndarray]]:
        """``execute`` for each row of an (m, 2n) array, vectorised."""
        hands, directions = self.forward(self.joint_angles(thetas))
        return [{"hand": hand, "direction": direction} for hand, direction in zip(hands, directions[:, None],
                                                                                   strict=True)]

    def outcome_range(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Bounds every outcome satisfies: the hand stays within reach R, the direction in [−π, π]."""
        return {"hand": (np.full(2, -self.reach), np.full(2, self.reach)),
                "direction": (np.array([-math.pi]), np.array([math.pi]))}

    # -- inverse kinematics, for the benchmark and the teachers ---------------------------------------------

    @property
    def cover(self) -> float:
        """The largest fraction 1 − exp(−max_gain·D) of the way to its target a joint covers (at full gain)."""
        return 1.0 - math.exp(-self.max_gain * self.duration)

    def joint_range(self) -> tuple[np.ndarray, np.ndarray]:
        """Lowest and highest final angle of every joint (targets at the limits, full gain)."""
        rest, limit = np.array(self.rest), np.array(self.max_angle)
        return rest + (-limit - rest) * self.cover, rest + (limit - rest) * self.cover

    def policy_for(self, q: np.ndarray) -> np.ndarray:
        """The policies reaching joint angles ``q`` (m, n) at full gain (the inverse of ``joint_angles``).

        Every q inside ``joint_range()`` has one; ``ValueError`` for angles outside it.
        """
        q = np.asarray(q, dtype=float).reshape(-1, self.n)
        rest, limit = np.array(self.rest), np.array(self.max_angle)
        targets = (rest + (q - rest) / self.cover) / limit
        if np.any(np.abs(targets) > 1 + 1e-12):
            raise ValueError("joint angles outside joint_range() cannot be reached by any policy")
        theta = np.ones((len(q), 2 * self.n))
        theta[:, 0::2] = np.clip(targets, -1.0, 1.0)
        return theta

    def posture_grid(self) -> np.ndarray:
        """A regular grid of about ``POSTURE_GRID`` postures over ``joint_range()``, as an (m, n) array."""
        per_joint = max(3, round(POSTURE_GRID ** (1 / self.n)))
        low, high = self.joint_range()
        axes = [np.linspace(lo, hi, per_joint) for lo, hi in zip(low, high, strict=True)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, self.n)

    def inverse_kinematics(self, targets: np.ndarray, start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles placing the hand at each of ``targets`` (m, 2), from postures ``start`` (m, n).

        Damped least squares, projected onto ``joint_range()`` after every step. Returns the postures and
        a boolean per target: whether the hand ends within ``REACHED·R`` of it (a target outside the
        workspace is never reached; a reachable one may be missed from a bad start).
        """
        low, high = self.joint_range()
        targets = np.asarray(targets, dtype=float).reshape(-1, 2)
        q = np.clip(np.array(start, dtype=float).reshape(-1, self.n), low, high)
        lengths = np.array(self.lengths)
        damping = (IK_DAMPING * self.reach) ** 2 * np.eye(2)
        for _ in range(IK_ITERATIONS):
            phi = np.cumsum(q, axis=1)
            px, py = lengths * np.cos(phi), lengths * np.sin(phi)
            residual = targets - np.stack([px.sum(axis=1), py.sum(axis=1)], axis=1)
            # joint j moves every link after it: its column sums the links from j to the tip
            tail_x, tail_y = np.cumsum(px[:, ::-1], axis=1)[:, ::-1], np.cumsum(py[:, ::-1], axis=1)[:, ::-1]
            jacobian = np.stack([-tail_y, tail_x], axis=1)                                  # (m, 2, n)
            step = np.linalg.solve(jacobian @ jacobian.transpose(0, 2, 1) + damping, residual[..., None])
            q = np.clip(q + (jacobian.transpose(0, 2, 1) @ step)[..., 0], low, high)
        hands, _ = self.forward(q)
        return q, np.linalg.norm(hands - targets, axis=1) <= REACHED * self.reach

    def solve_hand(self, targets: np.ndarray, rng: np.random.Generator | None = None,
                   candidates: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """``inverse_kinematics`` started from the posture of ``posture_grid()`` whose hand is nearest each target
        (or, with ``rng``, a random one of the ``candidates`` nearest, so that different seeds choose
        different elbow configurations)."""
        postures = self.posture_grid()
        hands, _ = self.forward(postures)
        targets = np.asarray(targets, dtype=float).reshape(-1, 2)
        from scipy.spatial import cKDTree  # here, not at import: scipy.spatial alone costs ~0.5 s

        _, nearest = cKDTree(hands).query(targets, k=candidates)
        nearest = nearest.reshape(len(targets), candidates)
        pick = rng.integers(candidates, size=len(targets)) if rng is not None else np.zeros(len(targets), int)
        return self.inverse_kinematics(targets, postures[nearest[np.arange(len(targets)), pick]])

    # -- benchmark ----------------------------------------------------------------------------------------

    def benchmark(self) -> dict[str, np.ndarray]:
        """Evaluation goals: the reachable points of a regular hand grid, and the reachable directions.

        Hand: grid points of step ``benchmark_step`` over [−R, R]², kept when the inverse kinematics
        (``solve_hand``) puts the hand within 1e-6·R of them.
        Direction: ``n_direction_benchmark`` angles −π + 2π(k+1)/n, kept when some posture points the last
        link there (the reachable directions are the interval Σ joint_range(), wrapped). Fixed, independent
        of any seed, and computed once per set of parameters (cached).
        """
        return {k: v.copy() for k, v in _benchmark(tuple(sorted(
            (k, tuple(v) if isinstance(v, list) else v) for k, v in self.params().items()))).items()}

    # -- drawing, for a person demonstrating in the web room (``sgim teach``) --------------------------------

    def sketch(self, theta: np.ndarray, fps: float = 30.0) -> list[list[list[tuple[float, float]]]]:
        """What movement θ looks like: per frame (``fps`` per second of the duration D), the arm as one polyline
        from the base through every joint to the hand, each joint on its servo's response (the closed form)."""
        th = self.policy_space.check(theta)
        rest, limit = np.array(self.rest), np.array(self.max_angle)
        target, gain = limit * th[0::2], 0.5 * self.max_gain * (th[1::2] + 1.0)
        frames = []
        for t in np.linspace(0.0, self.duration, max(2, math.ceil(self.duration * fps) + 1)).tolist():
            q = np.cumsum(rest + (target - rest) * (1.0 - np.exp(-gain * t)))
            x, y = np.cumsum(np.array(self.lengths) * np.cos(q)), np.cumsum(np.array(self.lengths) * np.sin(q))
            frames.append([[(0.0, 0.0), *zip(x.tolist(), y.tolist(), strict=True)]])
        return frames

    def sketch_scene(self) -> dict:
        """The still scene (the circle of reach, the base), the view box, units; no handle: the person drags the
        hand."""
        r = self.reach
        return {"view": [-1.15 * r, -1.15 * r, 1.15 * r, 1.15 * r],
                "still": [circle(0.0, 0.0, r, 72), [(-0.05 * r, -0.05 * r), (0.05 * r, -0.05 * r), (0.0, 0.05 * r),
                                                    (-0.05 * r, -0.05 * r)]],
                "axes": {"x": "x (m)", "y": "y (m)"},
                "outcomes": {"hand": {"labels": ["x", "y"], "units": ["m", "m"]},
                             "direction": {"labels": ["direction"], "units": ["rad"], "degrees": True}},
                "hint": "Drag the hand along a path and let go where it should end: the arm ends there (its "
                        "servos make the timing; the path chooses how the elbows bend).",
                "handle": None, "options": []}

    def sketch_outcome(self, space: str, value: np.ndarray) -> list[list[tuple[float, float]]]:
        """A goal or outcome in the scene: a cross at a hand position; a ray from the base for a direction."""
        v = np.asarray(value, dtype=float).reshape(-1).tolist()
        if space == "hand":
            return cross(v[0], v[1], 0.04 * self.reach)
        return [[(0.0, 0.0), (1.1 * self.reach * math.cos(v[0]), 1.1 * self.reach * math.sin(v[0]))]]

    def fit_sketch(self, points: np.ndarray, times: np.ndarray) -> np.ndarray:
        """The policy θ whose movement ends where a dragged trace of the hand ends.

        Each servo's response is fixed by its gain, so the trace's timing is not fitted: the fit follows the
        trace with the inverse kinematics (damped least squares from the rest posture, warm-started point
        after point, so the path chooses the elbow configuration), and drives every joint at full gain to
        the posture it ends in (``policy_for``). A point out of reach ends as near as the arm gets.
        """
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        if len(points) < 2 or np.asarray(times).shape != (len(points),):
            raise ValueError("a trace needs at least 2 points, each with a time")
        low, high = self.joint_range()
        q = np.clip(np.array(self.rest), low, high)[None, :]
        for point in points[np.linspace(0, len(points) - 1, min(len(points), 12)).round().astype(int)]:
            q, _ = self.inverse_kinematics(point[None, :], q)
        return self.policy_for(np.clip(q, low, high))[0]

    def __repr__(self) -> str:
        return (f"PlanarArm(n_joints={self.n}, link_lengths={list(self.lengths)}, max_angle={list(self.max_angle)}, "
                f"max_gain={self.max_gain}, duration={self.duration})")


def grid(low: np.ndarray, high: np.ndarray, step: float, offset: float = 0.0) -> np.ndarray:
    """Points low + offset + k·step of the box [low, high] (2-D), as an (m, 2) array."""
    axes = [np.arange(lo + offset, hi + step / 2, step) for lo, hi in zip(low, high, strict=True)]
    points = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 2)
    return points[np.all(points <= high + 1e-12, axis=1)]


@lru_cache(maxsize=8)
def _benchmark(params: tuple) -> dict[str, np.ndarray]:
    env = PlanarArm(**{k: list(v) if isinstance(v, tuple) else v for k, v in params})
    hand = env.outcome_spaces["hand"]
    points = grid(hand.low, hand.high, env.benchmark_step)
    _, reached = env.solve_hand(points)
    n = env.n_direction_benchmark
    angles = -math.pi + 2 * math.pi * (np.arange(n) + 1) / n
    low, high = (float(np.sum(bound)) for bound in env.joint_range())
    # φ is reachable when φ + 2πm lies in [low, high] for some integer m
    reachable = np.floor((high - angles) / (2 * math.pi)) >= np.ceil((low - angles) / (2 * math.pi))
    return {"hand": points[reached], "direction": angles[reachable][:, None]}
