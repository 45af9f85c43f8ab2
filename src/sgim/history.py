"""The learner's per-episode records (SPEC §6): one row per episode, as ``learner.history`` shows them.

Columns: ``condition, seed, episode, movements`` (movements spent when the episode ended), ``strategy,
teacher`` (empty for autonomous and random), ``outcome_space, mode, goal_0 … goal_{d-1}`` (NaN past the space's
dimension), ``gamma1, gamma2, progress, leaf``, and three of ours: ``request``, ``selected_space`` and
``dropped``.

``strategy`` is the strategy the strategy level chose, ``teacher`` the teacher it asked, and ``request`` what
came of the request: "" (no teacher asked), "answered", "declined", "timed out", "no outcome" (a person's
movement produced none), "stopped" (the session was ending) or "not asked" (every strategy's teacher was over
its budget or inside its spacing). An episode whose request brought no demonstration explored on its own.

``outcome_space`` and ``goal_*`` describe the goal the episode worked on and was credited for (for emulation,
the demonstrated outcome τd); ``selected_space`` is the type the strategy level chose (they differ only when
emulation returned an outcome of another type); ``dropped`` counts the outcomes the environment returned that
were not stored (NaN, inf, or more than ``sgim.environment.FAR`` box widths outside their space). ``leaf`` is
the leaf credited with the episode's progress (see ``SGIMACTS._credit``; −1 when none was).

For an environment that executes sequences (and only then, so that the records of every other environment are
as they were), three more: ``length``, the length of the sequence of the episode's movement nearest its goal
among those that produced the goal's type (0 when none did), and ``procedure_a``, ``procedure_b``, the outcome
spaces of the procedure that movement executed ("" when it executed none). An episode with a procedure pair used
that pair successfully: its procedure produced the goal's type (``task_hierarchy``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ._growable import Growable

if TYPE_CHECKING:
    import pandas as pd

TEXT = ("condition", "strategy", "teacher", "request", "outcome_space", "selected_space")
INTEGER = ("seed", "episode", "movements", "mode", "leaf", "dropped")
SEQUENCE_TEXT = ("procedure_a", "procedure_b")          # the columns of an environment that executes sequences
SEQUENCE_INTEGER = ("length",)


class History:
    """Rows appended one episode at a time: one Python list per column (cheap to append), and the goals in one
    array (a goal has up to ``goal_dim`` values, 155 in a flat space: as lists of floats, 10⁵ such rows would take
    half a gigabyte)."""

    def __init__(self, goal_dim: int, sequences: bool = False):
        self.goal_dim, self.sequences = goal_dim, sequences
        self.goal_columns = [f"goal_{j}" for j in range(goal_dim)]
        self.columns = ["condition", "seed", "episode", "movements", "strategy", "teacher", "request", "outcome_space",
                        "mode", *self.goal_columns, "gamma1", "gamma2", "progress", "leaf", "selected_space", "dropped",
                        *(("length", "procedure_a", "procedure_b") if sequences else ())]
        self.text = TEXT + (SEQUENCE_TEXT if sequences else ())
        self.integer = INTEGER + (SEQUENCE_INTEGER if sequences else ())
        self._rows: dict[str, list] = {name: [] for name in self.columns if not name.startswith("goal_")}
        self._goals = Growable((goal_dim,))
        self._padded = np.full(goal_dim, np.nan)

    def __len__(self) -> int:
        return len(self._rows["episode"])

    def add(self, condition: str, seed: int, movements: int, strategy: str, teacher: str, request: str, space: str,
            mode: int, goal: np.ndarray, gamma1: float, gamma2: float, prog: float, leaf: int, selected_space: str,
            dropped: int, used: Any = None) -> None:
        """Append one episode's row (``used``: with sequences, the episode's movement nearest its goal, a
        ``sgim.policy.sequences.Used``)."""
        r = self._rows
        r["condition"].append(condition)
        r["seed"].append(seed)
        r["episode"].append(len(r["episode"]))
        r["movements"].append(movements)
        r["strategy"].append(strategy)
        r["teacher"].append(teacher)
        r["request"].append(request)
        r["outcome_space"].append(space)
        r["mode"].append(mode)
        self._padded[: goal.size] = goal
        self._goals.append(self._padded)
        self._padded[: goal.size] = np.nan
        r["gamma1"].append(gamma1)
        r["gamma2"].append(gamma2)
        r["progress"].append(prog)
        r["leaf"].append(leaf)
        r["selected_space"].append(selected_space)
        r["dropped"].append(dropped)
        if self.sequences:
            r["length"].append(used.length)
            r["procedure_a"].append(used.pair[0])
            r["procedure_b"].append(used.pair[1])

    def column(self, name: str) -> list:
        """One column's values so far, in episode order (for a column other than the goal's, the list itself: read
        it, do not change it)."""
        if name in self._rows:
            return self._rows[name]
        return self._goals.view()[:, self.goal_columns.index(name)].tolist()

    def _columns(self) -> dict[str, Any]:
        goals = self._goals.view()
        return {name: self._rows[name] if name in self._rows else goals[:, self.goal_columns.index(name)]
                for name in self.columns}

    def frame(self) -> pd.DataFrame:
        """The rows as a DataFrame (integer columns as int64)."""
        import pandas as pd  # here, not at import: `import sgim` stays light

        frame = pd.DataFrame(self._columns(), columns=self.columns)
        return frame.astype(dict.fromkeys(self.integer, "int64"))

    def state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """The numeric columns as arrays, the text columns as JSON lists (for checkpoints)."""
        arrays = {name: np.array(values, dtype=np.int64 if name in self.integer else float)
                  for name, values in self._columns().items() if name not in self.text}
        return arrays, {name: list(self._rows[name]) for name in self.text}

    def restore(self, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        """Load what ``state`` returned."""
        self._rows = {name: list(meta[name]) if name in self.text else arrays[name].tolist() for name in self._rows}
        self._goals = Growable((self.goal_dim,))
        if self.goal_dim:
            self._goals.extend(np.stack([arrays[name] for name in self.goal_columns], axis=1))


REQUEST_OUTCOMES = ("answered", "declined", "timed out", "no outcome", "stopped", "not asked")


def request_counts(episodes: pd.DataFrame) -> pd.DataFrame:
    """Per teacher asked, how many requests there were (``asked``) and what came of them (one column per
    ``REQUEST_OUTCOMES``), from an episodes table; records made before the ``request`` column count every
    request as answered."""
    import pandas as pd  # here, not at import: `import sgim` stays light

    social = episodes[episodes["teacher"].fillna("") != ""]
    outcome = social["request"] if "request" in social else pd.Series("answered", index=social.index)
    table = pd.crosstab(social["teacher"], outcome).reindex(columns=list(REQUEST_OUTCOMES), fill_value=0)
    table.insert(0, "asked", table.sum(axis=1) - table["not asked"])
    return table.astype("int64")


def requests_text(counts: pd.Series) -> str:
    """'40 asked: 20 answered, 18 declined, 2 timed out' (outcomes that did not occur are left out)."""
    parts = [f"{int(counts[k])} {k}" for k in REQUEST_OUTCOMES if counts.get(k, 0)]
    return f"{int(counts['asked'])} asked" + (f": {', '.join(parts)}" if parts else "")
