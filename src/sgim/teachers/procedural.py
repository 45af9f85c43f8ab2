"""``sgim.teachers.ProceduralTeacher``: a procedural teacher (a ``sgim.Decomposer``) from decomposition functions.

    >>> import numpy as np, sgim
    >>> from sgim.teachers import ProceduralTeacher
    >>> env = sgim.envs.PenJoysticks()
    >>> halves = ProceduralTeacher("halves", {"draw": lambda goal, rng: ("pen", goal[:2], "pen", goal[2:])},
    ...                            env.outcome_spaces)
    >>> p = halves.decompose("draw", np.array([0.1, 0.2, 0.3, 0.4]), np.random.default_rng(0))
    >>> p.pair, p.goal_b.tolist()
    (('pen', 'pen'), [0.3, 0.4])

For each goal space it knows, a function ``(goal, rng) -> (space_a, goal_a, space_b, goal_b)`` tells how a goal
decomposes: reach ``goal_a`` in ``space_a``, then ``goal_b`` in ``space_b``. Asked about a goal space it does not
know, the teacher does not know how that decomposes: like ``sgim.Teacher`` asked for a type none of its
demonstrations produces, it answers with something it does know, the decomposition of a goal drawn uniformly in
one of its own spaces. The learner measures that such answers bring no progress there.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from ..spaces import OutcomeSpace
from ..teacher import Procedure, check_kappa, check_teacher_name

#: a decomposition: (goal, rng) → (space_a, goal_a, space_b, goal_b), executed a then b
Decomposition = Callable[[np.ndarray, np.random.Generator], tuple[str, np.ndarray, str, np.ndarray]]


class ProceduralTeacher:
    """A teacher who shows how a goal decomposes into two easier ones (SGIM-PB's procedural teacher).

    Args:
        name: used in strategy names (``"procedure:<name>"``).
        decompose: for each goal space it knows, a ``Decomposition``.
        outcome_spaces: the environment's outcome spaces (the sub-goals' and the goals').
        kappa: this teacher's own cost κ (None: ``Config.kappa_procedure``).
    """

    def __init__(self, name: str, decompose: Mapping[str, Decomposition], outcome_spaces: Mapping[str, OutcomeSpace],
                 kappa: float | None = None):
        self.name = check_teacher_name(name)
        self.kappa = check_kappa(name, kappa)
        if not decompose:
            raise ValueError(f"procedural teacher {name}: decompose must map at least one goal space")
        unknown = sorted(set(decompose) - set(outcome_spaces))
        if unknown:
            raise ValueError(f"procedural teacher {name} decomposes {unknown}, which are not among the outcome "
                             f"spaces {sorted(outcome_spaces)}")
        self._decompose = dict(decompose)
        self.outcome_spaces = dict(outcome_spaces)

    @property
    def spaces(self) -> list[str]:
        """The goal spaces this teacher knows how to decompose."""
        return list(self._decompose)

    def decompose(self, space: str, goal: np.ndarray, rng: np.random.Generator) -> Procedure:
        """The decomposition of ``goal`` of ``space``; for a space it does not know, that of a goal drawn uniformly
        in one of its own spaces (see the module docstring)."""
        if space not in self._decompose:
            space = self.spaces[int(rng.integers(len(self.spaces)))]
            goal = self.outcome_spaces[space].sample(rng)
        space_a, goal_a, space_b, goal_b = self._decompose[space](np.asarray(goal, dtype=float), rng)
        return Procedure(space_a, np.asarray(goal_a, dtype=float), space_b, np.asarray(goal_b, dtype=float))

    def __repr__(self) -> str:
        return f"ProceduralTeacher({self.name!r}, spaces={self.spaces})"
