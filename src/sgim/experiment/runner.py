"""Running a sweep: independent (condition, seed) runs dispatched through one ``concurrent.futures`` executor.

The default executor is a local process pool (``jobs`` workers); ``scheduler="tcp://host:port"`` sends the
same tasks to a dask.distributed cluster through ``Client.get_executor()``. A run's seed derives from the
experiment's root ``SeedSequence`` and its (condition, seed), so records are bitwise identical whichever
executor ran them. Workers return records; only this process writes files, atomically, as runs finish, so
a killed sweep keeps every finished run and the same command completes the rest.

Everything that can be checked is checked before anything is written: the experiment (its environment,
teachers, conditions and benchmark), the scheduler's address (connected to first), and the output path.
A sweep that ends early (Ctrl-C, an output directory that cannot be written, a failing environment) keeps
every finished run; ``SweepInterrupted`` and ``OutputError`` say how many and that the same command
resumes. Worker processes ignore SIGINT, so Ctrl-C reaches only this process, which stops them; SIGTERM
does the same as Ctrl-C; workers die with this process however it ends (``sgim.experiment.lifecycle``). A
worker that dies (a segfault, the OOM killer) or a ``sys.exit()`` in the environment's code ends the sweep
with ``RunFailed``, the finished runs kept.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import shutil
import time
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from .. import snapshot
from ..environment import environment_name, time_limit
from ..evaluation import evaluate
from ..exploration import COLUMN_PREFIX, explored, grids
from ..learner import SGIMACTS
from ..version import __version__
from . import checkpoint
from .errors import OutputError, RunFailed, SweepInterrupted, kept_text
from .lifecycle import death, exit_codes, output_lock, terminate_as_interrupt, worker_init
from .records import (
    KINDS,
    RunKey,
    complete,
    difference,
    environment_versions,
    new_manifest,
    now,
    read_manifest,
    write_manifest,
    write_record,
    write_seal,
)
from .spec import Experiment, SpecError, check, check_folders, environment_and_teachers, teacher_names

PROGRESS_EVERY = 500     # movements between two progress messages from a running run ...
PROGRESS_SECONDS = 1.0   # ... or seconds, whichever comes first (a slow robot still shows it is moving)


@dataclass(frozen=True)
class Task:
    """One run, as plain data a worker (local or remote) can execute."""

    experiment: dict[str, Any]
    condition: str
    seed: int
    checkpoint: str | None = None
    checkpoint_every: int = 0


def evaluation_row(learner: SGIMACTS, env: Any) -> dict[str, Any]:
    """One row of the evaluations record: the error per outcome type and ``mean``, then the explored share of
    each outcome space (``explored_<type>``, see ``sgim.exploration``)."""
    shares = {COLUMN_PREFIX + name: share for name, share in explored(learner, env).items()}
    return {"condition": learner.condition, "seed": learner.seed_label, "movements": learner.movements,
            **evaluate(learner, env), **shares}


def run_task(task: Task, progress: Any = None) -> dict[str, Any]:
    """Execute one run: learn for the budget, evaluating every ``eval_every`` movements (and at 0).

    ``progress`` is an optional queue receiving ``(condition, seed, movements)`` as the run advances.
    With ``checkpoint``, the learner state is saved every ``checkpoint_every`` movements and a run
    resumes from its last checkpoint, ending with exactly the records of an uninterrupted run.
    """
    experiment = Experiment.from_dict(task.experiment)
    env, teachers = environment_and_teachers(experiment, task.seed)
    try:
        with time_limit(experiment.movement_timeout):
            return _run(task, experiment, env, teachers, progress)
    except SystemExit as exc:                 # raised by a teacher's or the environment's own code
        raise RunFailed(f"condition {task.condition!r}, seed {task.seed}: the code of "
                        f"environment {environment_name(env)} or of its teachers called sys.exit({exc.code!r}); "
                        f"nothing of this run is kept") from None


def _run(task: Task, experiment: Experiment, env: Any, teachers: list, progress: Any) -> dict[str, Any]:
    started = time.perf_counter()
    config = experiment.condition_config(task.condition, *teacher_names(teachers))
    run_hash = experiment.run_hash(task.condition)
    learner, evaluations = None, []
    if task.checkpoint:
        learner, evaluations = checkpoint.resume(Path(task.checkpoint), run_hash, env, teachers, config)
    if learner is None:
        learner = SGIMACTS(env, teachers, config, seed=experiment.seed_sequence(task.condition, task.seed),
                           condition=task.condition, seed_label=task.seed)
        evaluations = [evaluation_row(learner, env)]
    if evaluations[-1]["movements"] < learner.movements and learner.movements in experiment.evaluation_points():
        evaluations.append(evaluation_row(learner, env))    # saved at an evaluation point, before evaluating
    state = {"saved": learner.movements}
    reporter = Reporter(progress, task, learner.movements)
    if progress is not None:
        learner.env.on_execute = reporter.executed

    def after_episode(learner: SGIMACTS) -> None:
        if task.checkpoint and task.checkpoint_every and learner.movements - state["saved"] >= task.checkpoint_every:
            state["saved"] = learner.movements
            checkpoint.save(Path(task.checkpoint), run_hash, learner, evaluations)
        if progress is not None:
            reporter.episode(learner.movements)

    while learner.movements < experiment.movements:
        to_next = experiment.eval_every - learner.movements % experiment.eval_every
        learner.run(min(to_next, experiment.movements - learner.movements), callback=after_episode)
        evaluations.append(evaluation_row(learner, env))
    return {"condition": task.condition, "seed": task.seed, "run_hash": run_hash, "episodes": learner.history,
            "evaluations": pd.DataFrame(evaluations), "regions": snapshot.regions(learner),
            "outcomes": snapshot.outcomes(learner), "seconds": time.perf_counter() - started,
            "versions": environment_versions(env)}


class Reporter:
    """Puts ``(condition, seed, movements)`` on a progress queue: at the end of an episode once
    ``PROGRESS_EVERY`` movements have passed since the last such message (after any checkpoint of that
    episode), and before any movement once ``PROGRESS_SECONDS`` have passed since the last message of either
    kind (so those counts stay below the end of the episode in progress)."""

    def __init__(self, progress: Any, task: Task, movements: int):
        self.progress, self.key = progress, (task.condition, task.seed)
        self.moved = self.reported = movements
        self.at = time.monotonic()

    def _put(self) -> None:
        self.at = time.monotonic()
        self.progress.put((*self.key, self.moved))

    def episode(self, movements: int) -> None:
        """An episode ended with the run at ``movements``."""
        self.moved = movements
        if movements - self.reported >= PROGRESS_EVERY:
            self.reported = movements
            self._put()

    def executed(self, n: int) -> None:
        """``n`` movements are about to be executed (the ``on_execute`` hook of the learner's environment)."""
        if time.monotonic() - self.at >= PROGRESS_SECONDS:
            self._put()
        self.moved += n


def connect(scheduler: str) -> Any:
    """A dask.distributed client; ``SpecError`` naming the address when it is malformed or unreachable."""
    try:
        from distributed import Client
    except ImportError:
        raise SpecError("--scheduler needs dask.distributed: pip install 'sgim[dask]'") from None
    try:
        return Client(scheduler, timeout="10s")
    except (OSError, ValueError, TypeError) as exc:
        raise SpecError(f"--scheduler {scheduler}: cannot connect ({exc}); expected the address of a running "
                        f"dask scheduler, e.g. tcp://HOST:8786") from None


def make_executor(jobs: int | None = None, scheduler: str | None = None, runs: int | None = None,
                  client: Any = None) -> tuple[Executor | None, Any]:
    """(executor, closer): a dask executor for ``client`` (or ``scheduler``, connected here), else a process
    pool of ``jobs`` workers (at most ``runs``); None for one worker (the runs then execute in this process)."""
    if client is not None:
        return client.get_executor(), None
    if scheduler:
        client = connect(scheduler)
        return client.get_executor(), client
    jobs = workers(jobs, runs)
    if jobs == 1:
        return None, None
    return ProcessPoolExecutor(max_workers=jobs, mp_context=_context(), initializer=worker_init,
                               initargs=(os.getpid(),)), None


def workers(jobs: int | None, runs: int | None) -> int:
    """Local worker processes: ``jobs`` (default: the cores), never more than the ``runs`` to do."""
    jobs = jobs or os.cpu_count() or 1
    return max(1, min(jobs, runs)) if runs is not None else jobs


def _context():
    """``fork`` where it exists: workers start without re-importing the caller's script, so a script that
    calls ``sweep`` needs no ``if __name__ == "__main__"`` guard (CPython forks every pool worker before
    the pool starts its thread). Elsewhere the platform default, which needs that guard."""
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("fork" if "fork" in methods else None)


@dataclass
class SweepResult:
    """What a sweep did."""

    out: Path
    ran: list[RunKey] = field(default_factory=list)
    reused: list[RunKey] = field(default_factory=list)
    seconds: float = 0.0
    workers: int = 1        # local worker processes used (0 on a dask cluster)


def prepare(experiment: Experiment, out: Path, force: bool = False) -> dict[str, Any]:
    """Check the experiment and the output directory; return the manifest to write.

    A directory holding records of a different experiment, or made by another sgim version, is refused
    unless ``force``, which discards them.
    """
    env, teachers = check(experiment)
    names, procedural = teacher_names(teachers)
    manifest = read_manifest(out)
    settings = experiment.run_settings()
    versions = environment_versions(env)
    if manifest is not None:
        changes = difference(manifest.get("settings", {}), settings)
        if manifest.get("sgim_version") != __version__:
            problem = f"records made by sgim {manifest.get('sgim_version')}, this is sgim {__version__}"
        elif manifest.get("versions", {}) != versions:
            problem = f"records made with {manifest.get('versions', {})}, this is {versions}"
        elif changes:
            problem = ("records of a different experiment (" + "; ".join(changes[:3])
                       + (" ..." if len(changes) > 3 else "") + ")")
        else:
            problem = None
        if problem and not force:
            raise SpecError(f"{out} holds {problem}: use --force to discard them, or choose another --out")
        if problem:
            for sub in ("runs", "checkpoints"):
                shutil.rmtree(out / sub, ignore_errors=True)
            manifest = None
    fresh = new_manifest(settings, experiment.to_dict()["conditions"], list(experiment.seeds), versions)
    fresh["strategies"] = {c: experiment.strategies(c, names, procedural) for c in experiment.condition_names}
    fresh["exploration_grids"] = snapshot.grid_description(grids(env))
    if manifest is not None:
        fresh["strategies"] = {**manifest.get("strategies", {}), **fresh["strategies"]}
        fresh["started"] = manifest.get("started", fresh["started"])
        kept = [c if isinstance(c, str) else c["name"] for c in manifest.get("conditions", [])]
        check_folders(experiment.condition_names, kept, out)
        fresh["conditions"] = _union(manifest.get("conditions", []), fresh["conditions"])
        fresh["seeds"] = sorted(set(manifest.get("seeds", [])) | set(fresh["seeds"]))
    return fresh


def _union(old: list, new: list) -> list:
    out = list(old)
    for item in new:
        if item not in out:
            out.append(item)
    return out


def sweep(experiment: Experiment, out: str | Path, jobs: int | None = None, scheduler: str | None = None,
          force: bool = False, checkpoint_every: int = 0, show_progress: bool = True) -> SweepResult:
    """Run every (condition, seed) of the experiment into ``out``, reusing complete records.

    Raises ``SweepInterrupted`` on Ctrl-C and ``OutputError`` when ``out`` cannot be written, both saying
    how many runs are kept; the same call resumes.
    """
    out = Path(out)
    started = time.perf_counter()
    check(experiment)                               # a bad experiment fails before anything is created
    client = connect(scheduler) if scheduler else None              # so does a bad scheduler address
    result = SweepResult(out)
    total = len(experiment.condition_names) * len(experiment.seeds)
    try:
        output_directory(out)
        with output_lock(out), terminate_as_interrupt():
            return _sweep(experiment, out, jobs, client, force, checkpoint_every, show_progress, started, result)
    except RunFailed as exc:
        raise RunFailed(f"{exc}; {kept_text(len(result.ran) + len(result.reused), total, str(out))}") from None
    except KeyboardInterrupt:
        raise SweepInterrupted(str(out), len(result.ran) + len(result.reused), total, checkpoint_every > 0) from None
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        raise OutputError(f"cannot write {out}: {where}{exc.strerror or exc}; "
                          f"{kept_text(len(result.ran) + len(result.reused), total, str(out))}") from None
    finally:
        if client is not None:
            client.close()


def output_directory(out: Path) -> None:
    """Create ``out``; ``OutputError`` when it, or a directory above it, is a file."""
    if "\0" in str(out):
        raise OutputError(f"--out {str(out)!r} is invalid: a path cannot hold a NUL byte; choose another --out")
    for path in (out, *out.parents):
        if path.exists() or path.is_symlink():
            if not path.is_dir():
                what = "is a file, not a directory" if path == out else f"cannot be created: {path} is a file"
                raise OutputError(f"--out {out} {what}; choose another --out")
            break
    out.mkdir(parents=True, exist_ok=True)


def _sweep(experiment: Experiment, out: Path, jobs, client, force, checkpoint_every, show_progress,
           started: float, result: SweepResult) -> SweepResult:
    manifest = prepare(experiment, out, force)
    for sub in ("runs", "checkpoints"):
        for stale in (out / sub).rglob(".*.tmp"):           # left by a process killed while writing
            stale.unlink(missing_ok=True)
    write_manifest(out, manifest)
    todo = []
    for condition in experiment.condition_names:
        run_hash = experiment.run_hash(condition)
        for seed in experiment.seeds:
            key = RunKey(condition, seed)
            (result.reused if complete(out, key, run_hash, experiment.evaluation_points()) else todo).append(key)
    plain = experiment.to_dict()
    tasks = [Task(plain, key.condition, key.seed,
                  str(key.checkpoint(out)) if checkpoint_every else None, checkpoint_every) for key in todo]
    if tasks:
        _dispatch(tasks, out, experiment, jobs, client, show_progress, result)
    manifest["finished"] = now()
    write_manifest(out, manifest)
    result.seconds = time.perf_counter() - started
    return result


def _dispatch(tasks: list[Task], out: Path, experiment: Experiment, jobs: int | None, client: Any,
              show_progress: bool, result: SweepResult) -> None:
    """Run the tasks; each run's records are written as soon as it finishes."""
    from multiprocessing.managers import SyncManager

    from .progress import SweepProgress

    executor, closer = make_executor(jobs, runs=len(tasks), client=client)
    result.workers = 0 if client is not None else workers(jobs, len(tasks))
    manager = None
    if isinstance(executor, ProcessPoolExecutor) and show_progress:
        manager = SyncManager(ctx=_context())
        manager.start(worker_init, (os.getpid(),))
    queue = manager.Queue() if manager is not None else None
    futures: dict[Future, Task] = {}
    processes: list = []
    try:
        if executor is not None:
            futures = {executor.submit(run_task, task, queue): task for task in tasks}
            if isinstance(executor, ProcessPoolExecutor):       # (all started at the first submit, with fork)
                processes = list((executor._processes or {}).values())
        with SweepProgress(len(tasks), experiment.movements, enabled=show_progress) as bar:
            if executor is None:
                for task in tasks:
                    _finish(out, run_task(task), task, result, bar)
                return
            order = {future: i for i, future in enumerate(futures)}
            pending = set(futures)
            while pending:
                done, pending = wait(pending, timeout=0.25, return_when=FIRST_COMPLETED)
                bar.drain(queue)
                for future in sorted(done, key=order.get):
                    _finish(out, future.result(), futures[future], result, bar)
    except BaseException as exc:
        if isinstance(exc, KeyboardInterrupt) and isinstance(executor, ProcessPoolExecutor):
            _stop_workers(executor)          # they ignore SIGINT: do not wait for their runs (the pool then fails
        else:                                # every unfinished future; cancelling them first trips CPython 3.11)
            for future in futures:
                future.cancel()
        for future, task in futures.items():                # keep every run that did finish
            if future.done() and not future.cancelled() and future.exception() is None \
                    and RunKey(task.condition, task.seed) not in result.ran:
                with contextlib.suppress(OSError):          # a full disk: report the first error, not this one
                    _keep(out, future.result(), task, result)
        if isinstance(exc, BrokenProcessPool):
            codes = exit_codes(processes)
            env = environment_and_teachers(experiment)[0]
            raise RunFailed(f"a worker process {death(codes)} while running "
                            f"environment {environment_name(env)} ({experiment.environment['factory']}); its run "
                            f"is lost") from None
        raise
    finally:
        if executor is not None:
            executor.shutdown(wait=True)
        if closer is not None:
            closer.close()
        if manager is not None:
            manager.shutdown()


def _stop_workers(executor: ProcessPoolExecutor) -> None:
    """Terminate a pool's workers (their runs are lost; records are written only for finished runs)."""
    terminate = getattr(executor, "terminate_workers", None)        # Python >= 3.14
    if terminate is not None:
        terminate()
        return
    for process in list((executor._processes or {}).values()):      # before 3.14, no public way
        process.terminate()


def _keep(out: Path, record: dict[str, Any], task: Task, result: SweepResult) -> None:
    """Write a finished run's records and count it as run."""
    _write(out, record)
    result.ran.append(RunKey(task.condition, task.seed))


def _finish(out: Path, record: dict[str, Any], task: Task, result: SweepResult, bar) -> None:
    _keep(out, record, task, result)
    bar.finished(task.condition, task.seed)


def _write(out: Path, record: dict[str, Any]) -> None:
    key = RunKey(record["condition"], record["seed"])
    identity = {"condition": key.condition, "seed": key.seed, "run_hash": record["run_hash"],
                "versions": record.get("versions", {})}
    digests = {kind: write_record(key.path(out, kind), record[kind], {**identity, "kind": kind}) for kind in KINDS}
    write_seal(key, out, identity, digests)                              # last: the run is complete once sealed
    checkpoint.discard(key.checkpoint(out))
