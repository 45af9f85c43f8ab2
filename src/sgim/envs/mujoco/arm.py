"""MujocoArm: the paper's throwing and placing task in real physics, plus reaching.

A 3-joint arm (shoulder, elbow, wrist: links of 0.4, 0.35 and 0.16 m to the palm) turns in the vertical
x-z plane on a 0.75 m pedestal; position servos with force limits drive the joints. It starts with every
joint in the middle of its range, the arm straight and raised, holding a ball (radius 4 cm) 1.52 m above
the floor by a weld equality; a shelf stands behind it (top at z = 0.9 m, x ∈ [-0.7, -0.3]).
θ ∈ [-1, 1]^13: 4 basis-function weights per joint (``MujocoEnvironment``) and the release time, in
[0, duration]. The model is ``arm.xml`` next to this file.

Outcomes (each movement produces at most one of throw and place):
    throw (x, h) — a flight: the ball leaves the hand at ``v_throw`` or faster and first touches the floor
        (not the shelf): x where it does, h the highest point of its centre between release and then.
    place (x) — the ball ends at rest (speed < ``v_max``) on the shelf, never having touched the floor
        after release: where along the shelf. Random movements do this in 0.07 % of movements; the placer
        teacher every time.
    reach (x, z) — always produced: the palm's final position.
"""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from scipy.spatial import cKDTree

from ...checks import number
from ...spaces import OutcomeSpace
from ..outcomes import Outcome, grid_goals
from .environment import MujocoEnvironment, Release
from .trajectory import Trajectory

MODEL = Path(__file__).with_name("arm.xml")
PALM = 0.16                         # wrist to palm (m), as in arm.xml
THROW_SWEEP = 400                   # [unpublished] random movements whose throws decide the throw benchmark
PLACE_STEP = 0.025                  # [unpublished] spacing of the placing benchmark along the shelf (m)
PLACE_MARGIN = 0.05                 # [unpublished] benchmark and demonstrations keep this far from an edge (m)
REACH_POSTURES = 40                 # [unpublished] postures per joint swept for the reaching benchmark
LIFT = 0.002                        # [unpublished] the placer lets go with the ball this far above the shelf (m)


class MujocoArm(MujocoEnvironment):
    """A 3-joint MuJoCo arm that throws, places on a shelf and reaches (see the module docstring).

    Args:
        duration: seconds the policy acts [1.0]; the release time lies in [0, duration].
        settle: seconds simulated afterwards [1.5].
        basis: basis functions per joint [4].
        v_max: a ball slower than this (m/s) at the end is at rest [0.01].
        v_throw: a ball let go at this speed (m/s) or faster is thrown; slower, it is dropped [1.0].
        throw_low, throw_high: the throwing box (x, h) [(-4, 0), (4, 3)].
        throw_step: grid step (x, h) of the throwing benchmark [(1.0, 0.5)].
        reach_step: grid step of the reaching benchmark (m) [0.2].
        benchmark_movements: random movements (seed 0) whose throws decide the throwing benchmark [400].
        threads: rollout threads [the cores this process may use].
    """

    follow = "ball"      # the body ``sgim render`` keeps in view by default

    def __init__(self, duration: float = 1.0, settle: float = 1.5, basis: int = 4, v_max: float = 0.01,
                 v_throw: float = 1.0, throw_low: tuple[float, float] = (-4.0, 0.0),
                 throw_high: tuple[float, float] = (4.0, 3.0), throw_step: tuple[float, float] = (1.0, 0.5),
                 reach_step: float = 0.2, benchmark_movements: int = THROW_SWEEP, threads: int | None = None):
        number(v_max, "v_max", low=0.0, low_open=True, accepted="a positive speed in m/s")
        number(v_throw, "v_throw", low=0.0, accepted="a speed in m/s >= 0")
        if not (len(throw_step) == 2 and min(throw_step) > 0 and reach_step > 0):
            raise ValueError(f"throw_step (2 values) and reach_step must be positive, got {throw_step}, {reach_step}")
        self.v_max, self.v_throw = float(v_max), float(v_throw)
        self.throw_step, self.reach_step = tuple(map(float, throw_step)), float(reach_step)
        model = mujoco.MjModel.from_xml_path(str(MODEL))
        self.radius = float(model.geom("ball").size[0])
        self.shelf = _top(model, "shelf")
        low, high, _ = self.shelf
        outcomes = {
            "throw": Outcome(OutcomeSpace(throw_low, throw_high), self.throw),
            "place": Outcome(OutcomeSpace([low], [high]), self.place),
            "reach": Outcome(OutcomeSpace([-1.0, -0.25], [1.0, 1.75]), self.reach),
        }
        super().__init__(model, outcomes, basis=basis, duration=duration, settle=settle,
                         extras=[Release("grip", 0.0, duration)], keyframe="start", threads=threads,
                         benchmark_movements=benchmark_movements)
        self._params = {"duration": self.duration, "settle": self.settle, "basis": basis, "v_max": self.v_max,
                        "v_throw": self.v_throw, "throw_low": list(map(float, throw_low)),
                        "throw_high": list(map(float, throw_high)), "throw_step": list(self.throw_step),
                        "reach_step": self.reach_step, "benchmark_movements": benchmark_movements}

    def params(self) -> dict[str, Any]:
        """The constructor arguments that change outcomes (for records and the benchmark cache)."""
        return dict(self._params)

    # -- outcomes -------------------------------------------------------------------------------------------

    def throw(self, t: Trajectory) -> np.ndarray | None:
        """(x, h): where a ball let go at ``v_throw`` or faster first touches the floor, and its highest point
        before; None for a drop, or when it touches the shelf first or never lands."""
        start = t.step_at(t.releases["grip"])
        if np.linalg.norm(t.joint_velocity("ball")[start, :3]) < self.v_throw:
            return None
        floor = np.flatnonzero(t.sensor("ball_floor")[start:, 0] > 0)
        shelf = np.flatnonzero(t.sensor("ball_shelf")[start:, 0] > 0)
        if not len(floor) or (len(shelf) and shelf[0] < floor[0]):
            return None
        land = start + int(floor[0])
        ball = t.joint("ball")
        return np.array([ball[land, 0], ball[start:land + 1, 2].max()])

    def place(self, t: Trajectory) -> np.ndarray | None:
        """(x,) of the ball at rest on the shelf at the end, if it never touched the floor after release."""
        x, z = t.joint("ball")[-1, [0, 2]]
        if np.linalg.norm(t.joint_velocity("ball")[-1, :3]) >= self.v_max:
            return None
        if t.sensor("ball_floor")[t.step_at(t.releases["grip"]):, 0].any():
            return None
        low, high, top = self.shelf
        if low <= x <= high and abs(z - top - self.radius) < 0.01:
            return np.array([x])
        return None

    @staticmethod
    def reach(t: Trajectory) -> np.ndarray:
        """(x, z) of the palm at the end."""
        return t.sensor("hand")[-1, [0, 2]].copy()

    def example(self, kind: str) -> np.ndarray:
        """A hand-built movement (for tests, docs and ``sgim render``): "throw" dips the arm forward, swings it
        up with the elbow bent and lets go at 0.35 s; "place" carries the ball over the shelf (x = -0.5 m) and
        sets it down at the end; "reach" holds a posture and lets go at the end; "still" is θ = 0 (the ball
        is dropped where it starts)."""
        theta = np.zeros(self.policy_space.dim)
        if kind == "throw":
            theta[:self.basis], theta[0] = 1.0, -1.0             # the shoulder dips forward, then swings up
            theta[self.basis:2 * self.basis], theta[-1] = -1.0, -0.3   # the elbow bends; let go at 0.35 s
        elif kind == "place":
            theta = self.placing_policies(np.array([-0.5]))[0]
        elif kind == "reach":
            theta = self.hold_policy(np.array([[0.3, -1.2, -0.6]]), release=1.0)[0]
        elif kind != "still":
            raise ValueError(f"unknown example {kind!r}: use throw, place, reach or still")
        return theta

    # -- kinematics, for the benchmark and the placer ------------------------------------------------------

    def hand_positions(self, postures: np.ndarray) -> np.ndarray:
        """Palm (x, z) of (n, 3) joint angles (forward kinematics of the model)."""
        data = mujoco.MjData(self.model)
        site = self.model.site("palm").id
        out = np.empty((len(postures), 2))
        for i, q in enumerate(np.asarray(postures, dtype=float).reshape(-1, 3)):
            data.qpos[:3] = q
            mujoco.mj_kinematics(self.model, data)
            out[i] = data.site_xpos[site][[0, 2]]
        return out

    def pointing_down(self, palms: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles putting the palm at each (x, z) with the hand pointing straight down, and whether
        they lie inside the servos' ranges (closed-form two-link inverse kinematics for the wrist point)."""
        palms = np.asarray(palms, dtype=float).reshape(-1, 2)
        l1 = float(self.model.body("fore").pos[0])
        l2 = float(self.model.body("hand").pos[0])
        shoulder = self.model.body("upper").pos[[0, 2]]
        wrist = palms + np.array([0.0, PALM]) - shoulder
        cos_elbow = ((wrist ** 2).sum(axis=1) - l1 * l1 - l2 * l2) / (2 * l1 * l2)
        best, best_ok = None, np.zeros(len(palms), bool)
        for sign in (-1.0, 1.0):                            # elbow up (as in the start posture) first
            elbow = sign * np.arccos(np.clip(cos_elbow, -1, 1))
            first = np.arctan2(wrist[:, 1], wrist[:, 0]) - np.arctan2(l2 * np.sin(elbow), l1 + l2 * np.cos(elbow))
            q = np.stack([first, elbow, -math.pi / 2 - first - elbow], axis=1)
            q = (q + math.pi) % (2 * math.pi) - math.pi
            q[:, 0] = np.where(q[:, 0] < self.ctrl_low[0], q[:, 0] + 2 * math.pi, q[:, 0])
            ok = (np.abs(cos_elbow) <= 1) & np.all((q >= self.ctrl_low) & (q <= self.ctrl_high), axis=1)
            best = q if best is None else np.where((ok & ~best_ok)[:, None], q, best)
            best_ok |= ok
        return best, best_ok

    def hold_policy(self, postures: np.ndarray, release: float = 1.0) -> np.ndarray:
        """Policies driving the joints to constant targets ``postures`` (n, 3) and releasing at θ_e =
        ``release``; ``ValueError`` when a posture is farther from the start than the amplitudes allow."""
        weights = (np.asarray(postures, dtype=float).reshape(-1, 3) - self.q0) / self.amplitude
        if np.abs(weights).max(initial=0) > 1:
            raise ValueError("a posture lies beyond the servos' amplitude from the start posture")
        theta = np.repeat(weights, self.basis, axis=1)
        return np.concatenate([theta, np.full((len(theta), 1), float(release))], axis=1)

    def shelf_points(self, offset: float = 0.0) -> np.ndarray:
        """x of ball centres resting on the shelf, every ``PLACE_STEP`` from ``PLACE_MARGIN`` inside its edges
        (shifted by ``offset``), kept where the hand can point down over them."""
        low, high, top = self.shelf
        xs = np.arange(low + PLACE_MARGIN + offset, high - PLACE_MARGIN + 1e-9, PLACE_STEP)
        _, ok = self.pointing_down(np.stack([xs, np.full(len(xs), top + self.radius + LIFT)], axis=1))
        return xs[ok]

    def placing_policies(self, xs: np.ndarray) -> np.ndarray:
        """Policies that carry the ball, hand pointing down, to ``LIFT`` above the shelf at each x and let go
        at the end of the movement (the placer's demonstrations)."""
        _, _, top = self.shelf
        xs = np.asarray(xs, dtype=float).reshape(-1)
        postures, ok = self.pointing_down(np.stack([xs, np.full(len(xs), top + self.radius + LIFT)], axis=1))
        if not ok.all():
            raise ValueError(f"the hand cannot point down over x = {xs[~ok].round(3).tolist()}")
        return self.hold_policy(postures, release=1.0)

    # -- benchmark ------------------------------------------------------------------------------------------

    def benchmark(self) -> dict[str, np.ndarray]:
        """Evaluation goals, fixed and seed-independent (computed once per parameters and MuJoCo version).

        Throw: the points of a ``throw_step`` grid over the throwing box within half a cell (per axis) of
        a throw of ``benchmark_movements`` random movements (seed 0). Place: ``shelf_points()``, every point
        of the shelf the placer can set the ball on (random movements reach few of them). Reach: the points
        of a ``reach_step`` grid within half a cell of the palm in a sweep of ``REACH_POSTURES``³ postures
        over the servos' ranges (forward kinematics: the servos end at their targets).
        """
        key = tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in self.params().items()))
        return {k: v.copy() for k, v in _benchmark(key, mujoco.__version__).items()}


def _top(model: Any, name: str) -> tuple[float, float, float]:
    """(x low, x high, top z) of a box geom."""
    pos, size = model.geom(name).pos, model.geom(name).size
    return float(pos[0] - size[0]), float(pos[0] + size[0]), float(pos[2] + size[2])


def _near_grid(space: OutcomeSpace, step: np.ndarray, reached: np.ndarray) -> np.ndarray:
    """Points of the grid low + k·step over the box within half a step (per axis) of a reached point."""
    grid = grid_goals(space, step)
    scale = np.asarray(step, dtype=float)
    near, _ = cKDTree(reached / scale).query(grid / scale, k=1, p=np.inf, distance_upper_bound=0.5 + 1e-9)
    return grid[np.isfinite(near)]


@lru_cache(maxsize=4)
def _benchmark(params: tuple, version: str) -> dict[str, np.ndarray]:
    env = MujocoArm(**{k: list(v) if isinstance(v, tuple) else v for k, v in params}, threads=None)
    throws = [out["throw"] for out in env.execute_batch(
        env.policy_space.sample(np.random.default_rng(0), env.benchmark_movements)) if "throw" in out]
    space = env.outcome_spaces["throw"]
    throw = _near_grid(space, np.array(env.throw_step), np.array(throws))
    axes = [np.linspace(lo, hi, REACH_POSTURES) for lo, hi in zip(env.ctrl_low, env.ctrl_high, strict=True)]
    postures = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    reach_space = env.outcome_spaces["reach"]
    reach = _near_grid(reach_space, np.full(2, env.reach_step), env.hand_positions(postures))
    return {"throw": throw, "place": env.shelf_points()[:, None], "reach": reach}
