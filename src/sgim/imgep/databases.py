"""The published IMGEP's per-module databases, and where a stored movement's object first moved.

Each module (outcome space) keeps a nearest-neighbour database of only the movements that **moved its
object** (``NearestIndex``). On an environment whose outcomes are trajectories (``trajectory_samples = S``:
every outcome is S samples in time order, sample-major, and θ is S blocks of weights in time order), an
object moved when its first and last samples differ. Elsewhere every produced outcome counts, and so does
every movement in the flat space (one space concatenating every module).

A stored movement first moved its object at the first sample whose first coordinate differs from the
previous sample's by more than ``imgep_move_threshold``; the exploration noise then perturbs θ's blocks
from that one on (``noise_start``: 0, all blocks, when it moved at the first sample or never, as the
authors' code does).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..flat import FLAT
from ..policy.memory import Memory
from ..spaces import OutcomeSpace
from .nearest import NearestIndex, Search


def check_samples(samples: Any, spaces: dict[str, OutcomeSpace], policy_dim: int, env_name: str) -> int | None:
    """An environment's ``trajectory_samples`` (None when it has none), checked against its spaces."""
    if samples is None:
        return None
    dims = {name: space.dim for name, space in spaces.items() if name != FLAT}
    if (isinstance(samples, bool) or not isinstance(samples, int | np.integer) or samples < 1
            or policy_dim % samples or any(dim % samples for dim in dims.values())):
        raise ValueError(f"environment {env_name}: trajectory_samples = {samples!r} is invalid: expected a "
                         f"positive integer dividing the policy dimension ({policy_dim}) and every outcome "
                         f"dimension ({dims})")
    return int(samples)


class ModuleDatabases:
    """Per module, the (outcome, movement) pairs of the movements that moved its object (see the module docstring)."""

    def __init__(self, memory: Memory, spaces: dict[str, OutcomeSpace], samples: int | None, threshold: float):
        self.memory, self.samples, self.threshold = memory, samples, threshold
        self.spaces = spaces
        # the modules whose database keeps only the movements that moved the object; the others keep all
        self.own = [name for name in spaces if samples is not None and name != FLAT]
        self.index = {name: NearestIndex(space.dim) for name, space in spaces.items()}
        self._width = {name: spaces[name].dim // samples for name in self.own}

    def moved(self, space: str, outcome: np.ndarray) -> bool:
        """Whether a movement with this outcome moved the module's object (first and last samples differ)."""
        k = self._width[space]
        return outcome[:k].tolist() != outcome[-k:].tolist()

    def enters(self, space: str, outcomes: dict[str, np.ndarray]) -> bool:
        """Whether a movement with these outcomes belongs to ``space``'s database."""
        value = outcomes.get(space)
        return value is not None and (space not in self.own or self.moved(space, value))

    def add(self, movement: int, outcomes: dict[str, np.ndarray]) -> None:
        """A movement the memory has just stored (with id ``movement``): into the databases of the objects it moved."""
        for name, value in outcomes.items():
            if name not in self._width or self.moved(name, value):
                self.index[name].add(value, movement)

    def search(self, space: str, goal: np.ndarray) -> Search:
        """A search of ``space``'s database for ``goal`` that later queries continue (``nearest``)."""
        return Search(self.index[space], goal)

    def nearest(self, space: str, search: Search) -> tuple[float, int, np.ndarray] | None:
        """(J distance, movement id, stored outcome) of the database's outcome nearest the search's goal now; None
        while the database is empty."""
        found = search.nearest()
        if found is None:
            return None
        distance, row = found
        index = self.index[space]
        return min(distance / self.spaces[space].diagonal, 1.0), int(index.ids.view()[row]), index.point(row)

    def noise_start(self, space: str, outcome: np.ndarray) -> int:
        """The first block of θ the exploration noise perturbs for a stored movement with this outcome."""
        if space not in self.own:
            return 0
        first = outcome[:: self._width[space]]
        moves = np.flatnonzero(np.abs(np.diff(first)) > self.threshold)
        step = int(moves[0]) + 1 if len(moves) else self.samples
        return 0 if step in (1, self.samples) else step

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """The movement ids of each database (its outcomes are the memory's)."""
        return {name: index.ids.view().copy() for name, index in self.index.items()}, {"spaces": list(self.index)}

    def restore(self, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        """Rebuild the databases from the restored memory, exactly as the same additions built them."""
        if meta["spaces"] != list(self.index):
            raise ValueError(f"the saved IMGEP has databases {meta['spaces']}, this one {list(self.index)}")
        for name, index in self.index.items():
            ids = arrays[name].astype(np.int64)
            memory_index = self.memory.index[name]
            rows = np.searchsorted(memory_index.ids.view(), ids)       # memory ids are increasing
            for point, movement in zip(memory_index.points.view()[rows], ids.tolist(), strict=True):
                index.add(point, movement)
