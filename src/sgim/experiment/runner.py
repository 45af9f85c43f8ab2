"""Running a sweep: independent (condition, seed) runs dispatched through one ``concurrent.futures`` executor.

The default executor is a local process pool (``jobs`` workers); ``scheduler="tcp://host:port"`` sends the
same tasks to a dask.distributed cluster through ``Client.get_executor()``. A run's seed derives from the
experiment's root ``SeedSequence`` and its (condition, seed), so records are bitwise identical whichever
executor ran them. Workers return records; only this process writes files, atomically, as runs finish, so
a killed sweep keeps every finished run and the same command completes the rest.
"""

from __future__ import annotations

import contextlib
import fcntl
import multiprocessing
import os
import shutil
import time
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from .. import __version__
from ..evaluation import evaluate
from ..exploration import COLUMN_PREFIX, explored
from ..learner import SGIMACTS
from . import checkpoint
from .records import RunKey, complete, difference, new_manifest, now, read_manifest, write_manifest, write_record
from .spec import Experiment, SpecError, check, environment_and_teachers

PROGRESS_EVERY = 500  # movements between two progress messages from a running run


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
    started = time.perf_counter()
    experiment = Experiment.from_dict(task.experiment)
    env, teachers = environment_and_teachers(experiment, task.seed)
    config = experiment.config(experiment.strategies(task.condition, [t.name for t in teachers]))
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
    state = {"reported": learner.movements, "saved": learner.movements}

    def after_episode(learner: SGIMACTS) -> None:
        if task.checkpoint and task.checkpoint_every and learner.movements - state["saved"] >= task.checkpoint_every:
            state["saved"] = learner.movements
            checkpoint.save(Path(task.checkpoint), run_hash, learner, evaluations)
        if progress is not None and learner.movements - state["reported"] >= PROGRESS_EVERY:
            state["reported"] = learner.movements
            progress.put((task.condition, task.seed, learner.movements))

    while learner.movements < experiment.movements:
        to_next = experiment.eval_every - learner.movements % experiment.eval_every
        learner.run(min(to_next, experiment.movements - learner.movements), callback=after_episode)
        evaluations.append(evaluation_row(learner, env))
    return {"condition": task.condition, "seed": task.seed, "run_hash": run_hash, "episodes": learner.history,
            "evaluations": pd.DataFrame(evaluations), "seconds": time.perf_counter() - started}


def make_executor(jobs: int | None = None, scheduler: str | None = None) -> tuple[Executor | None, Any]:
    """(executor, closer): a dask executor for ``scheduler``, else a process pool of ``jobs``; None for one job
    (the runs then execute in this process, one after the other)."""
    if scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise SpecError("--scheduler needs dask.distributed: pip install 'sgim[dask]'") from None
        try:
            client = Client(scheduler, timeout="10s")
        except OSError as exc:
            raise SpecError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
        return client.get_executor(), client
    jobs = jobs or os.cpu_count() or 1
    if jobs == 1:
        return None, None
    return ProcessPoolExecutor(max_workers=jobs, mp_context=_context()), None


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


def prepare(experiment: Experiment, out: Path, force: bool = False) -> dict[str, Any]:
    """Check the experiment and the output directory; return the manifest to write.

    A directory holding records of a different experiment, or made by another sgim version, is refused
    unless ``force``, which discards them.
    """
    _, teachers = check(experiment)
    names = [t.name for t in teachers]
    manifest = read_manifest(out)
    settings = experiment.run_settings()
    if manifest is not None:
        changes = difference(manifest.get("settings", {}), settings)
        if manifest.get("sgim_version") != __version__:
            problem = f"records made by sgim {manifest.get('sgim_version')}, this is sgim {__version__}"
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
    fresh = new_manifest(settings, experiment.to_dict()["conditions"], list(experiment.seeds))
    fresh["strategies"] = {c: experiment.strategies(c, names) for c in experiment.condition_names}
    if manifest is not None:
        fresh["strategies"] = {**manifest.get("strategies", {}), **fresh["strategies"]}
        fresh["started"] = manifest.get("started", fresh["started"])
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
    """Run every (condition, seed) of the experiment into ``out``, reusing complete records."""
    out = Path(out)
    started = time.perf_counter()
    check(experiment)                               # a bad experiment fails before anything is created
    out.mkdir(parents=True, exist_ok=True)
    with _lock(out):
        return _sweep(experiment, out, jobs, scheduler, force, checkpoint_every, show_progress, started)


@contextlib.contextmanager
def _lock(out: Path):
    """Hold ``out/.lock`` for the whole sweep: two sweeps must not write one directory at once."""
    with open(out / ".lock", "a+") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise SpecError(f"{out} is being written by another sweep (its lock {out / '.lock'} is held); wait "
                            f"for it to finish, or choose another --out") from None
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _sweep(experiment: Experiment, out: Path, jobs, scheduler, force, checkpoint_every, show_progress,
           started: float) -> SweepResult:
    manifest = prepare(experiment, out, force)
    for sub in ("runs", "checkpoints"):
        for stale in (out / sub).rglob(".*.tmp"):           # left by a process killed while writing
            stale.unlink(missing_ok=True)
    write_manifest(out, manifest)
    result = SweepResult(out)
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
        _dispatch(tasks, out, experiment, jobs, scheduler, show_progress, result)
    manifest["finished"] = now()
    write_manifest(out, manifest)
    result.seconds = time.perf_counter() - started
    return result


def _dispatch(tasks: list[Task], out: Path, experiment: Experiment, jobs: int | None, scheduler: str | None,
              show_progress: bool, result: SweepResult) -> None:
    """Run the tasks; each run's records are written as soon as it finishes."""
    from .progress import SweepProgress

    executor, closer = make_executor(jobs, scheduler)
    manager = _context().Manager() if isinstance(executor, ProcessPoolExecutor) and show_progress else None
    queue = manager.Queue() if manager is not None else None
    futures: dict[Future, Task] = {}
    try:
        if executor is not None:
            futures = {executor.submit(run_task, task, queue): task for task in tasks}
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
    except BaseException:
        for future in futures:
            future.cancel()
        for future, task in futures.items():                # keep every run that did finish
            if future.done() and not future.cancelled() and future.exception() is None \
                    and RunKey(task.condition, task.seed) not in result.ran:
                _keep(out, future.result(), task, result)
        raise
    finally:
        if executor is not None:
            executor.shutdown(wait=True)
        if closer is not None:
            closer.close()
        if manager is not None:
            manager.shutdown()


def _keep(out: Path, record: dict[str, Any], task: Task, result: SweepResult) -> None:
    """Write a finished run's records and count it as run."""
    _write(out, record)
    result.ran.append(RunKey(task.condition, task.seed))


def _finish(out: Path, record: dict[str, Any], task: Task, result: SweepResult, bar) -> None:
    _keep(out, record, task, result)
    bar.finished(task.condition, task.seed)


def _write(out: Path, record: dict[str, Any]) -> None:
    key = RunKey(record["condition"], record["seed"])
    identity = {"condition": key.condition, "seed": key.seed, "run_hash": record["run_hash"]}
    write_record(key.path(out, "evaluations"), record["evaluations"], identity)
    write_record(key.path(out, "episodes"), record["episodes"], identity)
    checkpoint.discard(key.checkpoint(out))
