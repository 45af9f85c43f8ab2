"""The procedural memory: for every outcome reached by executing a procedure, the procedure that reached it.

Per outcome type, an index of the outcomes (``OutcomeIndex``, the policy memory's k-NN structure) and, in the same
order, the procedures: the pair of outcome spaces (as indices into the environment's order) and the two sub-goals
(padded with NaN to the widest space). ``nearest`` is P⁻¹: the procedure whose outcome lies nearest the goal.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._growable import Growable
from ..policy.memory import OutcomeIndex
from ..spaces import OutcomeSpace
from ..teacher import Procedure


class ProceduralMemory:
    """Outcomes reached through procedures, and those procedures (see the module docstring)."""

    def __init__(self, spaces: dict[str, OutcomeSpace]):
        self.spaces = spaces
        self.names = list(spaces)
        self.width = max(space.dim for space in spaces.values())
        self.index = {name: OutcomeIndex(space) for name, space in spaces.items()}
        self.pairs = {name: Growable((2,), dtype=np.int64) for name in spaces}
        self.goals = {name: Growable((2, self.width)) for name in spaces}

    def count(self, space: str) -> int:
        """How many outcomes of ``space`` procedures have reached."""
        return len(self.index[space])

    def add(self, outcomes: dict[str, np.ndarray], procedure: Procedure, movement: int) -> None:
        """Store every outcome one execution of ``procedure`` (the policy memory's ``movement``) produced."""
        pair = (self.names.index(procedure.space_a), self.names.index(procedure.space_b))
        goals = np.full((2, self.width), np.nan)
        goals[0, : procedure.goal_a.size], goals[1, : procedure.goal_b.size] = procedure.goal_a, procedure.goal_b
        for name, value in outcomes.items():
            self.index[name].add(value, movement)
            self.pairs[name].append(pair)
            self.goals[name].append(goals)

    def procedure(self, space: str, row: int) -> Procedure:
        """The procedure stored at ``row`` of ``space``."""
        a, b = (self.names[int(i)] for i in self.pairs[space].view()[row])
        goals = self.goals[space].view()[row]
        return Procedure(a, goals[0, : self.spaces[a].dim].copy(), b, goals[1, : self.spaces[b].dim].copy())

    def nearest(self, space: str, goal: np.ndarray) -> Procedure | None:
        """P⁻¹(goal): the procedure whose outcome of ``space`` lies nearest ``goal`` (None while there is none)."""
        _, rows = self.index[space].nearest(goal[None, :], 1)
        return None if rows[0, 0] < 0 else self.procedure(space, int(rows[0, 0]))

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Per outcome type, its outcomes, movement ids, pairs and sub-goals (for checkpoints)."""
        arrays: dict[str, np.ndarray] = {}
        for name, index in self.index.items():
            arrays[f"{name}_points"] = index.points.view().copy()
            arrays[f"{name}_ids"] = index.ids.view().copy()
            arrays[f"{name}_pairs"] = self.pairs[name].view().copy()
            arrays[f"{name}_goals"] = self.goals[name].view().copy()
        return arrays, {"spaces": self.names}

    def restore(self, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        """Load what ``state`` returned into an empty procedural memory."""
        if meta["spaces"] != self.names:
            raise ValueError(f"the saved procedural memory has outcome spaces {meta['spaces']}, this one {self.names}")
        for name, index in self.index.items():
            index.points.extend(arrays[f"{name}_points"])
            index.ids.extend(arrays[f"{name}_ids"])
            index.rebuild()
            self.pairs[name].extend(arrays[f"{name}_pairs"])
            self.goals[name].extend(arrays[f"{name}_goals"])
