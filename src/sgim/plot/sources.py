"""Where a figure's data comes from: a live learner, or one run's records on disk (``load_run``)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .. import snapshot
from ..experiment.records import KINDS, RecordError, RunKey, read_manifest, read_seal, read_sealed, sealed_key, slug
from ..exploration import COLUMN_PREFIX, Grid, grids


@dataclass
class Run:
    """One run's tables: its ``episodes`` (learner.history), ``evaluations`` (None for a live learner),
    ``regions`` and ``outcomes`` (``sgim.snapshot``), the exploration ``grids`` (None when unknown) and the
    box ``(low, high)`` of each outcome space."""

    condition: str
    seed: int
    episodes: pd.DataFrame
    evaluations: pd.DataFrame | None
    regions: pd.DataFrame
    outcomes: pd.DataFrame
    grids: dict[str, Grid] | None
    boxes: dict[str, tuple[np.ndarray, np.ndarray]]

    @property
    def label(self) -> str:
        """'sgim-acts, seed 3'."""
        return f"{self.condition}, seed {self.seed}"


def from_learner(learner: Any) -> Run:
    """The tables of a live learner (nothing is copied into the learner; it can keep running)."""
    spaces = learner.env.outcome_spaces
    return Run(learner.condition, learner.seed_label, learner.history, None, snapshot.regions(learner),
               snapshot.outcomes(learner), grids(learner.env.env),
               {name: (space.low, space.high) for name, space in spaces.items()})


def as_run(source: Any) -> Run:
    """A ``Run`` from a ``Run`` or a learner (anything with ``mapping`` and ``memory``)."""
    if isinstance(source, Run):
        return source
    if hasattr(source, "mapping") and hasattr(source, "memory"):
        return from_learner(source)
    raise TypeError(f"expected a sgim learner or a sgim.plot.Run (see sgim.plot.load_run), got "
                    f"{type(source).__name__}")


def _boxes(regions: pd.DataFrame) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each space's box: the hull of its leaves (the leaves of a tree tile its root, the space's box)."""
    boxes = {}
    for name, part in regions.groupby("space", sort=False):
        low = part.filter(like="low_").min().dropna().to_numpy()
        boxes[name] = (low, part.filter(like="high_").max().to_numpy()[: low.size])
    return boxes


def _locate(path: Path, condition: str | None, seed: int | None) -> tuple[Path, RunKey]:
    """(sweep directory, run) named by a sweep directory (+ condition/seed), a run's stem or one of its files."""
    name = path.name
    for kind in KINDS:
        name = name.removesuffix(f".{kind}.parquet")
    if name.startswith("seed-") and name[5:].isdigit():     # the folder's name stands for the condition here
        return path.parent.parent.parent, RunKey(path.parent.name, int(name[5:]))
    if not path.is_dir():
        raise RecordError(f"{path}: neither a sweep directory nor a run's record (runs/<condition>/seed-NNNN)")
    runs = sorted((path / "runs").glob("*/seed-*.episodes.parquet"))
    if not runs:
        raise RecordError(f"{path}: no episodes records under {path / 'runs'}")
    if condition is None:
        slugs = {p.parent.name for p in runs}
        condition = "sgim-acts" if "sgim-acts" in slugs else runs[0].parent.name
    chosen = [p for p in runs if p.parent.name == slug(condition)
              and (seed is None or p.name == f"seed-{seed:04d}.episodes.parquet")]
    if not chosen:
        raise RecordError(f"{path}: no run of condition {condition!r}" + (f" with seed {seed}" if seed is not None
                                                                           else ""))
    return _locate(chosen[0], None, None)


def load_run(path: str | Path, condition: str | None = None, seed: int | None = None) -> Run:
    """One run's records: ``path`` is a run's stem or record file (``runs/<condition>/seed-0003...``) or a sweep
    directory, then the run of ``condition`` (default: sgim-acts if present) and ``seed`` (default: the lowest).

    ``RecordError`` names a missing, unreadable or unsealed file, or one whose checksum is not its seal's."""
    sweep, located = _locate(Path(path), condition, seed)
    key = sealed_key(sweep, located.seal(sweep))         # the run's own name, and every file checked against it
    seal = read_seal(sweep, key)
    tables = {kind: read_sealed(sweep, key, kind, seal).to_pandas(use_threads=False) for kind in KINDS}
    episodes = tables["episodes"]
    condition = key.condition
    return Run(condition, key.seed, episodes, tables["evaluations"], tables["regions"], tables["outcomes"],
               manifest_grids(sweep), _boxes(tables["regions"]))


def explored_over_time(run: Run, points: int = 20) -> pd.DataFrame:
    """Evaluations-like rows (``movements``, ``explored_<space>``) at ``points`` + 1 times from 0 to the last
    movement, computed from the outcomes with ``Grid.share`` (as the evaluations records are)."""
    if run.grids is None:
        raise ValueError("the exploration grids of this run are unknown")
    last = int(run.outcomes["movement"].max()) if len(run.outcomes) else 0
    times = np.unique(np.linspace(0, last, points + 1).round().astype(np.int64))
    frame = pd.DataFrame({"condition": run.condition, "seed": run.seed, "movements": times})
    for name, grid in run.grids.items():
        part = run.outcomes[run.outcomes["space"] == name]
        values, movement = part.filter(like="value_").to_numpy(), part["movement"].to_numpy()
        frame[COLUMN_PREFIX + name] = [grid.share(values[movement <= t]) for t in times]
    return frame


def grids_text(described: dict[str, Grid] | None, names: list[str]) -> str:
    """'throw: 30×30 cells, place: 100 cells' for ``names`` (or a pointer to sgim.exploration when unknown)."""
    if not described or not set(names) <= set(described):
        return "grid: see sgim.exploration"
    return ", ".join(f"{name}: {'×'.join(map(str, described[name].cells))} cells" for name in names)


def manifest_grids(out: Path) -> dict[str, Grid] | None:
    """The exploration grids a sweep's manifest records, if any."""
    try:
        described = (read_manifest(out) or {}).get("exploration_grids")
    except RecordError:
        return None
    return snapshot.grid_from_description(described) if described else None


def run_directory(path: str | Path, run: Run) -> Path:
    """Where ``sgim show`` puts a run's figures by default: ``<sweep>/figures/<condition>-seed-NNNN``."""
    sweep, _ = _locate(Path(path), run.condition, run.seed)
    return sweep / "figures" / f"{slug(run.condition)}-seed-{run.seed:04d}"
