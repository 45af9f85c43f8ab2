"""The ``sgim`` command: ``reproduce`` the paper, ``run`` any experiment from TOML, ``report`` on records."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from .config import ConfigError
from .environment import ExecutionError
from .experiment.records import RecordError
from .experiment.spec import SpecError

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="SGIM-ACTS (Nguyen & Oudeyer 2012): reproduce the paper, run experiments, report on records.")

Jobs = Annotated[int | None, typer.Option("--jobs", "-j", min=1, help="Local worker processes (default: all cores).")]
Scheduler = Annotated[str | None, typer.Option(
    "--scheduler", metavar="ADDRESS", help="Run on a dask.distributed cluster, e.g. tcp://host:8786 (pip install "
                                           "'sgim[dask]'); records are identical to a local run.")]
Force = Annotated[bool, typer.Option("--force", help="Discard records of a different experiment in --out.")]
Checkpoint = Annotated[int, typer.Option("--checkpoint-every", min=0, metavar="N",
                                         help="Save each running run's learner state every N movements (0: never); "
                                              "a killed sweep then resumes runs where they stopped.")]
Quiet = Annotated[bool, typer.Option("--no-progress", help="Do not show the progress bar.")]


def parse_seeds(text: str) -> list[int]:
    """'20' → seeds 0…19; '0,3,5' → those seeds."""
    try:
        seeds = [int(part) for part in text.split(",") if part.strip()] if "," in text else list(range(int(text)))
    except ValueError:
        raise typer.BadParameter(f"{text!r}: expected a number of seeds (20) or a list (0,3,5)") from None
    if not seeds or min(seeds) < 0:
        raise typer.BadParameter(f"{text!r}: expected at least one seed, all >= 0")
    return seeds


def _fail(message: str, code: int) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


def _sweep_and_report(experiment, out: Path, jobs, scheduler, force, checkpoint_every, no_progress) -> None:
    from .experiment import build_report, sweep

    result = sweep(experiment, out, jobs=jobs, scheduler=scheduler, force=force, checkpoint_every=checkpoint_every,
                   show_progress=not no_progress and sys.stderr.isatty())
    typer.echo(f"{len(result.ran)} runs done, {len(result.reused)} reused, in {result.seconds:.1f} s")
    report = build_report(out)
    typer.echo(f"report: {report.path}")


@app.command()
def reproduce(
    seeds: Annotated[str, typer.Option(help="Number of seeds (20 = seeds 0…19) or a list 0,3,5.")] = "20",
    movements: Annotated[int, typer.Option(min=1, help="Movements per run [paper: 8000].")] = 8000,
    eval_every: Annotated[int, typer.Option(min=1, help="Evaluate every this many movements [paper: 1000].")] = 1000,
    conditions: Annotated[str | None, typer.Option(
        help="Comma-separated conditions (default: the nine of the paper: random, sagg-riac, mimic:<t> and "
             "emulate:<t> for thrower, placer, placer_miscorresponding, sgim-acts).")] = None,
    out: Annotated[Path, typer.Option(help="Output directory for records, figures and report.")] = Path(
        "results/paper"),
    root_seed: Annotated[int, typer.Option(min=0, help="Root of every run's SeedSequence.")] = 0,
    teacher_seeds: Annotated[str, typer.Option(
        help="Seed the teachers are built from: a number (default 0: every run sees the same thrower) or "
             "'per-run' (each run's teachers from the run's own seed).")] = "0",
    jobs: Jobs = None, scheduler: Scheduler = None, force: Force = False, checkpoint_every: Checkpoint = 0,
    no_progress: Quiet = False,
) -> None:
    """Run the paper's protocol on BallArm with its three teachers, then write figures and report.md."""
    from .experiment.spec import Experiment, paper_conditions, paper_teachers_spec

    try:
        names = [c.strip() for c in conditions.split(",") if c.strip()] if conditions else paper_conditions()
        experiment = Experiment(conditions=tuple(names), seeds=tuple(parse_seeds(seeds)), root_seed=root_seed,
                                movements=movements, eval_every=eval_every,
                                teachers=paper_teachers_spec(teacher_seeds))
        _sweep_and_report(experiment, out, jobs, scheduler, force, checkpoint_every, no_progress)
    except (SpecError, ConfigError, RecordError) as exc:
        _fail(str(exc), 2)
    except ExecutionError as exc:
        _fail(str(exc), 1)


@app.command()
def run(
    config: Annotated[Path, typer.Argument(help="Experiment file (TOML): [experiment], [environment], [teachers], "
                                                "[learner]; see sgim.experiment.spec.")],
    out: Annotated[Path | None, typer.Option(help="Output directory (default: experiment.out, or "
                                                  "results/<file name>).")] = None,
    jobs: Jobs = None, scheduler: Scheduler = None, force: Force = False, checkpoint_every: Checkpoint = 0,
    no_progress: Quiet = False,
) -> None:
    """Run any experiment described by a TOML file, then write figures and report.md."""
    from .experiment.spec import load_toml

    try:
        experiment, default_out = load_toml(config)
        _sweep_and_report(experiment, out or default_out, jobs, scheduler, force, checkpoint_every, no_progress)
    except (SpecError, ConfigError, RecordError) as exc:
        _fail(str(exc), 2)
    except ExecutionError as exc:
        _fail(str(exc), 1)


@app.command()
def report(directory: Annotated[Path, typer.Argument(help="A sweep's output directory.")]) -> None:
    """Write the figures and report.md from the records in DIRECTORY."""
    from .experiment import build_report

    try:
        typer.echo(f"report: {build_report(directory).path}")
    except RecordError as exc:
        _fail(str(exc), 2)


def main() -> None:
    """Entry point of the ``sgim`` script."""
    app()
