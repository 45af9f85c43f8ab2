"""Any MJCF model as an sgim environment: one simulated episode per movement, outcomes named by the user.

A movement starts from a fixed initial state (a keyframe of the model, or its reference pose) and runs
open loop for ``duration + settle`` seconds. θ ∈ [-1, 1]^n holds, for every actuator (a position servo on
a joint: other actuators are refused, ``servos.position_servos`` converts them), the weights of ``basis``
normalised Gaussian basis functions over ``duration``; the servo's target at time t is

    target_j(t) = clip(q0_j + amplitude_j · Σ_k θ_jk ψ_k(t), ctrlrange_j),     ψ_k(t) = g_k(t) / Σ_l g_l(t),

with g_k Gaussians centred evenly over [0, duration] and q0 the joint's initial angle, so θ = 0 holds
the start posture and every target is a weighted mean of weights in [-1, 1]. The default amplitude is the
distance from q0 to the nearer end of the servo's range, so that no random target is clipped (for a joint
that starts at an end of its range, the distance to the other end: targets past the start are clipped).
After ``duration`` the targets hold their last value while the scene settles. Extra policy dimensions
declared by the user come after the weights: a ``Release`` is one dimension that switches an equality
constraint (a weld holding a ball in a hand, say) off at a time inside a window.

Every movement runs through ``mujoco.rollout`` on a persistent pool of ``threads`` threads, each with its
own ``MjData``; each rollout starts from the full initial physics state with a zero warm start, so a
policy's outcome is bitwise the same alone, in any batch and with any number of threads.
"""

from __future__ import annotations

import os
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from mujoco import rollout as _rollout

from ...checks import number
from ...spaces import Box
from ..outcomes import Outcome, given_goals, reached_cells
from .servos import actuator_kind, read_mjcf
from .trajectory import Trajectory

CHUNK = 128   # rollouts per call to mujoco.rollout: bounds the memory of recorded trajectories (~30 MB)
_WITH_POOLS: weakref.WeakSet = weakref.WeakSet()     # environments holding a rollout thread pool


def _close_pools() -> None:
    """Shut every thread pool down before a fork: a child inherits a pool whose threads do not exist in it
    (a process pool of sweep workers forks); each environment makes a new pool on its next movement."""
    for env in list(_WITH_POOLS):
        env.close()


os.register_at_fork(before=_close_pools)


class MujocoModelError(ValueError):
    """An MJCF model cannot be used: it does not load, or it lacks what a MujocoEnvironment needs."""


class OutcomeFunctionError(ValueError):
    """A user's outcome function fails or returns something that is not an outcome of its space."""


@dataclass(frozen=True)
class Release:
    """One extra policy dimension: the equality constraint ``equality`` is switched off at a time in
    [earliest, latest] seconds (θ_e = -1 → earliest, 1 → latest) and stays off."""

    equality: str
    earliest: float
    latest: float


def load_model(model: str | os.PathLike | Any) -> Any:
    """An ``MjModel`` from a path to an MJCF file, an XML string, an ``MjSpec`` or an ``MjModel``;
    ``MujocoModelError`` naming the file and MuJoCo's message when it does not load."""
    if isinstance(model, mujoco.MjModel):
        return model
    if isinstance(model, mujoco.MjSpec):
        try:
            return model.compile()
        except ValueError as exc:
            raise MujocoModelError(f"MjSpec does not compile: {' '.join(str(exc).split())}") from None
    return read_mjcf(model, mujoco.MjModel.from_xml_string, mujoco.MjModel.from_xml_path, MujocoModelError)


def _state_offsets(model: Any, spec: int) -> dict[int, int]:
    """Offset of every component of a state spec in its vector (components are stored in bit order)."""
    offsets, at = {}, 0
    for bit in range(32):
        flag = 1 << bit
        if spec & flag:
            offsets[flag] = at
            at += mujoco.mj_stateSize(model, flag)
    return offsets


class MujocoEnvironment:
    """An MJCF model driven by position servos, as an sgim environment (see the module docstring).

    Args:
        model: path to an MJCF file, an MJCF string, an ``MjSpec`` or an ``MjModel``; every actuator a
            position servo on a hinge or slide joint (``position_servos`` converts motors).
        outcomes: outcome name → ``Outcome(space, extract)``, ``extract(trajectory)`` returning the outcome
            or None when the movement did not produce it (``Trajectory`` reads sensors, joints, body and
            site positions and contacts).
        basis: Gaussian basis functions per actuator.
        duration: seconds over which the basis functions spread; the policy acts during it.
        settle: seconds simulated after ``duration`` with the last targets held (a thrown ball lands, a
            placed one comes to rest).
        amplitude: per actuator (or one value), the largest displacement of its target from q0 in the
            joint's units; default the distance from q0 to the nearer end of its range (control range and
            joint range), so every random target stays inside it (a joint starting at an end of its range:
            the distance to the other end). Give more to reach the far end of a range from a start near one
            end (targets past the range are clipped).
        extras: extra policy dimensions (``Release``), after the weights.
        keyframe: name of the keyframe to start from; default the model's first keyframe, else its
            reference pose.
        threads: threads of the rollout pool; default the cores this process may use.
        benchmark_movements, benchmark_cells, seed: the default benchmark of an ``Outcome`` without one: the
            centres of the cells of a ``benchmark_cells``-per-dimension grid that ``benchmark_movements``
            random policies (drawn from ``seed``) reached. It holds only what random babbling already
            reaches; give ``Outcome(benchmark=...)`` (goals, or a function of the environment such as
            ``teacher_goals``) to evaluate on what a teacher can show.
    """

    def __init__(self, model: str | os.PathLike | Any, outcomes: Mapping[str, Outcome], basis: int = 4,
                 duration: float = 1.0, settle: float = 1.5, amplitude: float | Sequence[float] | None = None,
                 extras: Sequence[Release] = (), keyframe: str | None = None, threads: int | None = None,
                 benchmark_movements: int = 300, benchmark_cells: int = 10, seed: int = 0):
        self.model = load_model(model)
        m = self.model
        for label, value, low in (("basis", basis, 1), ("benchmark_movements", benchmark_movements, 1),
                                  ("benchmark_cells", benchmark_cells, 1), ("seed", seed, 0)):
            number(value, label, low=low, integer=True)
        number(duration, "duration", low=0.0, low_open=True, accepted="a number of seconds > 0")
        number(settle, "settle", low=0.0, accepted="a number of seconds >= 0")
        if threads is not None:
            number(threads, "threads", low=1, integer=True)
        self._check_actuators()
        self.basis, self.duration, self.settle, self.seed = basis, float(duration), float(settle), seed
        self.benchmark_movements, self.benchmark_cells = benchmark_movements, benchmark_cells
        self.threads = threads or len(os.sched_getaffinity(0))
        self.steps = max(1, round((self.duration + self.settle) / m.opt.timestep))
        self.extras = tuple(self._check_release(r) for r in extras)
        self._initial_data(keyframe)
        self.q0 = self._data.actuator_length.copy()           # the joint's position, for gear 1
        self.ctrl_low, self.ctrl_high = self._ranges()
        if amplitude is None:
            near = np.minimum(self.q0 - self.ctrl_low, self.ctrl_high - self.q0)
            far = np.maximum(self.q0 - self.ctrl_low, self.ctrl_high - self.q0)
            amp = np.where(near > 0, near, far)      # a start at an end of its range: span the range from it
        else:
            amp = np.broadcast_to(np.asarray(amplitude, float), (m.nu,))
        if not (np.all(np.isfinite(amp)) and np.all(amp > 0)):
            raise ValueError(f"amplitude must be positive and finite per actuator ({m.nu}), got {amp.tolist()}; "
                             f"give amplitude= for actuators without a ctrlrange or joint range")
        self.amplitude = np.array(amp, dtype=float)
        dim = m.nu * basis + len(self.extras)
        self.policy_space = Box(-np.ones(dim), np.ones(dim))
        self._basis = self._basis_matrix()
        self._control_spec = mujoco.mjtState.mjSTATE_CTRL.value
        if self.extras:
            self._control_spec |= mujoco.mjtState.mjSTATE_EQ_ACTIVE.value
        self._control_offsets = _state_offsets(m, self._control_spec)
        self._state_spec = mujoco.mjtState.mjSTATE_FULLPHYSICS.value
        self._state_offsets = _state_offsets(m, self._state_spec)
        self._initial = np.empty(mujoco.mj_stateSize(m, self._state_spec))
        mujoco.mj_getState(m, self._data, self._initial, self._state_spec)
        self._pool: tuple[Any, list] | None = None
        if not outcomes:
            raise ValueError("outcomes is empty: name at least one Outcome(space, extract)")
        for key, outcome in outcomes.items():
            if not isinstance(outcome, Outcome):
                raise TypeError(f"outcome {key!r} must be a sgim.envs.mujoco.Outcome, got {type(outcome).__name__}")
        self.outcomes = dict(outcomes)
        self.outcome_spaces = {key: outcome.space for key, outcome in self.outcomes.items()}
        self._benchmark: dict[str, np.ndarray] | None = None
        self.execute(np.zeros(dim))            # a bad outcome function fails here, once, with its name

    # -- construction checks ------------------------------------------------------------------------------

    def _actuator_name(self, i: int) -> str:
        return mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_ACTUATOR, i) or f"#{i}"

    def _check_actuators(self) -> None:
        m = self.model
        if m.nu == 0:
            raise MujocoModelError("the MJCF model has no actuators: a MujocoEnvironment drives position servos")
        bad = [self._actuator_name(i) for i in range(m.nu)
               if m.actuator_trntype[i] != mujoco.mjtTrn.mjTRN_JOINT.value
               or m.jnt_type[m.actuator_trnid[i, 0]] not in (mujoco.mjtJoint.mjJNT_HINGE.value,
                                                      mujoco.mjtJoint.mjJNT_SLIDE.value)]
        if bad:
            raise MujocoModelError(f"actuators {bad} do not act on a hinge or slide joint: each actuator must be a "
                                   f"position servo on one joint (<position joint=...>)")
        kinds: dict[str, list[str]] = {}
        for i in range(m.nu):
            kind = actuator_kind(m, i)
            if kind != "position":
                kinds.setdefault(kind, []).append(self._actuator_name(i))
        if kinds:
            listed = "; ".join(f"{kind}: {', '.join(names)}" for kind, names in kinds.items())
            raise MujocoModelError(f"actuators that are not position servos ({listed}): θ holds joint targets, so "
                                   f"convert the model with sgim.envs.mujoco.position_servos(model, kp=...) "
                                   f"(docs/mujoco.md)")

    def _ranges(self) -> tuple[np.ndarray, np.ndarray]:
        """Per actuator, the targets it can hold: its control range within its joint's range (either alone
        when the other is unlimited; ±inf when both are)."""
        m = self.model
        joints = m.actuator_trnid[:, 0]
        gear = m.actuator_gear[:, 0]
        joint_low = np.where(m.jnt_limited[joints].astype(bool), np.minimum(gear * m.jnt_range[joints, 0],
                                                                             gear * m.jnt_range[joints, 1]), -np.inf)
        joint_high = np.where(m.jnt_limited[joints].astype(bool), np.maximum(gear * m.jnt_range[joints, 0],
                                                                              gear * m.jnt_range[joints, 1]), np.inf)
        limited = m.actuator_ctrllimited.astype(bool)
        low = np.maximum(np.where(limited, m.actuator_ctrlrange[:, 0], -np.inf), joint_low)
        high = np.minimum(np.where(limited, m.actuator_ctrlrange[:, 1], np.inf), joint_high)
        return low, high

    def _check_release(self, release: Any) -> Release:
        if not isinstance(release, Release):
            raise TypeError(f"extras must be sgim.envs.mujoco.Release entries, got {type(release).__name__}")
        if mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_EQUALITY, release.equality) < 0:
            raise MujocoModelError(f"Release({release.equality!r}): the model has no equality constraint of that "
                                   f"name")
        if not 0 <= release.earliest < release.latest <= self.duration + self.settle:
            raise ValueError(f"Release({release.equality!r}): need 0 <= earliest < latest <= duration + settle, got "
                             f"[{release.earliest}, {release.latest}]")
        return release

    def _initial_data(self, keyframe: str | None) -> None:
        m = self.model
        self._data = mujoco.MjData(m)
        if keyframe is not None:
            key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, keyframe)
            if key < 0:
                raise MujocoModelError(f"the MJCF model has no keyframe {keyframe!r}")
            mujoco.mj_resetDataKeyframe(m, self._data, key)
        elif m.nkey:
            mujoco.mj_resetDataKeyframe(m, self._data, 0)
        mujoco.mj_forward(m, self._data)

    def _basis_matrix(self) -> np.ndarray:
        """ψ_k(t) at every step's time (steps, basis)."""
        return self.basis_at(np.arange(self.steps) * self.model.opt.timestep)

    def basis_at(self, times: np.ndarray) -> np.ndarray:
        """ψ_k(t) at ``times`` (seconds), (len(times), basis); times past ``duration`` read ψ(duration)."""
        t = np.minimum(np.asarray(times, dtype=float).reshape(-1), self.duration)
        if self.basis == 1:
            return np.ones((len(t), 1))
        centres = np.linspace(0.0, self.duration, self.basis)
        width = self.duration / (self.basis - 1) / 2
        g = np.exp(-0.5 * ((t[:, None] - centres[None, :]) / width) ** 2)
        return g / g.sum(axis=1, keepdims=True)

    # -- policies → controls ------------------------------------------------------------------------------

    def targets(self, thetas: np.ndarray) -> np.ndarray:
        """Servo targets of (n, dim) policies at every step, (n, steps, nu)."""
        weights = thetas[:, :self.model.nu * self.basis].reshape(len(thetas), self.model.nu, self.basis)
        raw = self.q0 + self.amplitude * np.einsum("sk,njk->nsj", self._basis, weights)
        return np.clip(raw, self.ctrl_low, self.ctrl_high)

    def release_times(self, thetas: np.ndarray) -> np.ndarray:
        """(n, len(extras)) times at which each ``Release`` switches its equality off."""
        values = thetas[:, self.model.nu * self.basis:]
        lo = np.array([r.earliest for r in self.extras])
        hi = np.array([r.latest for r in self.extras])
        return lo + (values + 1.0) / 2.0 * (hi - lo)

    def _controls(self, thetas: np.ndarray) -> np.ndarray:
        m = self.model
        size = mujoco.mj_stateSize(m, self._control_spec)
        controls = np.empty((len(thetas), self.steps, size))
        at = self._control_offsets[mujoco.mjtState.mjSTATE_CTRL.value]
        controls[:, :, at:at + m.nu] = self.targets(thetas)
        if self.extras:
            at = self._control_offsets[mujoco.mjtState.mjSTATE_EQ_ACTIVE.value]
            controls[:, :, at:at + m.neq] = self._data.eq_active.astype(float)
            times = np.arange(self.steps) * m.opt.timestep
            for i, release in enumerate(self.extras):
                eq = at + mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, release.equality)
                controls[:, :, eq] = times[None, :] < self.release_times(thetas)[:, i:i + 1]
        return controls

    # -- simulation ---------------------------------------------------------------------------------------

    def _rollouts(self) -> tuple[Any, list]:
        """The thread pool (none for one thread) and one MjData per thread, made on first use."""
        if self._pool is None:
            runner = _rollout.Rollout(nthread=self.threads if self.threads > 1 else 0)
            self._pool = (runner, [mujoco.MjData(self.model) for _ in range(self.threads)])
            _WITH_POOLS.add(self)
        return self._pool

    def close(self) -> None:
        """Stop the rollout threads (the next movement starts new ones)."""
        if self._pool is not None:
            self._pool[0].close()
            self._pool = None

    def simulate(self, thetas: np.ndarray) -> list[Trajectory]:
        """The recorded trajectories of (n, dim) policies inside the policy box."""
        thetas = self.policy_space.check(thetas).reshape(-1, self.policy_space.dim)
        runner, datas = self._rollouts()
        m, out = self.model, []
        ctrl_at = self._control_offsets[mujoco.mjtState.mjSTATE_CTRL.value]
        eq_at = self._control_offsets.get(mujoco.mjtState.mjSTATE_EQ_ACTIVE.value)
        for start in range(0, len(thetas), CHUNK):
            chunk = thetas[start:start + CHUNK]
            controls = self._controls(chunk)
            initial = np.repeat(self._initial[None], len(chunk), axis=0)
            state, sensordata = runner.rollout(m, datas if len(datas) > 1 else datas[0], initial, controls,
                                               control_spec=self._control_spec,
                                               initial_warmstart=np.zeros((len(chunk), m.nv)))
            releases = self.release_times(chunk) if self.extras else np.zeros((len(chunk), 0))
            out.extend(Trajectory(m, state[i], self._state_offsets, sensordata[i],
                                  controls[i, :, ctrl_at:ctrl_at + m.nu],
                                  controls[i, :, eq_at:eq_at + m.neq] if eq_at is not None else None,
                                  {r.equality: float(t) for r, t in zip(self.extras, releases[i], strict=True)})
                       for i in range(len(chunk)))
        return out

    def outcomes_of(self, trajectory: Trajectory) -> dict[str, np.ndarray]:
        """The outcomes a recorded movement produced (what ``execute`` returns for its θ)."""
        out = {}
        for key, outcome in self.outcomes.items():
            try:
                value = outcome.extract(trajectory)
            except Exception as exc:
                raise OutcomeFunctionError(f"outcome {key!r}: its function raised {type(exc).__name__}: {exc}") \
                    from exc
            if value is None:
                continue
            try:
                arr = np.asarray(value, dtype=float).reshape(-1)
            except (TypeError, ValueError):
                arr = None
            if arr is None or arr.shape != (outcome.space.dim,):
                raise OutcomeFunctionError(f"outcome {key!r}: its function returned {value!r}; expected None or "
                                           f"{outcome.space.dim} numbers")
            out[key] = arr
        return out

    def execute(self, theta: np.ndarray) -> dict[str, np.ndarray]:
        """One movement θ (inside the policy box) → the outcomes it produced."""
        theta = np.asarray(theta, dtype=float)
        if theta.shape != (self.policy_space.dim,):
            raise ValueError(f"execute takes one policy of shape ({self.policy_space.dim},), got {theta.shape}")
        return self.outcomes_of(self.simulate(theta[None])[0])

    def execute_batch(self, thetas: np.ndarray) -> list[dict[str, np.ndarray]]:
        """``execute`` for each row of an (n, dim) array, on the rollout pool's threads (``CHUNK`` movements at a
        time, so a long batch holds one chunk's recordings)."""
        thetas = self.policy_space.check(thetas).reshape(-1, self.policy_space.dim)
        return [self.outcomes_of(t) for start in range(0, len(thetas), CHUNK)
                for t in self.simulate(thetas[start:start + CHUNK])]

    def versions(self) -> dict[str, str]:
        """Versions of the software the outcomes depend on (integrator results differ between MuJoCo versions)."""
        return {"mujoco": mujoco.__version__}

    def benchmark(self) -> dict[str, np.ndarray]:
        """Evaluation goals per type (computed once): each ``Outcome.benchmark`` (goals, or a function of this
        environment returning them), else the cells a random sample reached (see the class docstring)."""
        if self._benchmark is None:
            needed = [key for key, outcome in self.outcomes.items() if outcome.benchmark is None]
            sample = []
            if needed:
                rng = np.random.default_rng(self.seed)
                sample = self.execute_batch(self.policy_space.sample(rng, self.benchmark_movements))
            self._benchmark = {
                key: (given_goals(outcome, self, key) if outcome.benchmark is not None else
                      reached_cells(outcome.space, [out[key] for out in sample if key in out],
                                    self.benchmark_cells, key))
                for key, outcome in self.outcomes.items()}
        return {key: goals.copy() for key, goals in self._benchmark.items()}

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["_pool"] = None                  # threads and MjData are rebuilt where the object lands
        return state

    def __repr__(self) -> str:
        return (f"MujocoEnvironment(nu={self.model.nu}, basis={self.basis}, extras={len(self.extras)}, "
                f"outcomes={list(self.outcomes)}, steps={self.steps})")
