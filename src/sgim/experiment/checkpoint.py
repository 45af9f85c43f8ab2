"""Checkpoint files of a running run: ``<stem>.npz`` (arrays, no pickle) and ``<stem>.json`` (the rest).

The JSON is written last and names the npz's SHA-256, so a checkpoint is used only when both files are
complete and belong together; the run hash ties it to the experiment that made it.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from ..learner import SGIMACTS
from ..storage import atomic_write


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def save(stem: Path, run_hash: str, learner: SGIMACTS, evaluations: list[dict[str, Any]]) -> None:
    """Write the learner's state and the evaluations so far."""
    arrays, meta = learner.state()
    npz = stem.with_suffix(".npz")

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as handle:
            np.savez(handle, **arrays)

    atomic_write(npz, write)
    text = json.dumps({"run_hash": run_hash, "npz_sha256": _digest(npz), "learner": meta,
                       "evaluations": evaluations})
    atomic_write(stem.with_suffix(".json"), lambda tmp: tmp.write_text(text))


def resume(stem: Path, run_hash: str, env: Any, teachers: list, config) -> tuple[SGIMACTS | None, list]:
    """The learner and evaluations saved at ``stem``, or (None, []) when there is no usable checkpoint."""
    try:
        saved = json.loads(stem.with_suffix(".json").read_text())
        npz = stem.with_suffix(".npz")
        if saved.get("run_hash") != run_hash or saved.get("npz_sha256") != _digest(npz):
            return None, []
        with np.load(npz, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
    except (OSError, ValueError, KeyError):
        return None, []
    learner = SGIMACTS(env, teachers, config, seed=0)
    return learner.restore(arrays, saved["learner"]), saved["evaluations"]


def discard(stem: Path) -> None:
    """Remove a run's checkpoint once its records are written."""
    for suffix in (".json", ".npz"):
        with contextlib.suppress(FileNotFoundError):
            stem.with_suffix(suffix).unlink()
