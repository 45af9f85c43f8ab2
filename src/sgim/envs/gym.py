"""Gymnasium and sgim, both ways (``pip install 'sgim[gym]'``; only this module imports gymnasium).

**sgim → Gymnasium.** ``OneStepEnv`` shows an sgim environment as a one-step Gymnasium environment: the
action is a policy θ (a Box equal to the policy space), ``step`` executes that one movement and ends the
episode (``terminated=True``, reward 0: the learner, not the environment, chooses goals), and the
observation is a Dict with one entry per outcome type::

    {"throw": {"produced": 1, "value": array([x, h])},
     "place": {"produced": 0, "value": array([0.])}}

``produced`` (``Discrete(2)``) says whether the movement produced that type; when it is 0, ``value`` holds
the point of the outcome's observation box nearest 0 and means nothing (Gymnasium boxes cannot hold NaN).
The reset observation has every ``produced`` at 0; ``info["outcomes"]`` is the dict ``execute`` returned.
BallArm, PlanarArm, ArmToolsToys and MujocoArm (with the mujoco extra) are registered as ``"sgim/BallArm-v0"``,
``"sgim/PlanarArm-v0"``, ``"sgim/ArmToolsToys-v0"`` and ``"sgim/MujocoArm-v0"`` (keyword arguments
of ``gymnasium.make`` go to the environment's constructor). Gymnasium ≥ 1.0 has no plugin entry points, so
the ids exist once this module is imported, or name it in the id::

    import gymnasium, sgim.envs.gym
    env = gymnasium.make("sgim/PlanarArm-v0", n_joints=4)
    env = gymnasium.make("sgim.envs.gym:sgim/BallArm-v0")        # imports this module first

**Gymnasium → sgim.** ``OpenLoopEnvironment`` turns any Gymnasium environment with a bounded Box action space
into an sgim environment. A movement is one episode of ``horizon`` steps from a reset with a fixed seed
(so ``execute`` is deterministic) under an open-loop, piecewise-constant action: θ ∈ [-1, 1]^(K·action_dim)
holds K segments of equal length, segment k's action being θ[k·action_dim : (k+1)·action_dim] scaled from
[-1, 1] to the action box. The outcomes are named by the user, each an ``Outcome``: an ``OutcomeSpace`` and a
function of the episode's ``Trajectory`` (its final observation, or anything over the whole episode)
returning the outcome, or None when the episode did not produce it. ``mountain_car()`` is a worked example.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces

from ..checks import number
from ..environment import CheckedEnvironment, Outcomes
from ..spaces import Box, OutcomeSpace
from .outcomes import Outcome, given_goals, reached_cells

#: Gymnasium id → the sgim environment class it wraps (import path)
REGISTERED = {"sgim/BallArm-v0": "sgim.envs:BallArm", "sgim/PlanarArm-v0": "sgim.envs:PlanarArm",
              "sgim/ArmToolsToys-v0": "sgim.envs:ArmToolsToys",
              "sgim/MujocoArm-v0": "sgim.envs:MujocoArm"}


# -- sgim → Gymnasium ------------------------------------------------------------------------------------

class OneStepEnv(gymnasium.Env):
    """An sgim environment as a one-step Gymnasium environment (action θ, Dict observation of outcomes).

    Args:
        env: any object following ``sgim.Environment``. When it has ``outcome_range()`` (bounds every
            outcome satisfies, as BallArm and PlanarArm do), those bound the observation boxes; otherwise
            they are unbounded.
        render_mode: must be None: sgim environments do not render.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(self, env: Any, render_mode: str | None = None):
        if render_mode is not None:
            raise ValueError(f"render_mode={render_mode!r}: sgim environments do not render (use None)")
        self.render_mode = None
        self.env = CheckedEnvironment(env)
        box = self.env.policy_space
        self.action_space = spaces.Box(box.low.copy(), box.high.copy(), dtype=np.float64)
        ranges = env.outcome_range() if hasattr(env, "outcome_range") else {}
        self._fill: dict[str, np.ndarray] = {}
        entries = {}
        for name, space in self.env.outcome_spaces.items():
            low, high = (np.asarray(b, dtype=float) for b in ranges.get(name, (np.full(space.dim, -np.inf),
                                                                                np.full(space.dim, np.inf))))
            self._fill[name] = np.clip(np.zeros(space.dim), low, high)
            entries[name] = spaces.Dict({"produced": spaces.Discrete(2),
                                         "value": spaces.Box(low, high, (space.dim,), dtype=np.float64)})
        self.observation_space = spaces.Dict(entries)

    def _observe(self, outcomes: Outcomes) -> dict[str, dict[str, Any]]:
        return {name: {"produced": np.int64(name in outcomes),
                       "value": np.array(outcomes[name] if name in outcomes else self._fill[name], dtype=np.float64)}
                for name in self.env.outcome_spaces}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode: nothing produced yet. The environment is deterministic; ``seed`` only seeds
        ``np_random`` as Gymnasium requires."""
        super().reset(seed=seed)
        return self._observe({}), {}

    def step(self, action: np.ndarray):
        """Execute the movement θ = ``action`` (inside the action box: ``ValueError`` otherwise)."""
        theta = self.env.policy_space.check(action, "action")
        if theta.ndim != 1:
            raise ValueError(f"action must be one policy of shape {self.action_space.shape}, got {theta.shape}")
        outcomes = self.env.execute(theta)
        return self._observe(outcomes), 0.0, True, False, {"outcomes": outcomes}


def make_one_step(environment: str, render_mode: str | None = None, **params: Any) -> OneStepEnv:
    """``OneStepEnv(Class(**params))`` for the import path ``environment`` ("package.module:Class")."""
    module, _, name = environment.partition(":")
    return OneStepEnv(getattr(importlib.import_module(module), name)(**params), render_mode=render_mode)


def register() -> None:
    """Register ``REGISTERED``'s ids with Gymnasium (done when this module is imported; idempotent)."""
    for env_id, path in REGISTERED.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point="sgim.envs.gym:make_one_step", kwargs={"environment": path})


# -- Gymnasium → sgim ------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Trajectory:
    """One episode of an ``OpenLoopEnvironment``.

    ``observations`` holds the reset observation and one per step (an array of shape ``(steps + 1, *shape)``
    for a Box observation space, else a list); ``actions`` the (steps, action_dim) actions applied;
    ``rewards`` the (steps,) rewards. The episode stops early when Gymnasium says ``terminated`` or
    ``truncated``, so ``steps`` may be below the horizon.
    """

    observations: Any
    actions: np.ndarray
    rewards: np.ndarray
    terminated: bool
    truncated: bool

    @property
    def final(self) -> Any:
        """The last observation."""
        return self.observations[-1]

    @property
    def steps(self) -> int:
        """Number of steps taken."""
        return len(self.actions)


class OpenLoopEnvironment:
    """A Gymnasium environment with a Box action space, as an sgim environment (one episode per movement).

    Args:
        env: a Gymnasium id (made with ``gymnasium.make(env, **make_kwargs)``) or an environment instance.
        outcomes: outcome name → ``Outcome``.
        segments: K, the number of constant-action segments; θ has K·action_dim parameters.
        horizon: steps per episode (default: the id's ``max_episode_steps``); must be ≥ K.
        seed: the seed of every reset (and of the benchmark's random sample).
        make_kwargs: keyword arguments of ``gymnasium.make``.
        benchmark_movements: size of the random sample behind default benchmarks.
        benchmark_cells: grid cells per dimension of default benchmarks.
    """

    def __init__(self, env: str | gymnasium.Env, outcomes: Mapping[str, Outcome], segments: int = 4,
                 horizon: int | None = None, seed: int = 0, make_kwargs: Mapping[str, Any] | None = None,
                 benchmark_movements: int = 500, benchmark_cells: int = 10):
        if not isinstance(env, str) and make_kwargs:
            raise ValueError("make_kwargs are for gymnasium.make: give them with an id, not an environment instance")
        self.env = gymnasium.make(env, **dict(make_kwargs or {})) if isinstance(env, str) else env
        name = self.env.spec.id if self.env.spec is not None else type(self.env.unwrapped).__name__
        action = self.env.action_space
        if not isinstance(action, spaces.Box) or len(action.shape) != 1:
            raise TypeError(f"{name}: OpenLoopEnvironment needs a 1-D Box action space, got {action}")
        if not (np.all(np.isfinite(action.low)) and np.all(np.isfinite(action.high))):
            raise ValueError(f"{name}: the action box must be bounded to scale θ onto it, got {action}")
        for label, value, low in (("segments", segments, 1), ("seed", seed, 0), ("benchmark_movements",
                                  benchmark_movements, 1), ("benchmark_cells", benchmark_cells, 1)):
            number(value, label, low=low, integer=True)
        if horizon is None:
            horizon = self.env.spec.max_episode_steps if self.env.spec is not None else None
            if horizon is None:
                raise ValueError(f"{name} has no max_episode_steps: give horizon=...")
        number(horizon, "horizon", low=segments, integer=True, accepted=f"an integer >= segments ({segments})")
        if not outcomes:
            raise ValueError("outcomes is empty: name at least one Outcome(space, extract)")
        for key, outcome in outcomes.items():
            if not isinstance(outcome, Outcome):
                raise TypeError(f"outcome {key!r} must be a sgim.envs.gym.Outcome, got {type(outcome).__name__}")
        self.outcomes = dict(outcomes)
        self.segments, self.horizon, self.seed = segments, horizon, seed
        self.benchmark_movements, self.benchmark_cells = benchmark_movements, benchmark_cells
        self.action_dim = action.shape[0]
        self._action_low, self._action_width = action.low.astype(float), (action.high - action.low).astype(float)
        self._dtype = action.dtype
        # step t applies segment t·K // H: K segments of (nearly) equal length
        self._segment_of_step = np.arange(horizon) * segments // horizon
        self._box_observations = isinstance(self.env.observation_space, spaces.Box)
        self.policy_space = Box(-np.ones(segments * self.action_dim), np.ones(segments * self.action_dim))
        self.outcome_spaces = {key: outcome.space for key, outcome in self.outcomes.items()}
        self._benchmark: dict[str, np.ndarray] | None = None

    def actions(self, theta: np.ndarray) -> np.ndarray:
        """The (K, action_dim) segment actions of θ, scaled from [-1, 1] to the action box."""
        theta = self.policy_space.check(theta)
        if theta.ndim != 1:
            raise ValueError(f"one policy of shape ({self.policy_space.dim},) at a time, got {theta.shape}")
        return self._action_low + (theta.reshape(self.segments, self.action_dim) + 1.0) / 2.0 * self._action_width

    def rollout(self, theta: np.ndarray) -> Trajectory:
        """Run the episode of θ from the seeded reset."""
        per_segment = self.actions(theta).astype(self._dtype)
        observation, _ = self.env.reset(seed=self.seed)
        observations, actions, rewards = [observation], [], []
        terminated = truncated = False
        for segment in self._segment_of_step:
            observation, reward, terminated, truncated, _ = self.env.step(per_segment[segment].copy())
            observations.append(observation)
            actions.append(per_segment[segment])
            rewards.append(float(reward))
            if terminated or truncated:
                break
        return Trajectory(np.array(observations) if self._box_observations else observations,
                          np.array(actions, dtype=float).reshape(-1, self.action_dim), np.array(rewards),
                          bool(terminated), bool(truncated))

    def execute(self, theta: np.ndarray) -> dict[str, np.ndarray]:
        """One movement: the outcomes its episode produced (an extractor returning None: not produced)."""
        trajectory = self.rollout(theta)
        out = {}
        for key, outcome in self.outcomes.items():
            value = outcome.extract(trajectory)
            if value is not None:
                out[key] = np.asarray(value, dtype=float).reshape(-1)
        return out

    def benchmark(self) -> dict[str, np.ndarray]:
        """Evaluation goals per type: each ``Outcome.benchmark``, else the reached cells of a grid (cached).

        The default executes ``benchmark_movements`` uniform random policies (drawn from ``seed``) once, and
        keeps the centres of the cells (``benchmark_cells`` per dimension over the type's box) that at least
        one of their outcomes falls in: goals some movement is known to reach, up to half a cell.
        """
        if self._benchmark is None:
            needed = [key for key, outcome in self.outcomes.items() if outcome.benchmark is None]
            sample: list[dict[str, np.ndarray]] = []
            if needed:
                checked = CheckedEnvironment(self)
                thetas = self.policy_space.sample(np.random.default_rng(self.seed), self.benchmark_movements)
                sample = [checked.execute(theta) for theta in thetas]
            goals = {}
            for key, outcome in self.outcomes.items():
                if outcome.benchmark is not None:
                    goals[key] = given_goals(outcome, self, key)
                else:
                    goals[key] = reached_cells(outcome.space, [out[key] for out in sample if key in out],
                                               self.benchmark_cells, key)
            self._benchmark = goals
        return {key: goals.copy() for key, goals in self._benchmark.items()}

    def close(self) -> None:
        """Close the Gymnasium environment."""
        self.env.close()

    def __repr__(self) -> str:
        name = self.env.spec.id if self.env.spec is not None else type(self.env.unwrapped).__name__
        return (f"OpenLoopEnvironment({name!r}, outcomes={list(self.outcomes)}, segments={self.segments}, "
                f"horizon={self.horizon})")


def mountain_car(segments: int = 4, horizon: int = 200, seed: int = 0,
                 benchmark_movements: int = 500) -> OpenLoopEnvironment:
    """``MountainCarContinuous-v0`` as an sgim environment: K throttle segments, three outcome types.

    final (x,) — the car's final position (final observation), in [-1.2, 0.6];
    swing (x_min, x_max) — the lowest and highest positions of the episode (whole trajectory);
    arrival (t,) — the fraction of the horizon at which the car reached the flag, produced only when it did.
    """
    return OpenLoopEnvironment(
        "MountainCarContinuous-v0", segments=segments, horizon=horizon, seed=seed,
        benchmark_movements=benchmark_movements, outcomes={
            "final": Outcome(OutcomeSpace([-1.2], [0.6]), lambda t: t.final[:1]),
            "swing": Outcome(OutcomeSpace([-1.2, -1.2], [0.6, 0.6]),
                             lambda t: [t.observations[:, 0].min(), t.observations[:, 0].max()]),
            "arrival": Outcome(OutcomeSpace([0.0], [1.0]),
                               lambda t: [t.steps / horizon] if t.terminated else None),
        })


register()
