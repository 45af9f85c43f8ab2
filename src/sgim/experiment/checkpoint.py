"""Checkpoint files of a running run: ``<stem>.npz`` (arrays, no pickle) and ``<stem>.json`` (the rest).

The JSON is written last; it names the run hash and the npz's SHA-256, and holds the SHA-256 of its own
content (``json_sha256``, of the rest as ``json.dumps`` writes it). A checkpoint is used
only when both files are complete, unchanged, belong together and to this experiment, and the learner
restores from them; a damaged one is deleted, and the run starts afresh (its records are then those of an
uninterrupted run all the same).
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
from pathlib import Path
from typing import Any

import numpy as np

from ..learner import SGIMACTS
from ..storage import atomic_write

JSON_KEY = "json_sha256"


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def save(stem: Path, run_hash: str, learner: SGIMACTS, evaluations: list[dict[str, Any]]) -> None:
    """Write the learner's state and the evaluations so far."""
    arrays, meta = learner.state()
    npz = stem.with_suffix(".npz")

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as handle:
            np.savez(handle, **arrays)

    atomic_write(npz, write)
    body = {"run_hash": run_hash, "npz_sha256": _digest(npz.read_bytes()), "learner": meta,
            "evaluations": evaluations}
    text = json.dumps({**body, JSON_KEY: _json_digest(body)})
    atomic_write(stem.with_suffix(".json"), lambda tmp: tmp.write_text(text))


def _json_digest(body: dict[str, Any]) -> str:
    """The SHA-256 of a checkpoint's JSON content (JSON values dump back to the same text once parsed, in the
    same order: the evaluations' columns keep theirs)."""
    return _digest(json.dumps(body).encode())


class Damaged(ValueError):
    """A checkpoint that is incomplete, changed or inconsistent."""


def _load(stem: Path, run_hash: str) -> tuple[dict[str, np.ndarray], dict[str, Any]] | None:
    """The arrays and JSON of a checkpoint that is whole and this run's; None when there is none or it is
    another run's; ``Damaged`` when it is not whole."""
    try:
        raw = stem.with_suffix(".json").read_bytes()
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise Damaged(str(exc)) from None
    try:
        saved = json.loads(raw)
        npz = stem.with_suffix(".npz").read_bytes()
    except (OSError, ValueError, RecursionError) as exc:
        raise Damaged(str(exc)) from None
    if not isinstance(saved, dict) or saved.pop(JSON_KEY, None) != _json_digest(saved):
        raise Damaged("checksum")
    if saved.get("run_hash") != run_hash:
        return None
    if saved.get("npz_sha256") != _digest(npz):
        raise Damaged("npz checksum")
    try:
        with np.load(io.BytesIO(npz), allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
    except (OSError, ValueError, KeyError, EOFError) as exc:
        raise Damaged(str(exc)) from None
    return arrays, saved


def resume(stem: Path, run_hash: str, env: Any, teachers: list, config) -> tuple[SGIMACTS | None, list]:
    """The learner and evaluations saved at ``stem``, or (None, []) when there is no usable checkpoint (a
    damaged one is deleted; another run's is left alone)."""
    try:
        loaded = _load(stem, run_hash)
        if loaded is None:
            return None, []
        arrays, saved = loaded
        evaluations = saved["evaluations"]
        if not isinstance(evaluations, list) or not evaluations or \
                not all(isinstance(row, dict) and isinstance(row.get("movements"), int) for row in evaluations):
            raise Damaged("evaluations")
        learner = SGIMACTS(env, teachers, config, seed=0)
        return learner.restore(arrays, saved["learner"]), evaluations
    except (ValueError, KeyError, TypeError, IndexError, AttributeError):      # a state this learner cannot take
        discard(stem)
        return None, []


def discard(stem: Path) -> None:
    """Remove a run's checkpoint once its records are written."""
    for suffix in (".json", ".npz"):
        with contextlib.suppress(FileNotFoundError):
            stem.with_suffix(suffix).unlink()
