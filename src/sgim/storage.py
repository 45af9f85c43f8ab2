"""Files written so that a killed process never leaves half of one, and Parquet read with one error type.

Every file sgim writes (records, manifests, checkpoints, demonstration logs, figures' data) goes through
``atomic_write``; every Parquet file it reads goes through ``read_parquet``, which names the file in the error.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import pyarrow as pa


def atomic_write(path: Path, write) -> None:
    """Call ``write(tmp_path)``, then fsync and rename the file to ``path`` (same directory)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    while True:                 # os.open applies the umask (tempfile.mkstemp would make the file 0600)
        tmp = path.parent / f".{path.name}.{secrets.token_hex(4)}.tmp"
        try:
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
            break
        except FileExistsError:
            continue
    try:
        write(Path(tmp))
        with open(tmp, "rb") as handle:
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    with contextlib.suppress(OSError):
        dir_fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)


def read_parquet(path: Path, error: type[Exception] = ValueError, missing: str = "missing") -> pa.Table:
    """The Parquet table at ``path``; ``error`` naming the file (``missing``: what to say when it does not
    exist) when it cannot be read."""
    import pyarrow as pa  # here, not at import: `import sgim` stays light
    import pyarrow.parquet as pq

    try:   # one thread: a record is small, and Arrow's thread pools can abort the process at exit (SIGABRT)
        return pq.read_table(path, use_threads=False, pre_buffer=False)
    except FileNotFoundError:
        raise error(f"{path}: {missing}") from None
    except (pa.ArrowException, OSError) as exc:
        raise error(f"{path}: not a readable Parquet file ({exc})") from None
