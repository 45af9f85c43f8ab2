"""Records on disk: four Parquet files per (condition, seed) (``KINDS``) and their seal, plus a manifest.

Layout of an output directory::

    manifest.json                                   experiment, package version, seeds, start/end times
    runs/<condition>/seed-0003.episodes.parquet     learner.history of one run
    runs/<condition>/seed-0003.evaluations.parquet  errors at 0, eval_every, ... movements
    runs/<condition>/seed-0003.regions.parquet      the final partition's leaves (sgim.snapshot.regions)
    runs/<condition>/seed-0003.outcomes.parquet     every outcome reached (sgim.snapshot.outcomes)
    runs/<condition>/seed-0003.seal.json            the run's identity and the SHA-256 of each of its four files
    checkpoints/...                                 learner states of unfinished runs (--checkpoint-every)

``<condition>`` is ``slug(condition)``: the name itself when it is plain ASCII (``:`` becomes ``-``), else
an ASCII rendering plus a hash of the name, so that names differing in any character get different folders
(``sgim.experiment.spec`` refuses two conditions whose folders would still coincide, ignoring case).

Files are written under a temporary name in the same directory, flushed, fsynced and renamed, so a killed
process never leaves a partial file under a record's name; they are created with the user's umask (0644
under umask 022), like the report and figures. Each file carries its run's identity (condition,
seed, the experiment's run hash, the environment's library versions and its row count) in the Parquet
key-value metadata, and the run's seal, written after its four files, holds their SHA-256: a record is
reused or reported only if its bytes have that checksum, it reads back completely and its identity is the
run's (a flipped bit, a truncated file, another run's or another kind's file copied over it are all refused).
"""

from __future__ import annotations

import hashlib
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


PLAIN = re.compile(r"[A-Za-z0-9_+-][A-Za-z0-9_.+:-]{0,79}")


def slug(condition: str) -> str:
    """A file-system-safe folder name for a condition: 'mimic:placer' → 'mimic-placer'; any other name
    (another character, empty, a leading dot, over 80 characters) → its ASCII part and 10 hex digits of its
    SHA-256 ('a b' → 'a-b-c0f1…'), so that two names never share a folder unless both are plain."""
    if PLAIN.fullmatch(condition):
        return condition.replace(":", "-")
    readable = re.sub(r"[^A-Za-z0-9_.+-]+", "-", condition).strip("-.")[:40]
    digest = hashlib.sha256(condition.encode("utf-8", "surrogatepass")).hexdigest()[:10]
    return f"{readable}-{digest}" if readable else digest


@dataclass(frozen=True)
class RunKey:
    """One run of a sweep."""

    condition: str
    seed: int

    def path(self, out: Path, kind: str) -> Path:
        """Where the run's ``kind`` record lives."""
        return out / "runs" / slug(self.condition) / f"seed-{self.seed:04d}.{kind}.parquet"

    def seal(self, out: Path) -> Path:
        """Where the run's seal (identity and checksums of its records) lives."""
        return out / "runs" / slug(self.condition) / f"seed-{self.seed:04d}.seal.json"

    def checkpoint(self, out: Path) -> Path:
        """Stem of the run's checkpoint files."""
        return out / "checkpoints" / slug(self.condition) / f"seed-{self.seed:04d}"


def write_record(path: Path, frame: pd.DataFrame, identity: dict[str, Any]) -> str:
    """Write a DataFrame as Parquet with the run's identity in the metadata, atomically; return the file's
    SHA-256."""
    table = pa.Table.from_pandas(frame, preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta[META_KEY] = json.dumps({**identity, "rows": len(frame)}).encode()
    table = table.replace_schema_metadata(meta)
    digest = []

    def write(tmp: Path) -> None:
        pq.write_table(table, tmp)
        digest.append(hashlib.sha256(tmp.read_bytes()).hexdigest())     # what is on disk, before the rename

    atomic_write(path, write)
    return digest[0]


def write_seal(key: RunKey, out: Path, identity: dict[str, Any], digests: dict[str, str]) -> None:
    """Write a run's seal: its identity and the SHA-256 of each of its record files (after those files), and
    the SHA-256 of that content."""
    body = {**identity, "files": digests}
    text = json.dumps({**body, SEAL_KEY: _seal_digest(body)}, indent=1, sort_keys=True) + "\n"
    atomic_write(key.seal(out), lambda tmp: tmp.write_text(text))


SEAL_KEY = "seal_sha256"


def _seal_digest(body: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()


def read_seal(out: Path, key: RunKey, run_hash: str | None = None) -> dict[str, Any]:
    """A run's seal, checked against the run; ``RecordError`` naming the file otherwise."""
    path = key.seal(out)
    again = "; run the sweep's command again to recompute the run"
    try:
        seal = json.loads(path.read_bytes())
    except FileNotFoundError:
        raise RecordError(f"{path}: missing (the run's records are unsealed){again}") from None
    except (ValueError, OSError) as exc:
        raise RecordError(f"{path}: not a readable seal ({exc}){again}") from None
    if not isinstance(seal, dict) or seal.pop(SEAL_KEY, None) != _seal_digest(seal):
        raise RecordError(f"{path}: its checksum does not match its content (the file was changed or damaged)"
                          f"{again}")
    files = seal.get("files")
    if not isinstance(files, dict) or set(files) != set(KINDS) or not all(isinstance(v, str) for v in files.values()):
        raise RecordError(f"{path}: not an sgim seal{again}")
    if seal.get("condition") != key.condition or seal.get("seed") != key.seed:
        raise RecordError(f"{path}: the seal of condition {seal.get('condition')!r} seed {seal.get('seed')!r}, not "
                          f"of {key.condition!r} seed {key.seed}{again}")
    if run_hash is not None and seal.get("run_hash") != run_hash:
        raise RecordError(f"{path}: records of another experiment (run hash {seal.get('run_hash')!r}){again}")
    return seal


def _sealed_bytes(out: Path, key: RunKey, kind: str, seal: dict[str, Any]) -> bytes:
    """The bytes of a record file, checked against the run's seal."""
    path = key.path(out, kind)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise RecordError(f"{path}: missing; run the sweep's command again to recompute the run") from None
    except OSError as exc:
        raise RecordError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    if hashlib.sha256(data).hexdigest() != seal["files"][kind]:
        raise RecordError(f"{path}: its checksum is not the one its seal {key.seal(out).name} records (the file "
                          f"was changed or damaged); run the sweep's command again to recompute the run")
    return data


def read_sealed(out: Path, key: RunKey, kind: str, seal: dict[str, Any]) -> pa.Table:
    """One record of a run, its bytes checked against the seal and its metadata against the run."""
    path = key.path(out, kind)
    data = _sealed_bytes(out, key, kind, seal)
    expected = {"condition": key.condition, "seed": key.seed, "run_hash": seal.get("run_hash"), "kind": kind}
    return _read_table(path, expected, data)


def read_record(path: Path, expected: dict[str, Any] | None = None) -> pd.DataFrame:
    """Read a record completely; ``RecordError`` naming the file if it is unreadable, foreign or mismatched."""
    return _to_pandas(path, _read_table(path, expected))


def _to_pandas(path: Path, table: pa.Table) -> pd.DataFrame:
    try:
        return table.to_pandas(use_threads=False)
    except (pa.ArrowException, ValueError, TypeError) as exc:      # a column pandas cannot hold
        raise RecordError(f"{path}: cannot be converted to a table ({exc})") from None


def _read_table(path: Path, expected: dict[str, Any] | None = None, data: bytes | None = None) -> pa.Table:
    """``read_record`` before the conversion to pandas (from ``data``, the file's bytes, when given)."""
    if data is None:
        table = read_parquet(path, RecordError)
    else:
        try:
            table = pq.read_table(pa.BufferReader(data), use_threads=False, pre_buffer=False)
        except (pa.ArrowException, OSError, ValueError) as exc:
            raise RecordError(f"{path}: not a readable Parquet file ({exc})") from None
    raw = (table.schema.metadata or {}).get(META_KEY)
    if raw is None:
        raise RecordError(f"{path}: a Parquet file, but not an sgim record (no sgim metadata)")
    try:
        identity = json.loads(raw)
    except ValueError:
        raise RecordError(f"{path}: corrupt sgim metadata") from None
    if not isinstance(identity, dict):
        raise RecordError(f"{path}: corrupt sgim metadata")
    if identity.get("rows") != table.num_rows:
        raise RecordError(f"{path}: holds {table.num_rows} rows, its metadata says {identity.get('rows')}")
    if expected is not None:
        for key, value in expected.items():
            if identity.get(key) != value:
                raise RecordError(f"{path}: {key} is {identity.get(key)!r}, expected {value!r}")
    return table


def verify(out: Path, keys: list[RunKey]) -> None:
    """Check every record file of ``keys`` against its run's seal (no parsing); ``RecordError`` naming the first
    that does not match."""
    for key in keys:
        seal = read_seal(out, key)
        for kind in KINDS:
            _sealed_bytes(out, key, kind, seal)


def complete(out: Path, key: RunKey, run_hash: str, evaluation_points: list[int]) -> bool:
    """Whether a run is sealed for this experiment and every record (``KINDS``) has the seal's checksum, reads
    back whole, is the run's, and the evaluations hold exactly the evaluation points."""
    try:
        seal = read_seal(out, key, run_hash)
        tables = {kind: read_sealed(out, key, kind, seal) for kind in KINDS}
        movements = tables["evaluations"].column("movements").to_pylist()
    except (RecordError, KeyError):
        return False
    return movements == list(evaluation_points)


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
        manifest = json.loads(path.read_bytes())
    except ValueError as exc:
        raise RecordError(f"{path}: not valid JSON ({exc})") from None
    except RecursionError:
        raise RecordError(f"{path}: not an sgim manifest (nested too deeply)") from None
    problem = _manifest_problem(manifest)
    if problem:
        raise RecordError(f"{path}: not an sgim manifest ({problem}); remove it, or choose another directory")
    return manifest


MANIFEST_TYPES = {"sgim_version": str, "settings": dict, "conditions": list, "seeds": list, "started": str,
                  "finished": (str, type(None)), "versions": dict, "strategies": dict, "exploration_grids": dict}


def _manifest_problem(manifest: Any) -> str | None:
    """What makes a parsed manifest unusable (None: nothing)."""
    if not isinstance(manifest, dict):
        return f"a JSON {type(manifest).__name__}, expected an object"
    for key, kind in MANIFEST_TYPES.items():
        if key in manifest and not isinstance(manifest[key], kind):
            return f"{key} is a {type(manifest[key]).__name__}"
    seeds = manifest.get("seeds", [])
    if not all(type(s) is int and s >= 0 for s in seeds):
        return "seeds are not all integers >= 0"
    if not all(isinstance(c, str) or (isinstance(c, dict) and isinstance(c.get("name"), str))
               for c in manifest.get("conditions", [])):
        return "conditions are not all names"
    for key in ("settings", "versions", "strategies"):
        if key in manifest and any(not isinstance(k, str) for k in manifest[key]):
            return f"{key} has non-string keys"
    return None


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
    keys = keys if keys is not None else sealed_runs(out)
    if not keys:
        raise RecordError(f"{out}: no {kind} records under {out / 'runs'}")
    tables = [read_sealed(out, key, kind, read_seal(out, key)) for key in keys]
    try:                                        # one conversion to pandas: half the CPU of one per file
        table = pa.concat_tables(tables, promote_options="permissive")
    except pa.ArrowException as exc:
        raise RecordError(f"{out}: the {kind} records have columns of incompatible types ({exc})") from None
    return _to_pandas(out, table)


def sealed_runs(out: Path) -> list[RunKey]:
    """Every run whose seal lies under ``out/runs`` where its own run's seal belongs."""
    return [sealed_key(out, path) for path in sorted((out / "runs").glob("*/seed-*.seal.json"))]


def sealed_key(out: Path, path: Path) -> RunKey:
    """The run a seal file names (its condition may differ from its folder's name: see ``slug``); ``RecordError``
    when the seal is unreadable or not where that run's seal belongs."""
    try:
        seal = json.loads(path.read_bytes())
        key = RunKey(seal["condition"], seal["seed"])
    except FileNotFoundError:
        raise RecordError(f"{path}: missing (the run's records are unsealed); run the sweep's command again") from None
    except (ValueError, OSError, KeyError, TypeError):
        raise RecordError(f"{path}: not a readable seal; run the sweep's command again") from None
    if not isinstance(key.condition, str) or type(key.seed) is not int or key.seed < 0 or key.seal(out) != path:
        raise RecordError(f"{path}: a seal out of its place; run the sweep's command again")
    return key
