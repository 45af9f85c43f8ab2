"""Figures of what a learner of sequences and procedures discovered (SGIM-PB), from its episodes records.

- ``task_hierarchy``: per goal space, how often each procedure pair (a, b) was used successfully (its execution
  produced the goal's type): SGIM-PB's headline figure, the task hierarchy the learner discovered.
- ``sequence_lengths``: per outcome space, the length of the sequence that came nearest the episode's goal.
- ``strategies_per_space``: per outcome space, the share of each strategy (and so of each teacher) chosen.

Each takes an episodes DataFrame (several conditions and seeds pooled by condition), a ``Run`` or a learner, and
returns a matplotlib Figure; they need the ``length``, ``procedure_a`` and ``procedure_b`` columns of an
environment that executes sequences (``sgim.history``), except ``strategies_per_space``.
"""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")
import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from .sources import as_run

PANELS_PER_ROW = 3


def _episodes(source: Any) -> pd.DataFrame:
    return source if isinstance(source, pd.DataFrame) else as_run(source).episodes


def _needs_sequences(episodes: pd.DataFrame) -> None:
    if "procedure_a" not in episodes or "length" not in episodes:
        raise ValueError("these episodes have no length/procedure columns: they come from an environment that "
                         "executes single movements (the columns exist for environments that execute sequences)")


def _spaces(episodes: pd.DataFrame, spaces: list[str] | None) -> list[str]:
    return list(spaces) if spaces else list(dict.fromkeys(episodes["selected_space"]))


def _seeds(episodes: pd.DataFrame) -> str:
    n = episodes["seed"].nunique()
    return f"{n} seed{'s' if n != 1 else ''}"


def hierarchy_table(episodes: pd.DataFrame) -> pd.DataFrame:
    """Episodes whose procedure produced the goal's type, counted per (goal space, a, b): columns ``outcome_space``,
    ``procedure_a``, ``procedure_b``, ``episodes`` and ``share`` (of that goal space's such episodes)."""
    _needs_sequences(episodes)
    used = episodes[episodes["procedure_a"].fillna("") != ""]
    table = used.groupby(["outcome_space", "procedure_a", "procedure_b"]).size().rename("episodes").reset_index()
    table["share"] = table["episodes"] / table.groupby("outcome_space")["episodes"].transform("sum")
    return table.sort_values(["outcome_space", "episodes"], ascending=[True, False]).reset_index(drop=True)


def task_hierarchy(source: Any, condition: str | None = None, spaces: list[str] | None = None) -> Figure:
    """One panel per goal space: a matrix of the procedure pairs (rows: first sub-goal's space a, columns: the
    second's, b), each cell the share of that goal space's successful procedural episodes that used (a, b), with
    their count. ``condition``: which condition of a pooled DataFrame (default: the one with most such episodes)."""
    episodes = _episodes(source)
    _needs_sequences(episodes)
    used = episodes[episodes["procedure_a"].fillna("") != ""]
    if condition is None:
        condition = used["condition"].value_counts().idxmax() if len(used) else str(episodes["condition"].iloc[0])
    mine = episodes[episodes["condition"] == condition]
    table = hierarchy_table(mine)
    names = _spaces(mine, spaces)
    rows = -(-len(names) // PANELS_PER_ROW)
    cols = min(len(names), PANELS_PER_ROW)
    fig = Figure(figsize=(3.6 * cols + 1.2, 3.5 * rows + 0.9), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).reshape(-1)
    image = None
    for ax, goal in zip(axes, names, strict=False):
        part = table[table["outcome_space"] == goal]
        shares = np.zeros((len(names), len(names)))
        counts = np.zeros((len(names), len(names)), dtype=int)
        for _, row in part.iterrows():
            if row["procedure_a"] in names and row["procedure_b"] in names:
                i, j = names.index(row["procedure_a"]), names.index(row["procedure_b"])
                shares[i, j], counts[i, j] = row["share"], row["episodes"]
        image = ax.imshow(shares, vmin=0.0, vmax=1.0, cmap="Blues")
        for i, j in zip(*np.nonzero(counts), strict=True):
            ax.text(j, i, f"{shares[i, j]:.0%}\n{counts[i, j]}", ha="center", va="center", fontsize=6,
                    color="white" if shares[i, j] > 0.5 else "black")
        ax.set_xticks(range(len(names)), names, fontsize=7, rotation=45)
        ax.set_yticks(range(len(names)), names, fontsize=7)
        ax.set_xlabel("b (second sub-goal)", fontsize=7)
        ax.set_ylabel("a (first sub-goal)", fontsize=7)
        ax.set_title(f"goal {goal}: {int(counts.sum())} episodes", fontsize=9)
    for ax in axes[len(names):]:
        ax.set_visible(False)
    if image is not None:
        fig.colorbar(image, ax=list(axes[: len(names)]), label="share of the goal space's successful procedures",
                     shrink=0.8)
    fig.suptitle(f"Task hierarchy discovered: {condition}, {_seeds(mine)} — per goal space, the procedures (a, b) "
                 f"whose execution produced the goal's type", fontsize=10)
    return fig


def _stacked_panels(episodes: pd.DataFrame, conditions: list[str], spaces: list[str], column: str,
                    space_column: str, levels: list, colors: dict, title: str, legend: str) -> Figure:
    cols = min(len(conditions), PANELS_PER_ROW)
    rows = -(-len(conditions) // cols)
    fig = Figure(figsize=(4.4 * cols + 1.6, 3.4 * rows + 1.0), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).reshape(-1)
    for ax, condition in zip(axes, conditions, strict=False):
        mine = episodes[episodes["condition"] == condition]
        counts = mine.groupby([space_column, column]).size().unstack(column, fill_value=0)
        counts = counts.reindex(index=spaces, columns=levels, fill_value=0)
        shares = counts.div(counts.sum(axis=1).replace(0, 1), axis=0)
        bottom = np.zeros(len(spaces))
        for level in levels:
            ax.bar(range(len(spaces)), shares[level].to_numpy(), bottom=bottom, color=colors[level], width=0.8)
            bottom += shares[level].to_numpy()
        ax.set_xticks(range(len(spaces)), spaces, fontsize=8)
        ax.set_ylim(0, 1)
        ax.set_ylabel("share of episodes", fontsize=8)
        ax.set_title(f"{condition} ({_seeds(mine)}, {len(mine)} episodes)", fontsize=9)
    for ax in axes[len(conditions):]:
        ax.set_visible(False)
    fig.legend(handles=[Patch(color=colors[level], label=str(level)) for level in levels], loc="outside right",
               fontsize=7, title=legend, title_fontsize=7, frameon=False)
    fig.suptitle(title, fontsize=10)
    return fig


def sequence_lengths(source: Any, conditions: list[str] | None = None, spaces: list[str] | None = None) -> Figure:
    """One panel per condition: for each goal space, the share of episodes whose movement nearest the goal was a
    sequence of length 1, 2, …, or none (no movement produced the goal's type)."""
    episodes = _episodes(source)
    _needs_sequences(episodes)
    conditions = conditions or list(dict.fromkeys(episodes["condition"]))
    longest = int(episodes["length"].max()) if len(episodes) else 1
    levels = [*range(1, max(longest, 1) + 1), 0]
    palette = matplotlib.colormaps["viridis"]
    colors = {level: palette((level - 1) / max(longest - 1, 1)) for level in levels if level}
    colors[0] = "#d9d9d9"
    frame = episodes.assign(length=episodes["length"].astype(int))
    fig = _stacked_panels(frame, conditions, _spaces(episodes, spaces), "length", "outcome_space", levels, colors,
                          "Sequence length per goal space: the length of the episode's movement nearest its goal",
                          "length (0: goal's type not produced)")
    return fig


def strategies_per_space(source: Any, conditions: list[str] | None = None, spaces: list[str] | None = None) -> Figure:
    """One panel per condition: for each goal space chosen, the share of each strategy (so of each teacher)."""
    episodes = _episodes(source)
    conditions = conditions or list(dict.fromkeys(episodes["condition"]))
    strategies = sorted(episodes["strategy"].unique(), key=lambda s: (s.partition(":")[2], s))
    palette = matplotlib.colormaps["tab10" if len(strategies) <= 10 else "tab20"]
    colors = {s: palette(i) for i, s in enumerate(strategies)}
    return _stacked_panels(episodes, conditions, _spaces(episodes, spaces), "strategy", "selected_space", strategies,
                           colors, "Strategy and teacher chosen per goal space", "strategy")
