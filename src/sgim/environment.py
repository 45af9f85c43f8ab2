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
the space's shape (``ValueError`` naming the environment, the outcome and the expected shape). Outcomes
holding NaN or inf are not stored; they are counted, and warned about once. An exception raised by
``execute`` is re-raised as ``ExecutionError`` carrying the θ that caused it.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from typing import Any, Protocol, runtime_checkable

import numpy as np

from .spaces import Box, OutcomeSpace

Outcomes = dict[str, np.ndarray]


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


class ExecutionError(RuntimeError):
    """A user's ``execute`` raised; the message carries the environment and the θ that caused it."""

    def __init__(self, env_name: str, theta: np.ndarray, cause: BaseException):
        self.theta = np.array(theta, dtype=float)
        super().__init__(f"environment {env_name} raised {type(cause).__name__} while executing "
                         f"theta={np.array2string(self.theta, precision=6, separator=', ')}: {cause}")


def environment_name(env: Any) -> str:
    """A short name for messages."""
    return type(env).__name__


def execute_batch(env: Any, thetas: np.ndarray) -> list[Outcomes]:
    """``env.execute_batch(thetas)`` when the environment has it, else a loop over ``execute``."""
    batch = getattr(env, "execute_batch", None)
    if batch is not None:
        return list(batch(thetas))
    return [env.execute(theta) for theta in thetas]


def validate_environment(env: Any) -> None:
    """Raise ``TypeError`` naming what is missing or wrong when ``env`` does not follow the contract."""
    name = environment_name(env)
    for attr in ("policy_space", "outcome_spaces", "execute"):
        if not hasattr(env, attr):
            raise TypeError(f"environment {name} has no {attr!r}: an environment needs policy_space, "
                            f"outcome_spaces and execute (see sgim.Environment)")
    if not isinstance(env.policy_space, Box):
        raise TypeError(f"environment {name}: policy_space must be a sgim.Box, "
                        f"got {type(env.policy_space).__name__}")
    spaces = env.outcome_spaces
    if not isinstance(spaces, Mapping) or not spaces:
        raise TypeError(f"environment {name}: outcome_spaces must be a non-empty dict of name -> "
                        f"sgim.OutcomeSpace, got {spaces!r}")
    for key, space in spaces.items():
        if not isinstance(key, str) or not key:
            raise TypeError(f"environment {name}: outcome space names must be non-empty strings, got {key!r}")
        if not isinstance(space, OutcomeSpace):
            raise TypeError(f"environment {name}: outcome space {key!r} must be a sgim.OutcomeSpace, "
                            f"got {type(space).__name__}")
    if not callable(env.execute):
        raise TypeError(f"environment {name}: execute must be callable")


class CheckedEnvironment:
    """Wraps a user's environment so that every movement's outcomes are checked at the boundary.

    ``execute``/``execute_batch`` return cleaned outcome dicts (float arrays of the right shape, finite);
    ``nonfinite`` counts the outcomes dropped because they held NaN or inf.
    """

    def __init__(self, env: Any):
        validate_environment(env)
        self.env = env
        self.name = environment_name(env)
        self.policy_space: Box = env.policy_space
        self.outcome_spaces: dict[str, OutcomeSpace] = dict(env.outcome_spaces)
        self._dims = {key: space.dim for key, space in self.outcome_spaces.items()}
        self.nonfinite = 0
        self._warned = False

    def _clean(self, out: Any, theta: np.ndarray) -> Outcomes:
        if not isinstance(out, Mapping):
            raise TypeError(f"environment {self.name}: execute must return a dict of outcome name -> array, "
                            f"got {type(out).__name__} for theta={theta.tolist()}")
        clean: Outcomes = {}
        for key, value in out.items():
            dim = self._dims.get(key)
            if dim is None:
                raise ValueError(f"environment {self.name} returned an unknown outcome {key!r}; its "
                                 f"outcome_spaces are {sorted(self._dims)}")
            arr = value if type(value) is np.ndarray and value.dtype == np.float64 else np.asarray(value, dtype=float)
            if arr.shape != (dim,):
                if dim == 1 and arr.shape == ():
                    arr = arr.reshape(1)
                else:
                    raise ValueError(f"environment {self.name} returned outcome {key!r} with shape "
                                     f"{arr.shape}; expected ({dim},)")
            if not all(map(math.isfinite, arr.tolist())):
                self.nonfinite += 1
                if not self._warned:
                    self._warned = True
                    warnings.warn(f"environment {self.name} returned a non-finite outcome {key!r}="
                                  f"{arr.tolist()} for theta={theta.tolist()}; non-finite outcomes are "
                                  f"not stored (counted in the records' 'nonfinite' column)",
                                  NonFiniteOutcomeWarning, stacklevel=3)
                continue
            clean[key] = arr
        return clean

    def execute(self, theta: np.ndarray) -> Outcomes:
        """One movement, checked. The environment gets a read-only view: θ is also what memory stores."""
        theta = theta.view()
        theta.flags.writeable = False
        try:
            out = self.env.execute(theta)
        except Exception as exc:
            raise ExecutionError(self.name, theta, exc) from exc
        return self._clean(out, theta)

    def execute_batch(self, thetas: np.ndarray) -> list[Outcomes]:
        """Several independent movements, checked (one call to the environment's batch when it has one).

        Without a native ``execute_batch`` each movement runs through ``execute``, so an exception names
        the exact θ; a native batch that raises is reported with the whole batch of θ.
        """
        batch = getattr(self.env, "execute_batch", None)
        if batch is None:
            return [self.execute(theta) for theta in thetas]
        thetas = thetas.view()
        thetas.flags.writeable = False
        try:
            outs = list(batch(thetas))
        except Exception as exc:
            raise ExecutionError(self.name, thetas, exc) from exc
        if len(outs) != len(thetas):
            raise ValueError(f"environment {self.name}: execute_batch returned {len(outs)} results for "
                             f"{len(thetas)} policies")
        return [self._clean(out, theta) for out, theta in zip(outs, thetas, strict=True)]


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
