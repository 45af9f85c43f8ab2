"""BallArm: the paper's 1-DOF arm that throws or places a ball (SPEC §4).

The arm (length L, pivot at height H) turns in the vertical plane; φ is measured from the +x axis,
towards the wall. It starts at φ = 0 at rest. A policy θ ∈ [-1, 1]^14 reads as
(φ̈₁, t₁, …, φ̈₇, t₇) with φ̈_i = A·θ_{2i-1} and t_i = T·(θ_{2i} + 1)/2: a piecewise-constant
acceleration, integrated exactly segment by segment (no time stepping). At the end of the motion the ball
leaves the tip with the tip's position and velocity.

Outcomes:
    throw (x, h) — always produced: where the ball lands (a ball that reaches the wall at x = ``wall``
        first bounces back elastically, landing at 2·wall − x_free) and the apex height of its flight.
    place (φ,) — produced only when the final angular speed |φ̇| < ``v_max``: the final angle wrapped
        to (−π, π]; distance is angular.

The physics is written once, on operators that floats and numpy arrays share; ``execute`` runs it on
Python floats (a single movement costs a few microseconds) and ``execute_batch`` on arrays.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..checks import number
from ..spaces import Box, OutcomeSpace
from .ballarm_drawing import Drawing

N_SEGMENTS = 7  # [paper] 7 (acceleration, duration) pairs: a 14-D policy space


class _ScalarMath:
    cos, sin, sqrt, ceil = math.cos, math.sin, math.sqrt, math.ceil
    maximum = staticmethod(max)


class _ArrayMath:
    cos, sin, sqrt, ceil, maximum = np.cos, np.sin, np.sqrt, np.ceil, np.maximum


def wrap_angle(phi, xp=_ArrayMath):
    """φ wrapped into (−π, π] (up to rounding: values within ~1e-15 of ±π may land just past it)."""
    return phi - 2 * math.pi * xp.ceil((phi - math.pi) / (2 * math.pi))


class BallArm(Drawing):
    """The paper's throwing/placing arm. Every unpublished constant is a parameter with SPEC's default.

    It draws itself for ``sgim teach`` (``sketch``, ``fit_sketch``, …: ``sgim.envs.ballarm_drawing``).

    Args:
        arm_length: L in metres [unpublished, 1].
        pivot_height: H in metres [unpublished, 1]; must be ≥ L (the tip never goes below the ground).
        max_acceleration: A in rad/s² [unpublished, 10].
        max_duration: T in seconds [unpublished, 0.5].
        gravity: g in m/s² (9.81).
        wall: x of the immobile wall [paper, 10].
        v_max: placing threshold on |φ̇| in rad/s [paper, 0.01].
        throw_low, throw_high: the throwing box (x, h) [unpublished, [-10, 10] × [0, 10]].
        benchmark_step: grid step of the throwing benchmark in metres [unpublished, 1].
        n_place_benchmark: number of evenly spaced placing benchmark angles [64].
    """

    def __init__(self, arm_length: float = 1.0, pivot_height: float = 1.0, max_acceleration: float = 10.0,
                 max_duration: float = 0.5, gravity: float = 9.81, wall: float = 10.0, v_max: float = 0.01,
                 throw_low: tuple[float, float] = (-10.0, 0.0), throw_high: tuple[float, float] = (10.0, 10.0),
                 benchmark_step: float = 1.0, n_place_benchmark: int = 64):
        for name, value in [("arm_length", arm_length), ("max_acceleration", max_acceleration),
                            ("max_duration", max_duration), ("gravity", gravity), ("v_max", v_max),
                            ("benchmark_step", benchmark_step)]:
            number(value, name, low=0.0, low_open=True)
        if not pivot_height >= arm_length:
            raise ValueError(f"pivot_height ({pivot_height}) must be >= arm_length ({arm_length}): "
                             f"the tip would go below the ground")
        if not wall > arm_length:
            raise ValueError(f"wall ({wall}) must be beyond the arm's reach (arm_length={arm_length})")
        if int(n_place_benchmark) < 1:
            raise ValueError(f"n_place_benchmark must be >= 1, got {n_place_benchmark}")
        self.L, self.H = float(arm_length), float(pivot_height)
        self.A, self.T, self.g = float(max_acceleration), float(max_duration), float(gravity)
        self.wall, self.v_max = float(wall), float(v_max)
        self.benchmark_step, self.n_place_benchmark = float(benchmark_step), int(n_place_benchmark)
        self.policy_space = Box(-np.ones(2 * N_SEGMENTS), np.ones(2 * N_SEGMENTS))
        self.outcome_spaces = {
            "throw": OutcomeSpace(throw_low, throw_high),
            "place": OutcomeSpace([-math.pi], [math.pi], periodic=True),
        }

    def params(self) -> dict[str, float | int | list[float]]:
        """The constructor arguments, for records and manifests."""
        throw = self.outcome_spaces["throw"]
        return {"arm_length": self.L, "pivot_height": self.H, "max_acceleration": self.A,
                "max_duration": self.T, "gravity": self.g, "wall": self.wall, "v_max": self.v_max,
                "throw_low": throw.low.tolist(), "throw_high": throw.high.tolist(),
                "benchmark_step": self.benchmark_step, "n_place_benchmark": self.n_place_benchmark}

    # -- physics (one code path for floats and arrays) -------------------------------------------------

    def _motion(self, accelerations, durations):
        """Final (φ, φ̇) after the piecewise-constant accelerations, integrated in closed form."""
        phi = velocity = 0.0
        for acc, dur in zip(accelerations, durations, strict=True):
            phi = phi + velocity * dur + 0.5 * acc * dur * dur
            velocity = velocity + acc * dur
        return phi, velocity

    def _flight(self, phi, velocity, xp):
        """(x, h, wrapped φ) of the ball released at the tip in state (φ, φ̇)."""
        c, s = xp.cos(phi), xp.sin(phi)
        x0, z0 = self.L * c, self.H + self.L * s
        vx, vz = -self.L * velocity * s, self.L * velocity * c
        t_land = (vz + xp.sqrt(vz * vz + 2 * self.g * z0)) / self.g
        x_free = x0 + vx * t_land
        x = x_free - 2 * xp.maximum(x_free - self.wall, 0.0)
        apex = z0 + xp.maximum(vz, 0.0) ** 2 / (2 * self.g)
        return x, apex, wrap_angle(phi, xp)

    # -- the Environment contract -----------------------------------------------------------------------

    def execute(self, theta: np.ndarray) -> dict[str, np.ndarray]:
        """One movement θ (shape (14,), in [-1, 1]) → {"throw": (x, h), "place": (φ,) if |φ̇| < v_max}."""
        values = np.asarray(theta, dtype=float)
        if values.shape != (2 * N_SEGMENTS,):
            self.policy_space.check(values)
            raise ValueError(f"execute takes one policy of shape ({2 * N_SEGMENTS},), got {values.shape}")
        th = values.tolist()
        if not all(-1.0 <= v <= 1.0 for v in th):
            self.policy_space.check(values)
        A, half_T = self.A, 0.5 * self.T
        phi, velocity = self._motion([A * a for a in th[0::2]], [half_T * (d + 1.0) for d in th[1::2]])
        x, h, angle = self._flight(phi, velocity, _ScalarMath)
        out = {"throw": np.array((x, h))}
        if abs(velocity) < self.v_max:
            out["place"] = np.array((angle,))
        return out

    def simulate(self, thetas: np.ndarray) -> dict[str, np.ndarray]:
        """Vectorised physics for an (n, 14) array: final ``phi``, ``velocity``, ``x``, ``h``, ``angle``."""
        th = self.policy_space.check(thetas)
        th = th.reshape(-1, 2 * N_SEGMENTS)
        phi, velocity = self._motion((self.A * th[:, 0::2]).T, (0.5 * self.T * (th[:, 1::2] + 1.0)).T)
        x, h, angle = self._flight(phi, velocity, _ArrayMath)
        return {"phi": phi, "velocity": velocity, "x": x, "h": h, "angle": angle}

    def execute_batch(self, thetas: np.ndarray) -> list[dict[str, np.ndarray]]:
        """``execute`` for each row of an (n, 14) array, vectorised."""
        sim = self.simulate(thetas)
        throws = np.stack([sim["x"], sim["h"]], axis=1)
        placed = np.abs(sim["velocity"]) < self.v_max
        angles = sim["angle"][:, None]
        return [{"throw": throws[i], "place": angles[i]} if placed[i] else {"throw": throws[i]}
                for i in range(len(throws))]

    def outcome_range(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Bounds every outcome satisfies (not the goal boxes): speed ≤ 7·A·T gives the throw's limits."""
        v = self.L * N_SEGMENTS * self.A * self.T
        z_top = self.H + self.L
        t_max = (v + math.sqrt(v * v + 2 * self.g * z_top)) / self.g
        return {"throw": (np.array([-(self.L + v * t_max), 0.0]), np.array([self.wall, z_top + v * v / (2 * self.g)])),
                "place": (np.array([-math.pi]), np.array([math.pi]))}

    # -- benchmark ------------------------------------------------------------------------------------

    def full_duration_policies(self, speeds: np.ndarray, fractions: np.ndarray) -> np.ndarray:
        """Policies with every t_i = T that release at speed ``speeds[j]``, spanning the reachable angles.

        With all durations equal to T, φ̇ = T·Σa_i and φ = T²·Σ c_i a_i (c_i = 7.5 − i) are linear in the
        accelerations, so at a given speed the reachable angles form an interval whose ends are the
        greedy solutions of two small linear programmes; ``fractions`` in [0, 1] interpolate between them
        (over at most one period). Returns an (len(speeds) * len(fractions), 14) array.
        """
        weights = N_SEGMENTS - np.arange(N_SEGMENTS) - 0.5
        total = np.asarray(speeds, dtype=float) / self.T                  # Σ a_i required
        lo, hi = self._greedy(total, np.argsort(weights)), self._greedy(total, np.argsort(-weights))
        width = self.T ** 2 * ((hi - lo) @ weights)
        span = np.minimum(1.0, np.divide(2 * math.pi, width, out=np.ones_like(width), where=width > 0))
        lam = (np.asarray(fractions)[None, :] * span[:, None])[..., None]   # (speeds, fractions, 1)
        acc = lo[:, None, :] + lam * (hi - lo)[:, None, :]
        theta = np.empty((*acc.shape[:2], 2 * N_SEGMENTS))
        theta[..., 0::2] = np.clip(acc / self.A, -1.0, 1.0)
        theta[..., 1::2] = 1.0
        return theta.reshape(-1, 2 * N_SEGMENTS)

    def _greedy(self, total: np.ndarray, order: np.ndarray) -> np.ndarray:
        """Accelerations in [-A, A] summing to ``total``, raised from -A in the given segment order."""
        acc = np.full((len(total), N_SEGMENTS), -self.A)
        remaining = total + N_SEGMENTS * self.A
        for i in order:
            step = np.clip(remaining, 0.0, 2 * self.A)
            acc[:, i] += step
            remaining = remaining - step
        return acc

    def benchmark(self) -> dict[str, np.ndarray]:
        """Evaluation goals: the reachable points of a regular throwing grid, and evenly spaced angles.

        Throw: grid points of step ``benchmark_step`` over the throwing box, kept when a released ball
        lands within half a cell (per axis) of them; the release states are swept densely through
        ``full_duration_policies`` (every speed |φ̇| ≤ 7·A·T and every angle reachable at it).
        Place: ``n_place_benchmark`` angles −π + 2π(k+1)/n, k = 0…n−1. Fixed, independent of any seed,
        and computed once per set of parameters (cached).
        """
        return {k: v.copy() for k, v in _benchmark(tuple(sorted(
            (k, tuple(v) if isinstance(v, list) else v) for k, v in self.params().items()))).items()}

    def __repr__(self) -> str:
        return f"BallArm(arm_length={self.L}, pivot_height={self.H}, A={self.A}, T={self.T})"


SWEEP_SPEEDS, SWEEP_FRACTIONS = 701, 361  # [unpublished] sweep density: finer sweeps keep the same points


@lru_cache(maxsize=8)
def _benchmark(params: tuple) -> dict[str, np.ndarray]:
    env = BallArm(**{k: list(v) if isinstance(v, tuple) else v for k, v in params})
    throw = env.outcome_spaces["throw"]
    step = env.benchmark_step
    axes = [np.arange(lo, hi + step / 2, step) for lo, hi in zip(throw.low, throw.high, strict=True)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 2)
    v_top = N_SEGMENTS * env.A * env.T
    sweep = env.simulate(env.full_duration_policies(np.linspace(-v_top, v_top, SWEEP_SPEEDS),
                                                    np.linspace(0.0, 1.0, SWEEP_FRACTIONS)))
    reached = np.stack([sweep["x"], sweep["h"]], axis=1)
    from scipy.spatial import cKDTree  # here, not at import: scipy.spatial alone costs ~0.5 s

    near, _ = cKDTree(reached).query(grid, k=1, p=np.inf, distance_upper_bound=step / 2 + 1e-9)
    n = env.n_place_benchmark
    place = -math.pi + 2 * math.pi * (np.arange(n) + 1) / n
    return {"throw": grid[np.isfinite(near)], "place": place[:, None]}
