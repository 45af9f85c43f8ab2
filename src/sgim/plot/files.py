"""The figures as PNG files: the four of ``sgim report`` (next to the paper's five) and those of ``sgim show``."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from ..experiment.records import RecordError, slug
from ..exploration import COLUMN_PREFIX
from .figures import demonstrations, exploration, interest_map, outcomes_reached
from .procedures import sequence_lengths, strategies_per_space, task_hierarchy
from .sources import Run, load_run, manifest_grids

DPI = 110


def save(fig: Figure, path: Path) -> Path:
    """Write a figure as PNG and return its path."""
    fig.savefig(path, dpi=DPI)
    return path


def run_figures(run: Run, directory: Path, prefix: str = "") -> list[Path]:
    """One run's four figures in ``directory``: interest map, outcomes reached, demonstrations, exploration."""
    directory.mkdir(parents=True, exist_ok=True)
    return [save(interest_map(run), directory / f"{prefix}interest_map.png"),
            save(outcomes_reached(run), directory / f"{prefix}outcomes_reached.png"),
            save(demonstrations(run), directory / f"{prefix}demonstrations.png"),
            save(exploration(run), directory / f"{prefix}exploration_run.png")]


def report_figures(out: Path, evaluations: pd.DataFrame, episodes: pd.DataFrame, order: list[str], focus: str,
                   directory: Path) -> list[Path]:
    """``sgim report``'s figures: exploration over time of every condition, the demonstrations asked in ``focus``
    (all seeds), and the interest map and outcomes of ``focus``'s lowest seed (skipped for records made before
    the regions and outcomes records existed)."""
    made = []
    spaces = [c.removeprefix(COLUMN_PREFIX) for c in evaluations.columns if c.startswith(COLUMN_PREFIX)]
    if spaces:
        made.append(save(exploration(evaluations, order, manifest_grids(out)), directory / "exploration.png"))
    made.append(save(demonstrations(episodes[episodes["condition"] == focus], spaces or None),
                     directory / "demonstrations.png"))
    try:
        run = load_run(out, focus, int(episodes.loc[episodes["condition"] == focus, "seed"].min()))
    except RecordError:
        return made
    return [*made, save(interest_map(run), directory / "interest_map.png"),
            save(outcomes_reached(run), directory / "outcomes_reached.png")]


def procedure_figures(episodes: pd.DataFrame, order: list[str], spaces: list[str], directory: Path) -> list[Path]:
    """The figures of a learner of sequences (episodes with ``length`` and procedure columns): the task hierarchy
    of every condition whose procedures produced a goal's type, sequence lengths and strategies per goal space."""
    made = []
    used = episodes[episodes["procedure_a"].fillna("") != ""]
    for condition in [c for c in order if c in set(used["condition"])]:
        made.append(save(task_hierarchy(episodes, condition, spaces), directory / f"hierarchy_{slug(condition)}.png"))
    made.append(save(sequence_lengths(episodes, order, spaces), directory / "sequence_lengths.png"))
    made.append(save(strategies_per_space(episodes, order, spaces), directory / "strategies_per_space.png"))
    return made
