"""Nothing is lost on a kill: atomic records, verified reuse, checkpoints that resume exactly."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import sgim
from sgim.experiment import Experiment, sweep
from sgim.experiment import checkpoint as ckpt
from sgim.experiment.records import load_runs
from sgim.experiment.runner import Task, run_task

EXPERIMENT = dict(conditions=("random", "sgim-acts"), seeds=(0, 1, 2), movements=1500, eval_every=500)
ARGS = ["--seeds", "3", "--movements", "1500", "--eval-every", "500", "--conditions", "random,sgim-acts",
        "--jobs", "1", "--no-progress"]


def frames(out: Path) -> dict[str, pd.DataFrame]:
    return {kind: load_runs(out, kind).sort_values(["condition", "seed", "movements"]).reset_index(drop=True)
            for kind in ("episodes", "evaluations")}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("reference")
    sweep(Experiment(**EXPERIMENT), out, jobs=1, show_progress=False)
    return frames(out)


def driver(patch: str, args: list[str]) -> str:
    """A `python -c` program: apply a monkeypatch to sgim, then run the CLI with ``args``."""
    head = textwrap.dedent("""
        import os, signal, sys, time
        import sgim.experiment.records as records, sgim.experiment.runner as runner
        import sgim.experiment.checkpoint as checkpoint
    """)
    return head + patch + f"\nsys.argv = ['sgim', *{args!r}]\nfrom sgim.cli import main\nmain()\n"


def start(patch: str, args: list[str]) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", driver(patch, args)], start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def wait_for(predicate, process: subprocess.Popen, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        assert process.poll() is None, f"exited early: {process.communicate()}"
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.01)


def kill(process: subprocess.Popen) -> None:
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()


def rerun(out: Path, extra: list[str] = (), patch: str = "") -> None:
    done = subprocess.run([sys.executable, "-c", driver(patch, ["reproduce", *ARGS, *extra, "--out", str(out)])],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


SLOW_WRITES = """
_write = runner._write
def slow_write(out, record):
    _write(out, record)
    time.sleep(0.4)
runner._write = slow_write
"""


def test_sigkill_after_some_records_exist_then_the_same_command_completes_identically(tmp_path, reference):
    process = start(SLOW_WRITES, ["reproduce", *ARGS, "--out", str(tmp_path)])
    wait_for(lambda: len(list(tmp_path.glob("runs/*/*.episodes.parquet"))) >= 2, process)
    kill(process)
    assert 2 <= len(list(tmp_path.glob("runs/*/*.episodes.parquet"))) < 6
    rerun(tmp_path)
    for kind, frame in frames(tmp_path).items():
        pd.testing.assert_frame_equal(frame, reference[kind])


KILL_WHILE_WRITING = """
import pyarrow.parquet as pq
calls = []
_write_table = pq.write_table
def write_then_die(table, where, **kwargs):
    calls.append(where)
    _write_table(table, where, **kwargs)
    if len(calls) == 3:                               # the second run's evaluations record
        data = open(where, "rb").read()
        open(where, "wb").write(data[: len(data) // 2])
        os.kill(os.getpid(), signal.SIGKILL)
records.pq.write_table = write_then_die
"""


def test_sigkill_while_a_record_is_being_written_leaves_no_record_taken_for_complete(tmp_path, reference):
    process = start(KILL_WHILE_WRITING, ["reproduce", *ARGS, "--out", str(tmp_path)])
    process.wait(timeout=60)
    assert process.returncode == -signal.SIGKILL
    partial = list(tmp_path.glob("runs/*/.*.tmp"))
    assert len(partial) == 1 and not list(tmp_path.glob("runs/random/seed-0001.*"))
    rerun(tmp_path)
    assert not list(tmp_path.glob("runs/*/.*.tmp"))
    for kind, frame in frames(tmp_path).items():
        pd.testing.assert_frame_equal(frame, reference[kind])


SLOW_CHECKPOINTS = """
_save = checkpoint.save
def slow_save(*args, **kwargs):
    _save(*args, **kwargs)
    time.sleep(0.3)
checkpoint.save = slow_save
"""
NOTE_RESUME = """
_resume = checkpoint.resume
def noting_resume(stem, *args):
    learner, evaluations = _resume(stem, *args)
    if learner is not None:
        open(os.environ["RESUMED"], "a").write(f"{stem.name} {learner.movements}\\n")
    return learner, evaluations
checkpoint.resume = noting_resume
runner.checkpoint.resume = noting_resume
"""


def test_sigkill_mid_run_resumes_from_the_checkpoint_to_identical_records(tmp_path, reference, monkeypatch):
    args = ["reproduce", *ARGS, "--checkpoint-every", "300", "--out", str(tmp_path)]
    process = start(SLOW_CHECKPOINTS, args)
    wait_for(lambda: list(tmp_path.glob("checkpoints/*/*.json")), process)
    kill(process)
    assert list(tmp_path.glob("checkpoints/*/*.npz"))
    resumed = tmp_path / "resumed.txt"
    monkeypatch.setenv("RESUMED", str(resumed))
    rerun(tmp_path, ["--checkpoint-every", "300"], NOTE_RESUME)
    name, movements = resumed.read_text().split()
    assert name == "seed-0000" and int(movements) >= 300
    assert not list(tmp_path.glob("checkpoints/*/*"))                  # discarded once records exist
    for kind, frame in frames(tmp_path).items():
        pd.testing.assert_frame_equal(frame, reference[kind])


class Stop(Exception):
    pass


class StopAfter:
    """A progress queue that interrupts the run once it passes ``movements``."""

    def __init__(self, movements: int):
        self.movements = movements

    def put(self, message):
        if message[2] >= self.movements:
            raise Stop


@pytest.mark.parametrize("condition", ["sgim-acts", "random"])
def test_checkpoint_resume_gives_the_records_of_an_uninterrupted_run(tmp_path, condition):
    experiment = Experiment(**{**EXPERIMENT, "conditions": (condition,)}).to_dict()
    whole = run_task(Task(experiment, condition, 1))
    stem = tmp_path / "ckpt"
    task = Task(experiment, condition, 1, str(stem), 250)
    with pytest.raises(Stop):
        run_task(task, StopAfter(1000))
    saved = json.loads(stem.with_suffix(".json").read_text())
    assert saved["learner"]["movements"] >= 750
    resumed = run_task(task)
    for kind in ("episodes", "evaluations", "regions", "outcomes"):
        pd.testing.assert_frame_equal(resumed[kind], whole[kind])


def test_a_checkpoint_that_does_not_match_is_ignored(tmp_path):
    experiment = Experiment(**EXPERIMENT).to_dict()
    stem = tmp_path / "ckpt"
    task = Task(experiment, "sgim-acts", 0, str(stem), 250)
    with pytest.raises(Stop):
        run_task(task, StopAfter(800))
    npz = stem.with_suffix(".npz")
    npz.write_bytes(npz.read_bytes()[:-10])                  # damaged: its digest no longer matches
    env, teachers = sgim.envs.BallArm(), []
    assert ckpt.resume(stem, "whatever", env, teachers, sgim.Config()) == (None, [])
    assert run_task(task)["evaluations"].equals(run_task(Task(experiment, "sgim-acts", 0))["evaluations"])


def test_checkpoints_hold_no_pickled_objects(tmp_path):
    experiment = Experiment(**EXPERIMENT).to_dict()
    stem = tmp_path / "ckpt"
    with pytest.raises(Stop):
        run_task(Task(experiment, "sgim-acts", 0, str(stem), 250), StopAfter(600))
    with np.load(stem.with_suffix(".npz"), allow_pickle=False) as data:
        assert all(data[key].dtype != object for key in data.files)
    json.loads(stem.with_suffix(".json").read_text())


@pytest.mark.parametrize("changes", [{}, {"partition": "per-strategy"}, {"inverse_model": "lwlr"},
                                     {"nb_actions": 7, "progress": "tanh"}])
def test_a_restored_learner_continues_exactly(env, teachers, changes):
    config = sgim.Config(**changes)
    whole = sgim.SGIMACTS(env, teachers, config, seed=3).run(1400)
    first = sgim.SGIMACTS(env, teachers, config, seed=3).run(700)
    arrays, meta = first.state()
    meta = json.loads(json.dumps(meta))
    restored = sgim.SGIMACTS(env, teachers, config, seed=99).restore(arrays, meta).run(700)
    pd.testing.assert_frame_equal(restored.history, whole.history)
    assert sgim.evaluate(restored, env) == sgim.evaluate(whole, env)


@pytest.mark.parametrize("every, stop", [(500, 1000), (300, 1500)])
def test_a_checkpoint_saved_at_an_evaluation_point_resumes_with_that_evaluation(tmp_path, every, stop):
    """Saved at an evaluation boundary (or at the budget) just before evaluating: the resumed run evaluates."""
    experiment = Experiment(**{**EXPERIMENT, "conditions": ("sgim-acts",)}).to_dict()
    whole = run_task(Task(experiment, "sgim-acts", 2))
    task = Task(experiment, "sgim-acts", 2, str(tmp_path / "ckpt"), every)
    with pytest.raises(Stop):
        run_task(task, StopAfter(stop))
    assert json.loads((tmp_path / "ckpt.json").read_text())["learner"]["movements"] == stop
    resumed = run_task(task)
    assert resumed["evaluations"]["movements"].tolist() == [0, 500, 1000, 1500]
    for kind in ("episodes", "evaluations"):
        pd.testing.assert_frame_equal(resumed[kind], whole[kind])


def test_a_record_missing_an_evaluation_is_not_reused(tmp_path):
    from sgim.experiment.records import RunKey, complete, read_record, write_record

    experiment = Experiment(**{**EXPERIMENT, "conditions": ("random",), "seeds": (0,)})
    sweep(experiment, tmp_path, jobs=1, show_progress=False)
    key = RunKey("random", 0)
    path = key.path(tmp_path, "evaluations")
    frame = read_record(path)
    identity = {"condition": "random", "seed": 0, "run_hash": experiment.run_hash("random")}
    assert complete(tmp_path, key, identity["run_hash"], experiment.evaluation_points())
    write_record(path, frame.drop(index=1), identity)                     # the evaluation at 500 is gone
    assert not complete(tmp_path, key, identity["run_hash"], experiment.evaluation_points())
    assert len(sweep(experiment, tmp_path, jobs=1, show_progress=False).ran) == 1


def test_two_sweeps_cannot_write_one_directory_at_once(tmp_path):
    import fcntl

    from sgim.experiment import SpecError

    with open(tmp_path / ".lock", "a+") as held:
        fcntl.flock(held, fcntl.LOCK_EX)
        with pytest.raises(SpecError, match="is being written by another sweep"):
            sweep(Experiment(**EXPERIMENT), tmp_path, jobs=1, show_progress=False)


def test_records_of_another_sgim_version_are_refused_unless_forced(tmp_path):
    from sgim.experiment import SpecError

    experiment = Experiment(**{**EXPERIMENT, "conditions": ("random",), "seeds": (0,), "movements": 500})
    sweep(experiment, tmp_path, jobs=1, show_progress=False)
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    (tmp_path / "manifest.json").write_text(json.dumps({**manifest, "sgim_version": "0.0.1"}))
    with pytest.raises(SpecError, match=r"records made by sgim 0\.0\.1, this is sgim"):
        sweep(experiment, tmp_path, jobs=1, show_progress=False)
    assert len(sweep(experiment, tmp_path, jobs=1, show_progress=False, force=True).ran) == 1
