"""The third hardening pass (issue 26): what a hostile robot, a hostile file and a careless user still broke.

Each case goes through the real ``sgim`` (a subprocess, or typer's runner with the real process pool) and
asserts the exit status, one line on stderr, no traceback, nothing written outside ``--out``, and — after
every tampering and every kill — records equal to those of a clean run. The environments are those of
``tests/hostile.py``. Numbers in comments (1., 2., ...) are the items of the issue.
"""

import os
import signal
import subprocess
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

from test_hostile import SGIM, invoke, limit_memory, one_line, sgim_cli

HERE = Path(__file__).parent


def environment() -> dict[str, str]:
    """The environment of a real ``sgim`` with tests/ on PYTHONPATH (for ``hostile:...`` factories)."""
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")])}


def experiment_file(tmp_path: Path, factory: str = "Arm", params: str = "", seeds: int = 2,
                    conditions: str = '"random", "sagg-riac"', movements: int = 100, extra: str = "",
                    name: str = "exp") -> Path:
    """A small ``sgim run`` file of a ``hostile`` environment."""
    path = tmp_path / f"{name}.toml"
    path.write_text(textwrap.dedent(f"""\
        [experiment]
        seeds = {seeds}
        movements = {movements}
        eval_every = 100
        conditions = [{conditions}]
        [environment]
        factory = "hostile:{factory}"
        params = {{ {params} }}
        {extra}
        [teachers]
        factory = "none"
    """))
    return path


def records(out: Path) -> dict[str, pd.DataFrame]:
    """Every record file of a sweep, by path under ``out``."""
    return {p.relative_to(out).as_posix(): pd.read_parquet(p) for p in sorted((out / "runs").glob("*/*.parquet"))}


def assert_same_records(out: Path, clean: Path) -> None:
    """The records of ``out`` are those of the clean run ``clean``, file by file and value by value."""
    mine, theirs = records(out), records(clean)
    assert mine.keys() == theirs.keys() and mine
    for name in mine:
        pd.testing.assert_frame_equal(mine[name], theirs[name], obj=name)


def tree(root: Path) -> set[str]:
    """Every path under ``root`` (to show nothing was written outside ``--out``)."""
    return {p.relative_to(root).as_posix() for p in root.rglob("*")}


def children(pid: int) -> list[int]:
    """The child processes of ``pid`` (Linux)."""
    found = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            found += [int(c) for c in (task / "children").read_text().split()]
        except OSError:
            pass
    return found


def alive(pid: int) -> bool:
    """Whether ``pid`` is a live process (a zombie is not)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    """A clean sweep of the slow arm (2 conditions × 2 seeds, 300 movements) to compare the others with."""
    root = tmp_path_factory.mktemp("clean")
    config = experiment_file(root, "SlowArm", "delay = 0.004", movements=300)
    done = invoke("run", config, "--out", root / "out", "--jobs", "2", "--no-progress")
    assert done.returncode == 0, done.stderr
    return config, root / "out"


# -- 1. killing sgim (not its group) kills its workers; the lock dies with them ------------------------------

def start_and_kill(config: Path, out: Path, how: int) -> subprocess.CompletedProcess:
    """Start ``sgim run`` with 2 workers and a checkpoint every 100 movements; once both workers run, send
    ``how`` to the parent alone; return once it ended, after checking its workers died within 10 s."""
    args = [SGIM, "run", str(config), "--out", str(out), "--jobs", "2", "--checkpoint-every", "100", "--no-progress"]
    process = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=environment(),
                               start_new_session=True, preexec_fn=limit_memory)
    deadline = time.monotonic() + 120
    while len(children(process.pid)) < 2 or not list(out.glob("checkpoints/*/*.json")):
        assert process.poll() is None and time.monotonic() < deadline, process.communicate()
        time.sleep(0.02)
    workers = children(process.pid)
    os.kill(process.pid, how)
    stdout, stderr = process.communicate(timeout=60)
    deadline = time.monotonic() + 10
    while any(alive(pid) for pid in workers):
        assert time.monotonic() < deadline, f"workers {workers} outlived their parent"
        time.sleep(0.05)
    return subprocess.CompletedProcess(args, process.returncode, stdout, stderr)


def test_kill_9_of_sgim_alone_kills_its_workers_and_the_same_command_resumes_identically(clean, tmp_path):
    config, clean_out = clean
    out = tmp_path / "out"
    done = start_and_kill(config, out, signal.SIGKILL)
    assert done.returncode == -signal.SIGKILL
    assert (out / ".lock").exists()                      # the lock file stays, its lock does not
    rerun = invoke("run", config, "--out", out, "--jobs", "2", "--no-progress")
    assert rerun.returncode == 0, rerun.stderr
    assert_same_records(out, clean_out)


def test_sigterm_does_what_ctrl_c_does(clean, tmp_path):
    config, clean_out = clean
    out = tmp_path / "out"
    done = start_and_kill(config, out, signal.SIGTERM)
    kept = len(list(out.glob("runs/*/*.seal.json")))
    assert one_line(done, 130) == (f"interrupted: {kept} of 4 runs are complete and kept in {out}; run the same "
                                   f"command to resume (it reuses them and runs the other {4 - kept}; running "
                                   f"runs resume from their last checkpoint)")
    rerun = invoke("run", config, "--out", out, "--jobs", "2", "--no-progress")
    assert rerun.returncode == 0 and f"{4 - kept} runs done, {kept} reused" in rerun.stdout, rerun.stderr
    assert_same_records(out, clean_out)


def test_a_lock_held_by_a_live_sweep_names_its_process(tmp_path):
    from sgim.experiment.lifecycle import output_lock

    config = experiment_file(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    with output_lock(out):
        done = sgim_cli("run", str(config), "--out", str(out), "--no-progress")
    assert one_line(done) == (f"error: {out} is being written by another sweep (process {os.getpid()}) (its lock "
                              f"{out / '.lock'} is held); wait for it to finish, or choose another --out")
    assert sgim_cli("run", str(config), "--out", str(out), "--no-progress").returncode == 0    # released


def test_a_process_forked_while_the_lock_is_held_does_not_hold_it(tmp_path):
    import fcntl

    from sgim.experiment.lifecycle import output_lock

    out = tmp_path / "out"
    out.mkdir()
    read, write = os.pipe()
    with output_lock(out):
        child = os.fork()
        if child == 0:                                   # the child outlives the lock's holder
            os.close(write)
            os.read(read, 1)
            os._exit(0)
    try:
        with open(out / ".lock") as handle:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)     # free although the child is alive
    finally:
        os.close(read)
        os.close(write)
        os.waitpid(child, 0)


# -- 4. a worker that dies, sys.exit() in user code ------------------------------------------------------

@pytest.mark.parametrize("how, death", [("segv", "was killed by SIGSEGV"),
                                        ("kill", r"was killed by SIGKILL \(out of memory\?\)")])
def test_a_worker_that_dies_is_one_line_naming_the_environment_and_the_finished_runs_are_kept(tmp_path, how,
                                                                                             death):
    import re

    config = experiment_file(tmp_path, "CrashArm", f'how = "{how}", at = 300', seeds=3)
    out = tmp_path / "out"
    done = sgim_cli("run", str(config), "--out", str(out), "--jobs", "2", "--no-progress")
    kept = len(list(out.glob("runs/*/*.seal.json")))
    assert re.fullmatch(f"error: a worker process {death} while running environment CrashArm \\(hostile:CrashArm\\); "
                        f"its run is lost; {kept} of 6 runs are complete and kept in {re.escape(str(out))}; run the "
                        f"same command to resume \\(it reuses them and runs the other {6 - kept}\\)",
                        one_line(done)), done.stderr
    assert kept >= 2
    clean = tmp_path / "clean"           # the kept runs are those of a clean run
    fine = experiment_file(tmp_path, "CrashArm", 'how = "exit", at = 1000000', seeds=3, name="fine")
    assert invoke("run", fine, "--out", clean, "--no-progress").returncode == 0
    for name, frame in records(out).items():
        pd.testing.assert_frame_equal(frame, records(clean)[name], obj=name)


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_sys_exit_inside_execute_is_one_line_naming_the_environment_and_theta(tmp_path, jobs):
    config = experiment_file(tmp_path, "CrashArm", 'how = "exit", at = 300', seeds=3)
    done = sgim_cli("run", str(config), "--out", str(tmp_path / "out"), "--jobs", jobs, "--no-progress")
    line = one_line(done)
    assert line.startswith("error: environment CrashArm raised SystemExit while executing theta=[") \
        and line.endswith("]: 3"), line
    assert len(list((tmp_path / "out").glob("runs/*/*.seal.json"))) >= 2        # the finished runs are kept


def test_sys_exit_in_a_factory_is_one_line(tmp_path):
    config = experiment_file(tmp_path, "ExitingFactory")
    done = sgim_cli("run", str(config), "--out", str(tmp_path / "out"), "--no-progress")
    assert one_line(done) == "error: environment.factory = 'hostile:ExitingFactory' raised SystemExit: 4"
    assert not (tmp_path / "out").exists()
