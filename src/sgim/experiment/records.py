"""Records on disk: four Parquet files per (condition, seed) (``KINDS``), plus a manifest.

Layout of an output directory::

    manifest.json                                   experiment, package version, seeds, start/end times
    runs/<condition>/seed-0003.episodes.parquet     learner.history of one run
    runs/<condition>/seed-0003.evaluations.parquet  errors at 0, eval_every, ... movements
    runs/<condition>/seed-0003.regions.parquet      the final partition's leaves (sgim.snapshot.regions)
    runs/<condition>/seed-0003.outcomes.parquet     every outcome reached (sgim.snapshot.outcomes)
    checkpoints/...                                 learner states of unfinished runs (--checkpoint-every)

Files are written under a temporary name in the same directory, flushed, fsynced and renamed, so a killed
process never leaves a partial file under a record's name; they are created with the user's umask (0644
under umask 022), like the report and figures. Each file carries its run's identity (condition,
seed, the experiment's run hash, the environment's library versions and its row count) in the Parquet
key-value metadata; a record is reused
only if it reads back completely and that identity matches.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from ..storage import atomic_write, read_parquet
from ..version import __version__

META_KEY = b"sgim"
KINDS = ("episodes", "evaluations", "regions", "outcomes")


class RecordError(ValueError):
    """A record file is missing, corrupt, foreign or from another experiment; the message names the file."""


def slug(condition: str) -> str:
    """A file-system-safe folder name for a condition ('mimic:placer' → 'mimic-placer')."""
    return re.sub(r"[^A-Za-z0-9_.+-]", "-", condition)


@dataclass(frozen=True)
class RunKey:
    """One run of a sweep."""

    condition: str
    seed: int

    def path(self, out: Path, kind: str) -> Path:
        """Where the run's ``kind`` record lives."""
        return out / "runs" / slug(self.condition) / f"seed-{self.seed:04d}.{kind}.parquet"

    def checkpoint(self, out: Path) -> Path:
        """Stem of the run's checkpoint files."""
        return out / "checkpoints" / slug(self.condition) / f"seed-{self.seed:04d}"


def write_record(path: Path, frame: pd.DataFrame, identity: dict[str, Any]) -> None:
    """Write a DataFrame as Parquet with the run's identity in the metadata, atomically."""
    table = pa.Table.from_pandas(frame, preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta[META_KEY] = json.dumps({**identity, "rows": len(frame)}).encode()
    table = table.replace_schema_metadata(meta)
    atomic_write(path, lambda tmp: pq.write_table(table, tmp))


def read_record(path: Path, expected: dict[str, Any] | None = None) -> pd.DataFrame:
    """Read a record completely; ``RecordError`` naming the file if it is unreadable, foreign or mismatched."""
    return _read_table(path, expected).to_pandas()


def _read_table(path: Path, expected: dict[str, Any] | None = None) -> pa.Table:
    """``read_record`` before the conversion to pandas."""
    table = read_parquet(path, RecordError)
    raw = (table.schema.metadata or {}).get(META_KEY)
    if raw is None:
        raise RecordError(f"{path}: a Parquet file, but not an sgim record (no sgim metadata)")
    try:
        identity = json.loads(raw)
    except ValueError:
        raise RecordError(f"{path}: corrupt sgim metadata") from None
    if identity.get("rows") != table.num_rows:
        raise RecordError(f"{path}: holds {table.num_rows} rows, its metadata says {identity.get('rows')}")
    if expected is not None:
        for key, value in expected.items():
            if identity.get(key) != value:
                raise RecordError(f"{path}: {key} is {identity.get(key)!r}, expected {value!r}")
    return table


def complete(out: Path, key: RunKey, run_hash: str, evaluation_points: list[int]) -> bool:
    """Whether every record of a run (``KINDS``) exists, reads back whole, belongs to this experiment, and the
    evaluations hold every evaluation point."""
    expected = {"condition": key.condition, "seed": key.seed, "run_hash": run_hash}
    try:
        evaluations = read_record(key.path(out, "evaluations"), expected)
        for kind in KINDS[2:]:
            read_record(key.path(out, kind), expected)
        read_record(key.path(out, "episodes"), expected)
    except RecordError:
        return False
    return evaluations["movements"].tolist() == list(evaluation_points)


# -- manifest ---------------------------------------------------------------------------------------------

def now() -> str:
    """UTC time stamp."""
    return datetime.now(UTC).isoformat(timespec="seconds")


def read_manifest(out: Path) -> dict[str, Any] | None:
    """The manifest of an output directory, or None when there is none."""
    path = out / "manifest.json"
    if not path.exists():
        return None
    try:
        return json.loads(path.read_text())
    except ValueError as exc:
        raise RecordError(f"{path}: not valid JSON ({exc})") from None


def write_manifest(out: Path, manifest: dict[str, Any]) -> None:
    """Write the manifest atomically."""
    text = json.dumps(manifest, indent=2, sort_keys=True) + "\n"
    atomic_write(out / "manifest.json", lambda tmp: tmp.write_text(text))


def environment_versions(env: Any) -> dict[str, str]:
    """``env.versions()`` when the environment names the software its outcomes depend on (e.g. a physics
    engine whose integrator changes between versions), else {}."""
    versions = getattr(env, "versions", None)
    return {str(k): str(v) for k, v in versions().items()} if callable(versions) else {}


def new_manifest(settings: dict[str, Any], conditions: list, seeds: list[int],
                 versions: dict[str, str] | None = None) -> dict[str, Any]:
    """A manifest for a sweep that starts now (``versions``: the environment's, see ``environment_versions``)."""
    return {"sgim_version": __version__, "settings": settings, "conditions": list(conditions),
            "seeds": list(seeds), "started": now(), "finished": None, "versions": dict(versions or {})}


def difference(old: dict[str, Any], new: dict[str, Any], prefix: str = "") -> list[str]:
    """Human-readable differences between two settings dicts ('learner.nb_actions: 10 → 20')."""
    out = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key), new.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            out += difference(a, b, f"{prefix}{key}.")
        elif a != b:
            out.append(f"{prefix}{key}: {a!r} → {b!r}")
    return out


def load_runs(out: str | Path, kind: str, keys: list[RunKey] | None = None) -> pd.DataFrame:
    """The ``kind`` records of ``keys`` (default: every one under ``out/runs``) concatenated; ``RecordError``
    naming a bad or missing file."""
    out = Path(out)
    files = [key.path(out, kind) for key in keys] if keys is not None else sorted(
        (out / "runs").glob(f"*/seed-*.{kind}.parquet"))
    if not files:
        raise RecordError(f"{out}: no {kind} records under {out / 'runs'}")
    tables = [_read_table(path) for path in files]      # one conversion to pandas: half the CPU of one per file
    try:
        return pa.concat_tables(tables, promote_options="permissive").to_pandas()
    except pa.ArrowException as exc:
        raise RecordError(f"{out}: the {kind} records have columns of incompatible types ({exc})") from None
