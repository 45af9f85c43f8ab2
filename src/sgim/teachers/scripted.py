"""``sgim.Teacher``: a named set of demonstrations, each a policy ζ with the outcomes it produces.

    >>> import numpy as np, sgim
    >>> env = sgim.envs.BallArm()
    >>> teacher = sgim.Teacher("lazy", policies=np.zeros((1, 14)), env=env)   # one demonstration
    >>> demo = teacher.demonstrate("place", np.array([0.5]), np.random.default_rng(0))
    >>> demo.space, demo.outcome.tolist()                                      # it places at 0
    ('place', [0.0])

Asked for a goal of type T_i, a teacher returns the demonstration whose outcome of type T_i is nearest
the goal (by T_i's distance). When none of its demonstrations produces T_i, it does not know how to do
that: it returns a random demonstration, described by an outcome of a type it does produce.

A correspondence function models what the learner perceives of a demonstration: the learner mimics
``correspondence(ζ)`` (clipped to its policy box), not ζ. Emulation uses only the outcome, so a
correspondence problem does not affect it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from ..environment import CheckedEnvironment, Outcomes
from ..spaces import Box, OutcomeSpace
from ..teacher import Demonstration, check_kappa, check_teacher_name

Correspondence = Callable[[np.ndarray], np.ndarray]


class Teacher:
    """A teacher with fixed demonstrations (a ``sgim.Demonstrator``).

    Args:
        name: used in strategy names (``"mimic:<name>"``, ``"emulate:<name>"``).
        policies: (n, dim) demonstration policies ζ, inside the environment's policy box.
        env: the environment; when given, the outcomes are computed by executing each policy once.
        outcomes: alternatively, one dict per policy as ``execute`` would return it.
        correspondence: optional ``f(ζ) -> θ`` applied to what the learner perceives.
        outcome_spaces: the outcome spaces when no ``env`` is given.
        kappa: this teacher's own cost κ for mimicking and emulating it (None: ``Config.kappa_mimic`` and
            ``kappa_emulate``, shared by every teacher).
    """

    def __init__(self, name: str, policies: np.ndarray | Sequence[Sequence[float]], env: Any = None,
                 outcomes: Sequence[Mapping[str, Any]] | None = None, correspondence: Correspondence | None = None,
                 outcome_spaces: Mapping[str, OutcomeSpace] | None = None, kappa: float | None = None):
        self.name = check_teacher_name(name)
        self.kappa = check_kappa(name, kappa)
        policies = np.array(policies, dtype=float)
        if policies.ndim != 2 or len(policies) == 0:
            raise ValueError(f"teacher {name}: policies must be a non-empty (n, dim) array, got shape "
                             f"{policies.shape}")
        if env is None and (outcomes is None or outcome_spaces is None):
            raise ValueError(f"teacher {name}: give env=..., or both outcomes=... and outcome_spaces=...")
        checked = CheckedEnvironment(env) if env is not None else None
        self.outcome_spaces: dict[str, OutcomeSpace] = dict(
            outcome_spaces if outcome_spaces is not None else checked.outcome_spaces)
        if checked is not None:
            self.check_policies(policies, checked.policy_space)
        if outcomes is None:
            outcomes = checked.execute_batch(policies)
        elif len(outcomes) != len(policies):
            raise ValueError(f"teacher {name}: {len(policies)} policies but {len(outcomes)} outcome dicts")
        self.policies = policies
        self.policies.setflags(write=False)
        self.outcomes: list[Outcomes] = [self._clean(i, out) for i, out in enumerate(outcomes)]
        silent = [i for i, out in enumerate(self.outcomes) if not out]
        if silent:
            raise ValueError(f"teacher {name}: demonstrations {silent[:10]} produce no outcome of "
                             f"{sorted(self.outcome_spaces)}; a demonstration must produce at least one")
        self.correspondence = correspondence
        self.perceived = self._perceive(policies)
        self._by_space = {
            key: (np.array([i for i, out in enumerate(self.outcomes) if key in out], dtype=int),
                  np.array([out[key] for out in self.outcomes if key in out]).reshape(-1, space.dim))
            for key, space in self.outcome_spaces.items()}

    def _clean(self, i: int, out: Mapping[str, Any]) -> Outcomes:
        clean = {}
        for key, value in out.items():
            space = self.outcome_spaces.get(key)
            if space is None:
                raise ValueError(f"teacher {self.name}: demonstration {i} has unknown outcome {key!r}; "
                                 f"known: {sorted(self.outcome_spaces)}")
            arr = np.asarray(value, dtype=float).reshape(-1)
            if arr.shape != (space.dim,) or not np.isfinite(arr).all():
                raise ValueError(f"teacher {self.name}: demonstration {i} outcome {key!r} must be "
                                 f"{space.dim} finite numbers, got {np.asarray(value).tolist()}")
            clean[key] = arr
        return clean

    def _perceive(self, policies: np.ndarray) -> np.ndarray:
        if self.correspondence is None:
            return policies
        perceived = np.array([np.asarray(self.correspondence(p.copy()), dtype=float) for p in policies])
        if perceived.shape != policies.shape:
            raise ValueError(f"teacher {self.name}: correspondence must map a policy of shape "
                             f"{policies.shape[1:]} to the same shape, got {perceived.shape[1:]}")
        if not np.isfinite(perceived).all():
            bad = np.flatnonzero(~np.isfinite(perceived).all(axis=1))
            raise ValueError(f"teacher {self.name}: correspondence returned non-finite values for demonstrations "
                             f"{bad[:10].tolist()}")
        perceived.setflags(write=False)
        return perceived

    def check(self, policy_space: Box) -> None:
        """Reject demonstrations that do not fit the learner's policy box (``ValueError`` naming the first)."""
        self.check_policies(self.policies, policy_space)

    def check_policies(self, policies: np.ndarray, policy_space: Box) -> None:
        """Reject policies that do not fit ``policy_space``."""
        if policies.shape[1] != policy_space.dim:
            raise ValueError(f"teacher {self.name}: demonstrations have {policies.shape[1]} parameters; "
                             f"the policy space has {policy_space.dim}")
        inside = policy_space.contains(policies)
        if not np.all(inside):
            bad = np.flatnonzero(~inside)
            dim = int(np.argmax((policies[bad[0]] < policy_space.low) | (policies[bad[0]] > policy_space.high)))
            raise ValueError(f"teacher {self.name}: demonstrations {bad[:10].tolist()} are outside the policy box "
                             f"(demonstration {bad[0]}: dimension {dim} is {policies[bad[0], dim]:.6g}, allowed "
                             f"[{policy_space.low[dim]:.6g}, {policy_space.high[dim]:.6g}])")

    @property
    def spaces(self) -> list[str]:
        """The outcome types at least one demonstration produces."""
        return [key for key, (ids, _) in self._by_space.items() if len(ids)]

    def __len__(self) -> int:
        return len(self.policies)

    def demonstrate(self, space: str, goal: np.ndarray, rng: np.random.Generator) -> Demonstration | None:
        """The demonstration whose ``space`` outcome is nearest ``goal``; a random one if none produces it.

        A teacher may also return None: no demonstration (a person declined, or did not answer in time); the
        learner then explores autonomously for that episode.
        """
        ids, points = self._by_space[space]
        if len(ids):
            i = int(ids[np.argmin(self.outcome_spaces[space].distance(points, goal))])
            kind = space
        else:
            i = int(rng.integers(len(self.policies)))
            kind = next(key for key in self.outcome_spaces if key in self.outcomes[i])
        return Demonstration(self.policies[i], kind, self.outcomes[i][kind], self.perceived[i])

    def __repr__(self) -> str:
        return f"Teacher({self.name!r}, {len(self)} demonstrations, spaces={self.spaces})"
