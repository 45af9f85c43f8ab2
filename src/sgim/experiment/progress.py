"""A rich progress bar for sweeps: runs done / total with an ETA, and the movements of running runs."""

from __future__ import annotations

import queue as queue_module
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn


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
        if self.running:
            moved = sum(self.running.values())
            text = f"running {len(self.running)}: {moved:,} / {len(self.running) * self.movements:,} movements"
        else:
            text = ""
        self._bar.update(self._task, running=text)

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
