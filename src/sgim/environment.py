"""The environment contract, and the checks sgim applies at its boundary.

An environment is any object with these attributes and methods: no base class to inherit.

Required:
    policy_space: ``sgim.Box`` — the policy parameters θ the learner may execute.
    outcome_spaces: ``dict[str, sgim.OutcomeSpace]`` — the outcome types T_i, by name.
    execute(theta) -> dict[str, np.ndarray] — run one movement θ (shape ``(policy_space.dim,)``) and
        return the outcomes it produced, one array of shape ``(space.dim,)`` per type. A type the
        movement did not produce is simply absent from the dict.

Optional:
    execute_batch(thetas) -> list[dict] — the same for an ``(n, dim)`` array; sgim loops over
        ``execute`` when it is missing. Provide it when your simulator vectorises.
    benchmark() -> dict[str, np.ndarray] — evaluation goals per type (``(n_i, dim_i)`` arrays), used by
        ``sgim.evaluate``.

An environment that **executes sequences** of movements (SGIM-PB's tasks that build on each other; absent,
the environment executes single movements and nothing below applies) also has:
    max_length: int — the longest sequence it executes (> 1; 1 is the same as absent).
    execute_sequence(thetas) -> dict — run the primitives ``thetas`` (shape ``(L, policy_space.dim)``,
        1 ≤ L ≤ max_length) one after another, each starting where the previous ended, from the state every
        sequence starts from; return the outcomes of the whole sequence. ``execute(theta)`` is the sequence of
        one primitive.
    execute_sequences(sequences) -> list[dict] — optional: a list of such sequences (lengths may differ);
        sgim loops over ``execute_sequence`` when it is missing.

A worked example, a 2-joint planar arm whose hand position is the only outcome::

    import numpy as np, sgim

    class TwoLinkArm:
        policy_space = sgim.Box([-np.pi, -np.pi], [np.pi, np.pi])            # two joint angles
        outcome_spaces = {"hand": sgim.OutcomeSpace([-2, -2], [2, 2])}       # hand (x, y)

        def execute(self, theta):
            a, b = theta
            hand = [np.cos(a) + np.cos(a + b), np.sin(a) + np.sin(a + b)]
            return {"hand": np.array(hand)}

    learner = sgim.SGIMACTS(TwoLinkArm(), teachers=[], config=sgim.Config(strategies=["autonomous"]))
    learner.run(500)

What sgim checks (so that a mistake in a user's environment gets a clear message and loses nothing):
at construction, the attributes' types; at every movement, that each returned name is a known type with
the space's shape and numbers in it (``ContractError`` naming the environment, the outcome and what was
expected). Outcomes holding NaN or inf, or lying more than ``FAR`` box widths outside their outcome space
(a glitch, not a movement: every goal is at distance 1 from them), are not stored; they are counted, and
warned about once. An exception raised by ``execute`` is re-raised as ``ExecutionError`` carrying the θ
that caused it (so is ``sys.exit()`` called inside it). Every θ is checked before it is sent: one that is
non-finite or outside the policy box is never executed (``UnsafePolicyError``; the learner cannot produce one,
so that would be a bug in sgim).

Inside ``time_limit(seconds)`` (a sweep's ``[environment] movement_timeout``), a movement that has not
returned after ``seconds`` (a batch: ``seconds`` per movement) is interrupted: ``MovementTimeout`` is raised
inside ``execute`` by ``SIGALRM``, and re-raised as ``ExecutionError`` naming the environment and θ. Python
runs the handler between bytecodes and interrupts blocking system calls (``time.sleep``, socket and serial
reads), but not a C extension that loops without returning to Python; the limit applies only in a process's
main thread (as local runs are), since only it receives signals.
"""

from __future__ import annotations

import contextlib
import math
import operator
import signal
import threading
import warnings
from collections.abc import Callable, Mapping
from typing import Any, Protocol, runtime_checkable

import numpy as np

from .spaces import Box, OutcomeSpace

Outcomes = dict[str, np.ndarray]
FAR = 1e6  # an outcome further than this many box widths outside its outcome space is dropped as a glitch
_TIME_LIMIT: list[float | None] = [None]   # seconds per movement inside ``time_limit`` (None: no limit)


class MovementTimeout(Exception):
    """A movement did not return within the time limit (raised inside the environment's ``execute``)."""


@contextlib.contextmanager
def time_limit(seconds: float | None):
    """Within this block, every movement sent through a ``CheckedEnvironment`` must return within ``seconds``."""
    previous, _TIME_LIMIT[0] = _TIME_LIMIT[0], seconds
    try:
        yield
    finally:
        _TIME_LIMIT[0] = previous


@contextlib.contextmanager
def _deadline(movements: int):
    """Interrupt the enclosed call with ``MovementTimeout`` once ``movements`` × the time limit has passed."""
    seconds = _TIME_LIMIT[0]
    if not seconds or threading.current_thread() is not threading.main_thread() or not hasattr(signal, "setitimer"):
        yield
        return
    limit = seconds * movements

    def expire(signum: int, frame: Any) -> None:
        raise MovementTimeout(f"no outcome after {limit:g} s (environment.movement_timeout = {seconds:g} s per "
                              f"movement)")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, limit)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


@runtime_checkable
class Environment(Protocol):
    """What the learner acts on: a policy box, named outcome spaces and ``execute``."""

    policy_space: Box
    outcome_spaces: Mapping[str, OutcomeSpace]

    def execute(self, theta: np.ndarray) -> Outcomes:
        """Run one movement; return the outcomes it produced (absent types were not produced)."""
        ...


class NonFiniteOutcomeWarning(RuntimeWarning):
    """An environment returned an outcome holding NaN or inf (warned once per environment; never stored)."""


class ContractError(TypeError, ValueError):
    """An environment does not follow the contract (attributes, or what ``execute`` returned); the message
    names the environment, the value and what is expected. A ``TypeError`` and a ``ValueError``."""


class UnsafePolicyError(RuntimeError):
    """A θ that is non-finite or outside the policy box was about to be executed, and was not sent.

    The learner clips and checks every policy it produces, so this is a bug in sgim (please report it).
    """


def theta_text(theta: np.ndarray) -> str:
    """θ (or a batch of θ) on one line, each value to 6 significant digits, for messages."""
    arr = np.asarray(theta, dtype=float)
    items = [theta_text(row) for row in arr] if arr.ndim > 1 else [f"{v:.6g}" for v in arr.reshape(-1).tolist()]
    return "[" + ", ".join(items) + "]"


class ExecutionError(RuntimeError):
    """A user's ``execute`` raised; the message carries the environment and the θ that caused it.

    It crosses process boundaries (a process pool pickles it back to the parent) with its message and θ.
    """

    def __init__(self, env_name: str, theta: np.ndarray, cause: BaseException | str):
        self.env_name = env_name
        self.theta = np.array(theta, dtype=float)
        self.cause = cause if isinstance(cause, str) else f"{type(cause).__name__}: {cause}"
        what, _, detail = self.cause.partition(": ")
        super().__init__(f"environment {env_name} raised {what} while executing theta={theta_text(self.theta)}"
                         + (f": {detail}" if detail else ""))

    def __reduce__(self):
        return type(self), (self.env_name, self.theta, self.cause)


def environment_name(env: Any) -> str:
    """A short name for messages."""
    return type(env).__name__


def execute_batch(env: Any, thetas: np.ndarray) -> list[Outcomes]:
    """``env.execute_batch(thetas)`` when the environment has it, else a loop over ``execute``."""
    batch = getattr(env, "execute_batch", None)
    if batch is not None:
        return list(batch(thetas))
    return [env.execute(theta) for theta in thetas]


def sequence_length(env: Any) -> int:
    """The longest sequence of primitives ``env`` executes: its ``max_length``, 1 when it has none."""
    return getattr(env, "max_length", 1)


def execute_sequences(env: Any, sequences: list[np.ndarray]) -> list[Outcomes]:
    """``env.execute_sequences(sequences)`` when the environment has it, else a loop over ``execute_sequence``."""
    batch = getattr(env, "execute_sequences", None)
    if batch is not None:
        return list(batch(sequences))
    return [env.execute_sequence(thetas) for thetas in sequences]


def validate_environment(env: Any) -> None:
    """Raise ``ContractError`` (a ``TypeError``) naming what is wrong when ``env`` does not follow the contract."""
    name = environment_name(env)
    for attr in ("policy_space", "outcome_spaces", "execute"):
        if not hasattr(env, attr):
            raise ContractError(f"environment {name} has no {attr!r}: an environment needs policy_space, "
                                f"outcome_spaces and execute (see sgim.Environment)")
    if not isinstance(env.policy_space, Box):
        raise ContractError(f"environment {name}: policy_space must be a sgim.Box, "
                            f"got {type(env.policy_space).__name__}")
    spaces = env.outcome_spaces
    if not isinstance(spaces, Mapping) or not spaces:
        raise ContractError(f"environment {name}: outcome_spaces must be a non-empty dict of name -> "
                            f"sgim.OutcomeSpace, got {spaces!r}")
    for key, space in spaces.items():
        if not isinstance(key, str) or not key:
            raise ContractError(f"environment {name}: outcome space names must be non-empty strings, got {key!r}")
        if not isinstance(space, OutcomeSpace):
            raise ContractError(f"environment {name}: outcome space {key!r} must be a sgim.OutcomeSpace, "
                                f"got {type(space).__name__}")
    if not callable(env.execute):
        raise ContractError(f"environment {name}: execute must be callable")
    length = sequence_length(env)
    if isinstance(length, bool) or not isinstance(length, int | np.integer) or length < 1:
        raise ContractError(f"environment {name}: max_length must be an integer >= 1 (the longest sequence of "
                            f"primitives it executes), got {length!r}")
    if length > 1 and not callable(getattr(env, "execute_sequence", None)):
        raise ContractError(f"environment {name} declares max_length = {length} but has no execute_sequence(thetas): "
                            f"an environment that executes sequences runs (L, {env.policy_space.dim}) arrays of "
                            f"primitives (see sgim.Environment)")


class CheckedEnvironment:
    """Wraps a user's environment: every θ is checked before it is sent, every outcome when it comes back.

    ``execute``/``execute_batch`` return cleaned outcome dicts (float arrays of the right shape, finite,
    within ``FAR`` box widths of their space); ``dropped`` counts the outcomes dropped because they were
    not. ``on_execute``, when set, is called with the number of movements about to be sent, before every
    call to the environment (progress reports use it). An environment that executes sequences
    (``max_length`` > 1) is sent them through ``execute_sequences``, checked alike; a movement is a primitive.
    """

    def __init__(self, env: Any):
        validate_environment(env)
        self.env = env
        self.name = environment_name(env)
        self.policy_space: Box = env.policy_space
        self.outcome_spaces: dict[str, OutcomeSpace] = dict(env.outcome_spaces)
        self._dims = {key: space.dim for key, space in self.outcome_spaces.items()}
        self._bounds = {key: list(zip((space.low - FAR * space.width).tolist(),
                                      (space.high + FAR * space.width).tolist(), strict=True))
                        for key, space in self.outcome_spaces.items()}
        # one interval inside every dimension's bounds: most outcomes are checked against it by min and max
        self._inner = {key: (max(low for low, _ in bounds), min(high for _, high in bounds))
                       for key, bounds in self._bounds.items()}
        self._low, self._high = self.policy_space.low.tolist(), self.policy_space.high.tolist()
        self.max_length = int(sequence_length(env))
        self.dropped = 0
        self.dropped_each: list[int] = []           # per movement of the last execute_batch: outcomes dropped
        self.on_execute: Callable[[int], Any] | None = None
        self._warned = False

    def _guard(self, theta: np.ndarray) -> None:
        """Refuse to send a θ (or a batch) that is non-finite or outside the policy box (NaN fails every
        comparison). One θ is compared on Python floats: numpy costs more than the test for 14 numbers."""
        if theta.ndim == 1:
            values = theta.tolist()
            safe = all(map(operator.le, self._low, values)) and all(map(operator.le, values, self._high))
        else:
            safe = bool(((theta >= self.policy_space.low) & (theta <= self.policy_space.high)).all())
        if not safe:
            raise UnsafePolicyError(f"internal error: sgim produced theta={theta_text(theta)} for environment "
                                    f"{self.name}, non-finite or outside its policy box {self.policy_space}; it "
                                    f"was not executed. This is a bug in sgim: please report it")

    def _array(self, key: str, value: Any, theta: np.ndarray) -> np.ndarray:
        """One returned outcome as a float array of its space's shape; ``ContractError`` otherwise."""
        if type(value) is np.ndarray and value.dtype == np.float64:
            arr = value
        else:
            try:                                    # a ragged list cannot be an array
                raw = np.asarray(value) if not isinstance(value, str | bytes) else None
            except (ValueError, TypeError):
                raw = None
            if raw is None or raw.dtype.kind not in "biuf":
                raise ContractError(f"environment {self.name} returned outcome {key!r} of type "
                                    f"{type(value).__name__} ({value!r:.60}) for theta={theta_text(theta)}; "
                                    f"expected an array of {self._dims[key]} numbers")
            arr = raw.astype(float)
        dim = self._dims[key]
        if arr.shape != (dim,):
            if dim == 1 and arr.shape == ():
                return arr.reshape(1)
            raise ContractError(f"environment {self.name} returned outcome {key!r} with shape "
                                f"{arr.shape}; expected ({dim},)")
        return arr

    def _clean(self, out: Any, theta: np.ndarray) -> Outcomes:
        if type(out) is not dict and not isinstance(out, Mapping):        # (an ABC check costs a microsecond)
            raise ContractError(f"environment {self.name}: execute must return a dict of outcome name -> array, "
                                f"got {type(out).__name__} for theta={theta.tolist()}")
        clean: Outcomes = {}
        for key, value in out.items():
            dim = self._dims.get(key)
            if dim is None:
                raise ContractError(f"environment {self.name} returned an unknown outcome {key!r}; its "
                                    f"outcome_spaces are {sorted(self._dims)}")
            fits = type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (dim,)
            arr = value if fits else self._array(key, value, theta)
            values = arr.tolist()
            low, high = self._inner[key]
            inside = math.isfinite(sum(values)) and low <= min(values) and max(values) <= high   # NaN: not finite
            if not inside and not all(lo <= v <= hi for v, (lo, hi) in zip(values, self._bounds[key], strict=True)):
                self.dropped += 1
                if not self._warned:
                    self._warned = True
                    what = "a non-finite" if not all(map(math.isfinite, values)) else \
                        f"a far (more than {FAR:g} box widths outside its space)"
                    warnings.warn(f"environment {self.name} returned {what} outcome {key!r}={values} for "
                                  f"theta={theta.tolist()}; non-finite and far outcomes are not stored "
                                  f"(counted in the records' 'dropped' column)",
                                  NonFiniteOutcomeWarning, stacklevel=3)
                continue
            clean[key] = arr
        return clean

    def state(self) -> dict[str, Any]:
        """What a checkpoint keeps of the checks: the outcomes dropped so far, and whether the warning was given."""
        return {"dropped": self.dropped, "warned": self._warned}

    def restore(self, meta: dict[str, Any]) -> None:
        """Load what ``state`` returned."""
        self.dropped, self._warned = int(meta["dropped"]), bool(meta["warned"])

    def execute(self, theta: np.ndarray) -> Outcomes:
        """One movement, checked. The environment gets a read-only view: θ is also what memory stores."""
        self._guard(theta)
        if self.on_execute is not None:
            self.on_execute(1)
        theta = theta.view()
        theta.flags.writeable = False
        try:
            with _deadline(1):
                out = self.env.execute(theta)
        except (Exception, SystemExit) as exc:      # sys.exit() in a user's execute must not end sgim silently
            raise ExecutionError(self.name, theta, exc) from exc
        return self._clean(out, theta)

    def execute_batch(self, thetas: np.ndarray) -> list[Outcomes]:
        """Several independent movements, checked (one call to the environment's batch when it has one).

        Without a native ``execute_batch`` each movement runs through ``execute``, so an exception names
        the exact θ; a native batch that raises is reported with the whole batch of θ.
        """
        batch = getattr(self.env, "execute_batch", None)
        if batch is None:
            cleaned, self.dropped_each = [], []
            for theta in thetas:
                before = self.dropped
                cleaned.append(self.execute(theta))
                self.dropped_each.append(self.dropped - before)
            return cleaned
        self._guard(thetas)
        if self.on_execute is not None:
            self.on_execute(len(thetas))
        thetas = thetas.view()
        thetas.flags.writeable = False
        try:
            with _deadline(len(thetas)):
                outs = list(batch(thetas))
        except (Exception, SystemExit) as exc:
            raise ExecutionError(self.name, thetas, exc) from exc
        if len(outs) != len(thetas):
            raise ContractError(f"environment {self.name}: execute_batch returned {len(outs)} results for "
                                f"{len(thetas)} policies")
        cleaned, self.dropped_each = [], []
        for out, theta in zip(outs, thetas, strict=True):
            before = self.dropped
            cleaned.append(self._clean(out, theta))
            self.dropped_each.append(self.dropped - before)
        return cleaned

    def execute_sequences(self, sequences: list[np.ndarray]) -> list[Outcomes]:
        """Sequences of primitives, each (L, dim) with 1 ≤ L ≤ ``max_length``, checked; one call to the
        environment (its ``execute_sequences``, else a loop over ``execute_sequence``)."""
        primitives = np.concatenate(sequences)
        self._guard(primitives)
        if self.on_execute is not None:
            self.on_execute(len(primitives))
        views = []
        for thetas in sequences:
            view = thetas.view()
            view.flags.writeable = False
            views.append(view)
        try:
            with _deadline(len(primitives)):
                outs = execute_sequences(self.env, views)
        except (Exception, SystemExit) as exc:
            raise ExecutionError(self.name, primitives, exc) from exc
        if len(outs) != len(sequences):
            raise ContractError(f"environment {self.name}: execute_sequences returned {len(outs)} results for "
                                f"{len(sequences)} sequences")
        return [self._clean(out, thetas) for out, thetas in zip(outs, views, strict=True)]


class OutcomeSubset:
    """The same environment, seen through a subset of its outcome types (the others are hidden)."""

    def __init__(self, env: Any, names: list[str] | tuple[str, ...]):
        unknown = [n for n in names if n not in env.outcome_spaces]
        if unknown or not names:
            raise ValueError(f"unknown outcome spaces {unknown}; {environment_name(env)} has "
                             f"{sorted(env.outcome_spaces)}")
        self.env = env
        self.names = tuple(names)
        self.policy_space = env.policy_space
        self.outcome_spaces = {n: env.outcome_spaces[n] for n in self.names}

    def _keep(self, out: Outcomes) -> Outcomes:
        return {k: v for k, v in out.items() if k in self.outcome_spaces}

    def execute(self, theta: np.ndarray) -> Outcomes:
        """``env.execute`` with the hidden types removed."""
        return self._keep(self.env.execute(theta))

    def execute_batch(self, thetas: np.ndarray) -> list[Outcomes]:
        """``env.execute_batch`` with the hidden types removed."""
        return [self._keep(out) for out in execute_batch(self.env, thetas)]

    def benchmark(self) -> dict[str, np.ndarray]:
        """The environment's benchmark restricted to the visible types."""
        return {k: v for k, v in self.env.benchmark().items() if k in self.outcome_spaces}
