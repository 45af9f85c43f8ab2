"""A rich progress bar for sweeps: runs done / total with an ETA, and the movements of running runs.

Running runs report their movements every 500 movements or every second, whichever comes first (see
``runner.Reporter``), so a slow robot's sweep visibly moves.
"""

from __future__ import annotations

import queue as queue_module
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn


def running_text(running: dict[tuple[str, int], int], movements: int) -> str:
    """What the unfinished runs have done: '2 runs in progress: 2,500 of their 16,000 movements done'."""
    if not running:
        return ""
    n = len(running)
    return (f"{n} run{'s' if n > 1 else ''} in progress: {sum(running.values()):,} of "
            f"{'their' if n > 1 else 'its'} {n * movements:,} movements done")


class SweepProgress:
    """Context manager showing a sweep's progress on stderr (silent when ``enabled`` is False)."""

    def __init__(self, total: int, movements: int, enabled: bool = True):
        self.total, self.movements, self.enabled = total, movements, enabled
        self.running: dict[tuple[str, int], int] = {}
        self._bar = Progress(TextColumn("[bold]runs"), BarColumn(), MofNCompleteColumn(), TextColumn("ETA"),
                             TimeRemainingColumn(), TimeElapsedColumn(), TextColumn("{task.fields[running]}"),
                             console=Console(stderr=True), disable=not enabled, transient=False)
        self._task = self._bar.add_task("runs", total=total, running="")

    def __enter__(self) -> SweepProgress:
        self._bar.__enter__()
        return self

    def __exit__(self, *exc: Any) -> None:
        self._bar.__exit__(*exc)

    def _show(self) -> None:
        self._bar.update(self._task, running=running_text(self.running, self.movements))

    def drain(self, messages: Any) -> None:
        """Read ``(condition, seed, movements)`` messages from a queue (None: nothing to read)."""
        if messages is None:
            return
        while True:
            try:
                condition, seed, moved = messages.get_nowait()
            except (queue_module.Empty, EOFError, OSError):
                break
            self.running[(condition, seed)] = moved
        self._show()

    def finished(self, condition: str, seed: int) -> None:
        """A run's records are written."""
        self.running.pop((condition, seed), None)
        self._bar.advance(self._task)
        self._show()
