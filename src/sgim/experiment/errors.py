"""How a sweep ends early: its output directory cannot be written, or the user pressed Ctrl-C; and
``SpecError``, the error of an invalid experiment (re-exported by ``sgim.experiment.spec``).

Both messages say how many runs are complete and kept, and that the same command resumes (finished runs
are reused, checkpointed runs continue where they stopped). Both survive pickling, like every sgim error.
"""

from __future__ import annotations


class SpecError(ValueError):
    """An experiment specification is invalid; the message names the field, the value and what is accepted."""


class OutputError(ValueError):
    """The output directory cannot be created or written (a file in the way, no permission, a full disk)."""


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep: the finished runs are kept; ``str()`` says how many and how to resume."""

    def __init__(self, out: str, kept: int, total: int, checkpoints: bool = False):
        super().__init__(out, kept, total, checkpoints)
        self.out, self.kept, self.total, self.checkpoints = out, kept, total, checkpoints

    def __str__(self) -> str:
        return f"interrupted: {kept_text(self.kept, self.total, self.out, self.checkpoints)}"


def kept_text(kept: int, total: int, out: str, checkpoints: bool = False) -> str:
    """'3 of 12 runs are complete and kept in OUT; the same command runs the other 9' (resume advice)."""
    if kept == total:
        return f"all {total} runs are complete and kept in {out}"
    resume = "; running runs resume from their last checkpoint" if checkpoints else ""
    return (f"{kept} of {total} runs are complete and kept in {out}; run the same command to resume (it "
            f"reuses them and runs the other {total - kept}{resume})")


class RunFailed(RuntimeError):
    """A run ended its process: a worker died (a segfault, the OOM killer) or the environment's or a teacher's
    code called ``sys.exit()``; the message names the environment and says what was kept."""
