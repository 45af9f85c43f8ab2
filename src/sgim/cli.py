"""The ``sgim`` command: ``reproduce`` the paper, ``run`` any experiment from TOML, ``report`` on records.

Every failure ends as one line on stderr: exit 2 for anything the user can fix (an option, a file, the
output directory, the environment, a worker process that died), 130 for Ctrl-C or SIGTERM (saying what was
kept), 1 for a bug in sgim.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Annotated

import typer

# click's base exception, whether typer vendors click (typer >= 0.26) or depends on it
ClickException = next(c for c in typer.BadParameter.__mro__ if c.__name__ == "ClickException")

# Help texts are plain text: rich markup would eat every bracketed word ("[paper: 8000]", "'sgim[dask]'",
# "[learner]"), and click's plain formatter needs no rich import, which keeps `sgim --help` fast.
app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False, rich_markup_mode=None,
                  help="SGIM-ACTS (Nguyen & Oudeyer 2012): reproduce the paper, run experiments, report on records, "
                       "teach it yourself.")

Jobs = Annotated[int | None, typer.Option("--jobs", "-j", min=1, metavar="N",
                                          help="Local worker processes (default: all cores).")]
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
    from .experiment.spec import SpecError, check_seed_count

    try:
        parts = [int(part) for part in text.split(",") if part.strip()] if "," in text else [int(text)]
    except ValueError:
        raise SpecError(f"--seeds {text!r}: expected a number of seeds (20) or a list (0,3,5)") from None
    if "," not in text:
        check_seed_count("--seeds", parts[0])          # before building the list
        parts = list(range(parts[0]))
    if not parts or min(parts) < 0:
        raise SpecError(f"--seeds {text!r}: expected at least one seed, all >= 0")
    return parts


def _fail(message: str, code: int, prefix: str = "error: ") -> None:
    lines = [line.strip() for line in message.splitlines() if line.strip()]
    typer.echo(prefix + " | ".join(lines), err=True)          # one line, whatever the message holds
    raise typer.Exit(code)


@contextlib.contextmanager
def _one_line_errors() -> Iterator[None]:
    """The exit codes of the module docstring, each with one line (the error types are imported here, not at
    start-up, so that ``sgim --help`` stays fast)."""
    from .config import ConfigError
    from .environment import ContractError, ExecutionError, UnsafePolicyError
    from .experiment.errors import OutputError, RunFailed, SweepInterrupted
    from .experiment.records import RecordError
    from .experiment.spec import SpecError

    try:
        yield
    except (SpecError, ConfigError, RecordError, OutputError, ExecutionError, ContractError, RunFailed) as exc:
        _fail(str(exc), 2)
    except SweepInterrupted as exc:
        _fail(str(exc), 130, prefix="")
    except UnsafePolicyError as exc:
        _fail(str(exc), 1)
    except OSError as exc:                   # a file or directory that cannot be read or written
        where = f"{exc.filename}: " if exc.filename else ""
        _fail(f"cannot read or write {where}{exc.strerror or exc}", 2)


def _sweep_and_report(experiment, out: Path, jobs, scheduler, force, checkpoint_every, no_progress) -> None:
    from .experiment import sweep
    from .report import build_report

    result = sweep(experiment, out, jobs=jobs, scheduler=scheduler, force=force, checkpoint_every=checkpoint_every,
                   show_progress=not no_progress and sys.stderr.isatty())
    capped = f" (--jobs {jobs} capped at {result.workers}, the runs to do)" if 0 < result.workers < (jobs or 0) else ""
    typer.echo(f"{len(result.ran)} runs done, {len(result.reused)} reused, in {result.seconds:.1f} s{capped}")
    report = build_report(out, experiment.condition_names, list(experiment.seeds))     # what was asked for
    _print_report(report, f" ({len(report.table.index)} conditions × {len(experiment.seeds)} seeds)")


def _print_report(report, what: str = "") -> None:
    typer.echo(f"report: {report.path}{what}")
    typer.echo(f"html report: {report.html}")


@app.command()
def reproduce(
    seeds: Annotated[str, typer.Option(metavar="N|LIST",
                                       help="Number of seeds (20 = seeds 0…19) or a list 0,3,5.")] = "20",
    movements: Annotated[int, typer.Option(min=1, metavar="N", help="Movements per run [paper: 8000].")] = 8000,
    eval_every: Annotated[int, typer.Option(min=1, metavar="N",
                                            help="Evaluate every this many movements [paper: 1000].")] = 1000,
    conditions: Annotated[str | None, typer.Option(
        metavar="LIST", help="Comma-separated conditions (default: the nine of the paper: random, sagg-riac, "
                             "mimic:<t> and emulate:<t> for thrower, placer, placer_miscorresponding, "
                             "sgim-acts).")] = None,
    out: Annotated[Path, typer.Option(metavar="DIR", help="Output directory for records, figures and report.")] = Path(
        "results/paper"),
    root_seed: Annotated[int, typer.Option(min=0, metavar="N", help="Root of every run's SeedSequence.")] = 0,
    teacher_seeds: Annotated[str, typer.Option(
        metavar="N|per-run",
        help="Seed the teachers are built from: a number (default 0: every run sees the same thrower) or "
             "'per-run' (each run's teachers from the run's own seed).")] = "0",
    jobs: Jobs = None, scheduler: Scheduler = None, force: Force = False, checkpoint_every: Checkpoint = 0,
    no_progress: Quiet = False,
) -> None:
    """Run the paper's protocol on BallArm with its three teachers, then write figures and report.md."""
    from .experiment.spec import Experiment, paper_conditions, paper_teachers_spec

    with _one_line_errors():
        names = [c.strip() for c in conditions.split(",") if c.strip()] if conditions else paper_conditions()
        experiment = Experiment(conditions=tuple(names), seeds=tuple(parse_seeds(seeds)), root_seed=root_seed,
                                movements=movements, eval_every=eval_every,
                                teachers=paper_teachers_spec(teacher_seeds))
        _sweep_and_report(experiment, out, jobs, scheduler, force, checkpoint_every, no_progress)


@app.command()
def run(
    config: Annotated[Path, typer.Argument(metavar="CONFIG", help="Experiment file (TOML): [experiment], "
                                                                  "[environment], [teachers], [learner]; see "
                                                                  "sgim.experiment.spec.")],
    out: Annotated[Path | None, typer.Option(metavar="DIR", help="Output directory (default: experiment.out, or "
                                                  "results/<file name>).")] = None,
    jobs: Jobs = None, scheduler: Scheduler = None, force: Force = False, checkpoint_every: Checkpoint = 0,
    no_progress: Quiet = False,
) -> None:
    """Run any experiment described by a TOML file, then write figures and report.md."""
    from .experiment.spec import load_toml

    with _one_line_errors():
        experiment, default_out = load_toml(config)
        _sweep_and_report(experiment, out or default_out, jobs, scheduler, force, checkpoint_every, no_progress)


@app.command()
def report(directory: Annotated[Path, typer.Argument(metavar="DIRECTORY", help="A sweep's output directory.")]) -> None:
    """Write the figures, report.md and report.html (self-contained) from the records in DIRECTORY."""
    from .report import build_report

    with _one_line_errors():
        _print_report(build_report(directory))


@app.command()
def teach(
    config: Annotated[Path | None, typer.Argument(help="Experiment file (TOML) as for sgim run, with an optional "
                                                       "[human] table (names, kappa, timeout). Default: BallArm, "
                                                       "the paper's teachers and one person, 2000 movements.")] = None,
    out: Annotated[Path | None, typer.Option(help="Output directory (default: experiment.out, or "
                                                  "results/teach).")] = None,
    condition: Annotated[str, typer.Option(help="The condition to run (its strategies may ask the "
                                                "people).")] = "sgim-acts",
    seed: Annotated[int, typer.Option(min=0, help="The run's seed.")] = 0,
    timeout: Annotated[float | None, typer.Option(min=0.1, help="Seconds a request waits before it is withdrawn "
                                                                "(overrides human.timeout).")] = None,
    host: Annotated[str, typer.Option(help="Interface to listen on (anything but 127.0.0.1 exposes the page to "
                                           "your network: the token is then its only guard).")] = "127.0.0.1",
    port: Annotated[int, typer.Option(min=0, max=65535, help="Port (0: any free one).")] = 0,
    force: Force = False,
) -> None:
    """Teach a learner yourself, from a web page: demonstrate when it asks, and watch it learn."""
    import dataclasses

    from .web.teach import Teaching, load, serve

    if host not in ("127.0.0.1", "localhost"):
        typer.echo(f"warning: listening on {host}: anyone who can reach it and has the URL can teach this learner",
                   err=True)
    with _one_line_errors():
        experiment, default_out, humans = load(config)
        if timeout is not None:
            humans = dataclasses.replace(humans, timeout=timeout)
        teaching = Teaching(experiment, out or default_out, humans, condition, seed, force)
        if teaching.resumed:
            typer.echo(f"resuming at {teaching.learner.movements} movements ({teaching.dropped} unsaved "
                       f"requests dropped)")
        status = serve(teaching, host, port, announce=typer.echo, linger=True)
    typer.echo(f"{status} at {teaching.learner.movements} movements: records in {teaching.out}")


@app.command()
def show(
    path: Annotated[Path, typer.Argument(metavar="PATH", help="A run (runs/<condition>/seed-NNNN, or one of its "
                                                              "record files) or a sweep's output directory.")],
    condition: Annotated[str | None, typer.Option(help="With a sweep directory: the condition (default: "
                                                       "sgim-acts if present).")] = None,
    seed: Annotated[int | None, typer.Option(min=0, help="With a sweep directory: the seed (default: the "
                                                         "lowest).")] = None,
    out: Annotated[Path | None, typer.Option(metavar="DIR", help="Where to write the figures (default: "
                                                                 "<sweep>/figures/<condition>-seed-NNNN).")] = None,
) -> None:
    """Draw one run's figures (interest map, outcomes reached, demonstrations asked, exploration) from its
    records, without rerunning anything."""
    from .plot import load_run, run_figures
    from .plot.sources import run_directory

    with _one_line_errors():
        run = load_run(path, condition, seed)
        for figure in run_figures(run, out or run_directory(path, run)):
            typer.echo(str(figure))


@app.command()
def render(
    gif: Annotated[Path, typer.Option(help="Animated GIF to write.")] = Path("movement.gif"),
    strip: Annotated[Path | None, typer.Option(help="PNG strip of a few frames (default: the GIF's, .png).")] = None,
    mp4: Annotated[Path | None, typer.Option(help="MP4 video (default: the GIF's, .mp4).")] = None,
    example: Annotated[str | None, typer.Option(help="A hand-built MujocoArm movement: throw, place, reach, still.")]
    = None,
    theta: Annotated[str | None, typer.Option(help="The policy: comma-separated numbers in [-1, 1].")] = None,
    environment: Annotated[str, typer.Option(help="A built-in environment name or an import path 'pkg.mod:Class' "
                                                  "of a MuJoCo environment.")] = "mujoco_arm",
    camera: Annotated[str | None, typer.Option(help="A camera of the model (MujocoArm: side, near).")] = None,
    follow: Annotated[str | None, typer.Option(help="A body to keep in view with a free camera (MujocoArm's default: "
                                                    "ball).")] = None,
    fps: Annotated[float, typer.Option(min=1, help="Frames per second of the GIF.")] = 20.0,
    width: Annotated[int, typer.Option(min=16, help="Frame width in pixels.")] = 320,
    height: Annotated[int, typer.Option(min=16, help="Frame height in pixels.")] = 240,
    frames: Annotated[int, typer.Option(min=1, help="Frames in the PNG strip.")] = 6,
) -> None:
    """Render one movement of a MuJoCo environment offscreen: an animated GIF, an MP4 and a PNG strip (sgim[mujoco])."""
    with _one_line_errors():
        try:
            from .envs.mujoco.render import RenderError, render_command
            from .experiment.spec import build_environment

            env = build_environment({"factory": environment, "params": {}})
            done = render_command(env, example, theta, gif, strip or gif.with_suffix(".png"), fps, width, height,
                                  frames, camera, mp4 or gif.with_suffix(".mp4"), follow)
        except ModuleNotFoundError as exc:
            _fail(str(exc), 2)
        except (ValueError, RenderError) as exc:             # SpecError is a ValueError
            _fail(str(exc), 2)
    outcomes = ", ".join(f"{k} = {[round(v, 3) for v in value.tolist()]}" for k, value in done["outcomes"].items())
    written = ", ".join(done[key] for key in ("gif", "mp4", "strip"))
    typer.echo(f"{done['frames']} frames: {written}; outcomes: {outcomes or 'none'}")


def main() -> None:
    """Entry point of the ``sgim`` script: a bad option is one line too (not click's usage block)."""
    try:
        code = app(standalone_mode=False)
    except ClickException as exc:
        if type(exc).__name__ == "NoArgsIsHelpError":           # `sgim` alone: the help text
            exc.show()
        else:
            context = getattr(exc, "ctx", None)
            hint = f" (see {context.command_path} --help)" if context is not None else ""
            typer.echo(f"error: {' '.join(exc.format_message().split())}{hint}", err=True)
        code = exc.exit_code
    except typer.Abort:
        code = 130
    sys.exit(code or 0)
