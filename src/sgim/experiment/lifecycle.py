"""The processes of a sweep: its output directory's lock, its workers' lives, and how they end.

- ``output_lock(out)`` holds ``out/.lock`` (``flock``) for the whole sweep or teaching run, with the holder's
  process id written in it. The kernel releases an ``flock`` when the last descriptor of it closes, so a
  lock whose holder is gone (killed, even with ``kill -9``) is free again. Forked children would keep it
  (they share the descriptor): every process forked while a lock is held has its copy replaced by
  ``/dev/null`` at once, so no worker, manager or process an environment forks ever holds it.
- ``worker_init(parent)`` runs first in every pool worker and in the progress manager: Ctrl-C is for the
  sweep's own process (which stops them), and the worker dies with its parent (``PR_SET_PDEATHSIG`` on
  Linux, elsewhere a thread watching ``os.getppid()``), so killing ``sgim`` alone leaves nothing behind.
- ``terminate_as_interrupt()``: SIGTERM does what Ctrl-C does (the finished runs are kept and counted).
- ``death(processes)``: what killed a worker (a segfault, the OOM killer's SIGKILL), for the one-line error.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import fcntl
import os
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any

from .spec import SpecError

PR_SET_PDEATHSIG = 1            # linux/prctl.h
WATCH_SECONDS = 0.5             # where PR_SET_PDEATHSIG is missing: how often a worker checks its parent
_HELD: set[int] = set()         # descriptors of the locks this process holds


def _drop_locks_in_child() -> None:
    """After a fork: point each inherited lock descriptor at /dev/null (the parent's lock stays its own)."""
    if not _HELD:
        return
    null = os.open(os.devnull, os.O_RDWR)
    try:
        for fd in _HELD:
            with contextlib.suppress(OSError):
                os.dup2(null, fd, inheritable=False)
    finally:
        os.close(null)
    _HELD.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_drop_locks_in_child)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@contextlib.contextmanager
def output_lock(out: Path, what: str = "sweep"):
    """Hold ``out/.lock`` while the block runs; ``SpecError`` naming the holder when another process has it."""
    path = out / ".lock"
    with open(path, "a+") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read(40).strip()
            pid = int(holder) if holder.isdigit() else None
            if pid is not None and not _alive(pid):          # only an orphan of an older sgim can do this
                raise SpecError(f"{out} is locked by a process left behind by the {what} {pid}, which is gone "
                                f"(fuser {path} names it): stop it, then run the same command") from None
            who = f" (process {pid})" if pid is not None else ""
            raise SpecError(f"{out} is being written by another {what}{who} (its lock {path} is held); wait "
                            f"for it to finish, or choose another --out") from None
        _HELD.add(handle.fileno())
        try:
            handle.seek(0)
            handle.truncate()
            handle.write(f"{os.getpid()}\n")
            handle.flush()
            yield
        finally:
            _HELD.discard(handle.fileno())
            fcntl.flock(handle, fcntl.LOCK_UN)


def _die_with(parent: int) -> None:
    """Make this process end when ``parent`` does."""
    libc = ctypes.util.find_library("c") if sys.platform.startswith("linux") else None
    if libc is not None:
        with contextlib.suppress(OSError, AttributeError):
            if ctypes.CDLL(libc, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
                if os.getppid() != parent:          # the parent died before the call: nobody will signal us
                    os._exit(1)
                return

    def watch() -> None:
        while os.getppid() == parent:
            threading.Event().wait(WATCH_SECONDS)
        os._exit(1)

    threading.Thread(target=watch, name="sgim-parent-watch", daemon=True).start()


def worker_init(parent: int) -> None:
    """First thing in a pool worker (and the progress manager): ignore Ctrl-C, end quietly on SIGTERM (not
    with the sweep's handler, inherited through fork); die with ``parent``."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _die_with(parent)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C would be."""


@contextlib.contextmanager
def terminate_as_interrupt():
    """Within the block (in the main thread), SIGTERM raises ``Terminated``, a ``KeyboardInterrupt``."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def terminate(signum: int, frame: Any) -> None:
        raise Terminated()

    previous = signal.signal(signal.SIGTERM, terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def exit_codes(processes: list, seconds: float = 5.0) -> list[int | None]:
    """The exit codes of a broken pool's workers, waiting up to ``seconds`` in all for each to be known. One
    ``join`` is not enough: the pool's own thread reaps the same workers, and the ``join`` that loses that race
    returns with no code (``waitpid`` finds no child), so a segfault was reported as the SIGTERM the pool
    sent the others."""
    deadline = time.monotonic() + seconds
    for process in processes:
        while process.exitcode is None and (left := deadline - time.monotonic()) > 0:
            process.join(left)
    return [process.exitcode for process in processes]


def death(exitcodes: list[int | None]) -> str:
    """How a pool's workers ended, for a message ('killed by SIGSEGV'): the first that did not end by the
    SIGTERM the broken pool sends to the others."""
    ended = [code for code in exitcodes if code not in (None, 0)]
    if not ended:
        return "ended"
    first = next((code for code in ended if code != -signal.SIGTERM), ended[0])
    if first < 0:
        name = signal.Signals(-first).name if -first in signal.valid_signals() else f"signal {-first}"
        hint = " (out of memory?)" if -first == signal.SIGKILL else ""
        return f"was killed by {name}{hint}"
    return f"exited with status {first}"
