"""The third hardening pass (issue 26): what a hostile robot, a hostile file and a careless user still broke.

Each case goes through the real ``sgim`` (a subprocess, or typer's runner with the real process pool) and
asserts the exit status, one line on stderr, no traceback, nothing written outside ``--out``, and — after
every tampering and every kill — records equal to those of a clean run. The environments are those of
``tests/hostile.py``. Numbers in comments (1., 2., ...) are the items of the issue.
"""

import contextlib
import hashlib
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
        with contextlib.suppress(OSError):
            found += [int(c) for c in (task / "children").read_text().split()]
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

def start_and_kill(config: Path, out: Path, how: int, group: bool = False) -> subprocess.CompletedProcess:
    """Start ``sgim run`` with 2 workers and a checkpoint every 100 movements; once both workers run, send
    ``how`` to the parent alone (or its whole process group); return once it ended, after checking its workers
    died within 10 s."""
    args = [SGIM, "run", str(config), "--out", str(out), "--jobs", "2", "--checkpoint-every", "100", "--no-progress"]
    process = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=environment(),
                               start_new_session=True, preexec_fn=limit_memory)
    deadline = time.monotonic() + 120
    while len(children(process.pid)) < 2 or not list(out.glob("checkpoints/*/*.json")):
        assert process.poll() is None and time.monotonic() < deadline, process.communicate()
        time.sleep(0.02)
    workers = children(process.pid)
    (os.killpg if group else os.kill)(process.pid, how)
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


@pytest.mark.parametrize("group", [False, True])
def test_sigterm_does_what_ctrl_c_does(clean, tmp_path, group):
    config, clean_out = clean
    out = tmp_path / "out"
    done = start_and_kill(config, out, signal.SIGTERM, group)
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
    import fcntl

    with open(out / ".lock") as handle:                  # released with the block
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)


def test_a_lock_held_for_a_sweep_that_is_gone_is_named_as_left_behind(tmp_path):
    """An orphan of an older sgim (one without the death signal) holds the inherited lock; the pid written in
    the lock file is the dead sweep's."""
    config = experiment_file(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    gone = subprocess.Popen(["true"])
    gone.wait()
    holder = subprocess.Popen(
        [sys.executable, "-c", "import fcntl, sys, time; f = open(sys.argv[1], 'a+'); fcntl.flock(f, fcntl.LOCK_EX); "
         "f.seek(0); f.truncate(); f.write(sys.argv[2] + '\\n'); f.flush(); print('held', flush=True); time.sleep(120)",
         str(out / ".lock"), str(gone.pid)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        done = sgim_cli("run", str(config), "--out", str(out), "--no-progress")
        assert one_line(done) == (f"error: {out} is locked by a process left behind by the sweep {gone.pid}, which "
                                  f"is gone (fuser {out / '.lock'} names it): stop it, then run the same command")
    finally:
        holder.kill()
        holder.wait()
    import fcntl

    with open(out / ".lock") as handle:                  # stopping it frees the lock
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)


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


def _segfault() -> None:
    import faulthandler
    faulthandler.disable()                  # (pytest's, inherited: it would print this process's stack)
    os.kill(os.getpid(), signal.SIGSEGV)


def test_a_dead_workers_exit_code_is_read_while_the_pool_thread_reaps_it_too():
    """The broken pool's own thread joins its workers as the sweep reads their codes; one ``join`` then
    sometimes returns with no code (the other thread reaped it) and a segfault was reported as the SIGTERM
    the pool sent the rest (about 1 in 4 here)."""
    import multiprocessing
    import threading

    from sgim.experiment.lifecycle import exit_codes

    codes = []
    for _ in range(40):
        worker = multiprocessing.get_context("fork").Process(target=_segfault)
        worker.start()
        pool_thread = threading.Thread(target=worker.join)
        pool_thread.start()
        codes += exit_codes([worker])
        pool_thread.join()
    assert codes == [-signal.SIGSEGV] * 40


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


# -- 2. condition names that differ only in characters a folder cannot hold --------------------------------

def tables(*names: str) -> str:
    """Conditions as tables (any name), each of the random strategy."""
    return ", ".join(f'{{ name = {json.dumps(name, ensure_ascii=False)}, strategies = ["random"] }}' for name in names)


@pytest.mark.parametrize("names", [("😀", "😃"), ("模倣", "探索"), (".", ".."), ("a b", "a?b")])
def test_names_differing_only_outside_the_folder_alphabet_get_their_own_folders(tmp_path, names):
    config = experiment_file(tmp_path, conditions=tables(*names))
    out = tmp_path / "out"
    done = invoke("run", config, "--out", out, "--no-progress")
    assert done.returncode == 0 and "4 runs done, 0 reused" in done.stdout, done.stderr
    folders = sorted(p.name for p in (out / "runs").iterdir())
    assert len(folders) == 2 and all(len(list((out / "runs" / f).glob("*.seal.json"))) == 2 for f in folders)
    assert "4 runs, 2 conditions × 2 seeds" in (out / "report.md").read_text()
    again = invoke("run", config, "--out", out, "--no-progress")
    assert again.returncode == 0 and "0 runs done, 4 reused" in again.stdout, again.stderr


@pytest.mark.parametrize("first, second", [("a:b", "a-b"), ("Random", "random")])
def test_names_that_would_share_a_folder_are_refused_before_anything_is_written(tmp_path, first, second):
    config = experiment_file(tmp_path, conditions=tables(first, second))
    done = sgim_cli("run", str(config), "--out", str(tmp_path / "out"), "--no-progress")
    assert one_line(done) == (f"error: experiment.conditions: {second!r} would share the records folder "
                              f"runs/{second.replace(':', '-')} with {first!r}: rename it")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("name", ["", "  "])
def test_a_blank_condition_name_is_refused(tmp_path, name):
    config = experiment_file(tmp_path, conditions=tables(name, "x"))
    assert one_line(sgim_cli("run", str(config), "--out", str(tmp_path / "out"))) == (
        f"error: experiment.conditions: the name {name!r} is invalid: expected a name that is not blank (it names the "
        f"condition in the records and the report)")
    assert not (tmp_path / "out").exists()


def test_a_name_sharing_a_folder_with_records_already_in_out_is_refused(tmp_path):
    out = tmp_path / "out"
    assert invoke("run", experiment_file(tmp_path, conditions=tables("a:b")), "--out", out,
                  "--no-progress").returncode == 0
    before = records(out)
    done = sgim_cli("run", str(experiment_file(tmp_path, conditions=tables("a-b"), name="other")), "--out", str(out),
                    "--no-progress")
    assert one_line(done) == (f"error: experiment.conditions: 'a-b' would share the records folder runs/a-b with "
                              f"the records of 'a:b' in {out}: rename it, or choose another --out")
    after = records(out)
    assert after.keys() == before.keys() and all(after[k].equals(before[k]) for k in after)


# -- 3. tampered records and checkpoints ---------------------------------------------------------------

@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished run of the plain arm (2 conditions × 2 seeds) and its file."""
    root = tmp_path_factory.mktemp("finished")
    config = experiment_file(root)
    assert invoke("run", config, "--out", root / "out", "--no-progress").returncode == 0
    return config, root / "out"


def copy_of(out: Path, tmp_path: Path) -> Path:
    import shutil

    shutil.copytree(out, tmp_path / "copy")
    return tmp_path / "copy"


def flip(path: Path, bit: int) -> None:
    data = bytearray(path.read_bytes())
    data[bit // 8] ^= 1 << (bit % 8)
    path.write_bytes(bytes(data))


def test_600_single_bit_flips_are_never_reused(finished, tmp_path):
    from sgim.experiment.records import KINDS, RunKey, complete
    from sgim.experiment.spec import load_toml

    config, out = finished
    experiment, _ = load_toml(config)
    key = RunKey("sagg-riac", 1)
    run_hash, points = experiment.run_hash(key.condition), experiment.evaluation_points()
    copy = copy_of(out, tmp_path)
    assert complete(copy, key, run_hash, points)
    rng = np.random.default_rng(26)
    for i in range(600):                       # every kind, and the seal, at positions all over each file
        path = (key.path(copy, KINDS[i % 4]) if i % 5 else key.seal(copy))
        original = path.read_bytes()
        flip(path, int(rng.integers(8 * len(original))))
        assert not complete(copy, key, run_hash, points), (path, i)
        path.write_bytes(original)
    assert complete(copy, key, run_hash, points)


@pytest.mark.parametrize("kind", ["episodes", "evaluations", "regions", "outcomes", "seal"])
def test_a_flipped_bit_is_refused_by_report_and_recomputed_by_run_to_the_clean_records(finished, tmp_path, kind):
    from sgim.experiment.records import RunKey

    config, out = finished
    copy = copy_of(out, tmp_path)
    key = RunKey("random", 1)
    path = key.seal(copy) if kind == "seal" else key.path(copy, kind)
    flip(path, 8 * (len(path.read_bytes()) // 2) + 3)
    done = sgim_cli("report", str(copy))
    line = one_line(done)
    assert line.startswith(f"error: {path}: ") and line.endswith("run the sweep's command again to recompute the run")
    rerun = invoke("run", config, "--out", copy, "--no-progress")
    assert rerun.returncode == 0 and "1 runs done, 3 reused" in rerun.stdout, rerun.stderr
    assert_same_records(copy, out)


def test_another_seeds_records_are_refused_by_report_and_recomputed_by_run(finished, tmp_path):
    from sgim.experiment.records import KINDS, RunKey

    config, out = finished
    copy = copy_of(out, tmp_path)
    one, other = RunKey("random", 0), RunKey("random", 1)
    for kind in KINDS:
        other.path(copy, kind).write_bytes(one.path(copy, kind).read_bytes())
    other.seal(copy).write_bytes(one.seal(copy).read_bytes())          # the seal too: a whole run copied
    line = one_line(sgim_cli("report", str(copy)))
    assert line == (f"error: {other.seal(copy)}: the seal of condition 'random' seed 0, not of 'random' seed 1; run "
                    f"the sweep's command again to recompute the run")
    rerun = invoke("run", config, "--out", copy, "--no-progress")
    assert rerun.returncode == 0 and "1 runs done, 3 reused" in rerun.stdout, rerun.stderr
    assert_same_records(copy, out)


def test_an_evaluations_file_copied_over_the_episodes_is_not_reused(finished, tmp_path):
    from sgim.experiment.records import RunKey

    config, out = finished
    copy = copy_of(out, tmp_path)
    key = RunKey("sagg-riac", 0)
    key.path(copy, "episodes").write_bytes(key.path(copy, "evaluations").read_bytes())
    from sgim.experiment.records import SEAL_KEY, _seal_digest

    seal = json.loads(key.seal(copy).read_text())        # even with a seal rewritten to agree with the file
    del seal[SEAL_KEY]
    seal["files"]["episodes"] = hashlib.sha256(key.path(copy, "episodes").read_bytes()).hexdigest()
    key.seal(copy).write_text(json.dumps({**seal, SEAL_KEY: _seal_digest(seal)}))
    assert one_line(sgim_cli("report", str(copy))) == (f"error: {key.path(copy, 'episodes')}: kind is "
                                                       f"'evaluations', expected 'episodes'")
    rerun = invoke("run", config, "--out", copy, "--no-progress")
    assert rerun.returncode == 0 and "1 runs done, 3 reused" in rerun.stdout, rerun.stderr
    assert_same_records(copy, out)


def edit_checkpoint(path: Path, how: str) -> None:
    """A one-digit edit of a checkpoint's JSON, or (``how`` = "rehashed") an inconsistent content whose own
    checksum was recomputed to match."""
    from sgim.experiment.checkpoint import JSON_KEY, _json_digest

    text = path.read_text()
    if how == "digit":
        at = text.index('"movements": ') + len('"movements": ')
        path.write_text(text[:at] + str((int(text[at]) + 1) % 10) + text[at + 1:])
        return
    saved = json.loads(text)
    del saved[JSON_KEY]
    saved["learner"] = {k: v for k, v in list(saved["learner"].items())[1:]}       # a part of it missing
    path.write_text(json.dumps({**saved, JSON_KEY: _json_digest(saved)}))


@pytest.mark.parametrize("how, force", [("digit", False), ("rehashed", False), ("rehashed", True)])
def test_an_edited_checkpoint_is_not_used_and_the_run_ends_with_the_clean_records(clean, tmp_path, how, force):
    config, clean_out = clean
    out = tmp_path / "out"
    start_and_kill(config, out, signal.SIGKILL)
    saved = sorted(out.glob("checkpoints/*/*.json"))
    assert saved
    for path in saved:
        edit_checkpoint(path, how)
    rerun = invoke("run", config, "--out", out, "--jobs", "2", "--checkpoint-every", "100", "--no-progress",
                   *(["--force"] if force else []))
    assert rerun.returncode == 0, rerun.stderr
    assert_same_records(out, clean_out)
    assert not list(out.glob("checkpoints/*/*.json"))


# -- 6. names are escaped wherever they are rendered --------------------------------------------------

def test_a_condition_name_with_a_newline_and_an_image_embeds_nothing_and_shows_the_name(tmp_path):
    import base64

    secret = tmp_path / "secret.png"
    secret.write_bytes(b"\x89PNG secret bytes of the user's own file")
    name = f"x\n![p]({secret})\n![q](../secret.png)\n$\\frac{{"           # and broken TeX for the figures
    config = experiment_file(tmp_path, conditions=tables(name, "random"), extra="")
    out = tmp_path / "out"
    done = invoke("run", config, "--out", out, "--no-progress")
    assert done.returncode == 0, done.stderr
    page = (out / "report.html").read_text()
    assert base64.b64encode(secret.read_bytes()).decode()[:20] not in page
    assert page.count("<img") == len(list((out / "figures").glob("*.png")))
    assert f"x\\u000a![p]({secret})" in page.replace("&#x27;", "'")          # the name, as text
    markdown = (out / "report.md").read_text()
    assert "\n![p]" not in markdown and "\n![q]" not in markdown


# -- 7. one line instead of a traceback -------------------------------------------------------------------

def test_a_utf16_toml_file_is_one_line(tmp_path):
    path = tmp_path / "utf16.toml"
    path.write_text("[experiment]\nseeds = 1\n", encoding="utf-16")
    assert one_line(sgim_cli("run", str(path))) == (f"error: {path}: not UTF-8 text (byte 0) (it looks like UTF-16: "
                                                    f"save it as UTF-8); TOML files are UTF-8")


def test_a_file_path_as_a_factory_is_one_line(tmp_path):
    config = experiment_file(tmp_path)
    config.write_text(config.read_text().replace("hostile:Arm", "./myenv:Env"))
    assert one_line(sgim_cli("run", str(config))) == (
        "error: environment.factory = './myenv:Env' is invalid: expected an import path 'pkg.mod:name' of a module, "
        "not a file path (for ./myenv.py: 'myenv:Name', run from its directory)")


def test_a_ragged_list_outcome_is_one_line(tmp_path):
    done = sgim_cli("run", str(experiment_file(tmp_path, "RaggedArm")), "--out", str(tmp_path / "out"),
                    "--no-progress")
    assert one_line(done).startswith("error: environment RaggedArm returned outcome 'hand' of type list")


@pytest.mark.parametrize("manifest, problem", [
    ("[1, 2]", "a JSON list, expected an object"), ("3", "a JSON int, expected an object"),
    ('{"settings": "x"}', "settings is a str"), ('{"seeds": ["0", "1"]}', "seeds are not all integers >= 0"),
    ('{"conditions": [3]}', "conditions are not all names"),
])
@pytest.mark.parametrize("command", ["run", "report"])
def test_a_manifest_that_is_json_but_not_a_manifest_is_one_line(tmp_path, manifest, problem, command):
    out = tmp_path / "out"
    out.mkdir()
    (out / "manifest.json").write_text(manifest)
    args = ["run", str(experiment_file(tmp_path)), "--out", str(out), "--no-progress"] if command == "run" else \
        ["report", str(out)]
    assert one_line(sgim_cli(*args)) == (f"error: {out / 'manifest.json'}: not an sgim manifest ({problem}); remove "
                                         f"it, or choose another directory")


@pytest.mark.parametrize("text, message", [
    ("[experiment]\nconditions = " + "[" * 500 + "]" * 500 + "\n", "nested too deeply"),
    ("[environment.params]\nx = " + "[" * 100 + "]" * 100 + "\n", "nested too deeply"),
    ("[" + ".".join(["a"] * 100_000) + "]\nx = 1\n", "line 1: a key of more than 1000 dotted parts"),
    ('[experiment]\nout = "a\\u0000b"\n', "experiment.out = 'a\\x00b' is invalid: expected a directory path"),
])
def test_pathological_toml_is_one_line(tmp_path, text, message):
    path = tmp_path / "deep.toml"
    path.write_text(text)
    done = sgim_cli("run", str(path), cwd=tmp_path)
    assert message in one_line(done)
    assert tree(tmp_path) == {"deep.toml"}


def test_a_nul_byte_in_out_is_one_line(tmp_path):
    program = "import sys; from sgim.cli import main; sys.argv = ['sgim', 'run', sys.argv[1], '--out', 'a\\0b']; main()"
    done = sgim_cli(str(experiment_file(tmp_path)), program=program, cwd=tmp_path)
    assert one_line(done) == ("error: Invalid value for '--out': Value error, embedded null byte (see sgim run "
                              "--help)")


# -- 8. infer on a non-finite goal -------------------------------------------------------------------------

@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf")])
def test_infer_refuses_a_non_finite_goal(value):
    import sgim
    from hostile import Arm

    learner = sgim.SGIMACTS(Arm(), [], sgim.Config(strategies=["autonomous"]), seed=0)
    learner.run(20)
    with pytest.raises(ValueError, match="goal must be finite"):
        learner.infer("hand", [value, 0.0])


# -- 10. a movement that never returns ---------------------------------------------------------------------

@pytest.mark.parametrize("jobs", ["1", "2"])
def test_a_hanging_environment_ends_at_the_movement_timeout_in_one_line(tmp_path, jobs):
    import re

    config = experiment_file(tmp_path, "HangingArm", extra="movement_timeout = 0.5")
    done = sgim_cli("run", str(config), "--out", str(tmp_path / "out"), "--jobs", jobs, "--no-progress")
    assert re.fullmatch(r"error: environment HangingArm raised MovementTimeout while executing theta=\[0\.[5-9]\d*, "
                        r"-?[\d.e-]+\]: no outcome after 0\.5 s \(environment\.movement_timeout = 0\.5 s per "
                        r"movement\)", one_line(done)), done.stderr


def test_a_movement_timeout_changes_no_record(finished, tmp_path):
    config, out = finished
    copy = copy_of(out, tmp_path)
    timed = tmp_path / "timed.toml"
    timed.write_text(config.read_text().replace("[teachers]", "movement_timeout = 60\n[teachers]"))
    done = invoke("run", timed, "--out", copy, "--no-progress")
    assert done.returncode == 0 and "0 runs done, 4 reused" in done.stdout, done.stderr
    bad = tmp_path / "bad.toml"
    bad.write_text(config.read_text().replace("[teachers]", "movement_timeout = -1\n[teachers]"))
    assert one_line(sgim_cli("run", str(bad))).startswith("error: environment.movement_timeout = -1 is invalid")


# -- 5. the teaching server ------------------------------------------------------------------------------

TEACH = '[experiment]\nmovements = 200\neval_every = 100\n[teachers]\nfactory = "none"\n'


@pytest.mark.parametrize("name", ["../../x", "/tmp/sgim-x", "a/b", "..", ".hidden"])
def test_a_persons_name_that_is_a_path_is_refused_and_nothing_is_written(tmp_path, name):
    config = tmp_path / "teach.toml"
    config.write_text(TEACH + f"[human]\nnames = [{json.dumps(name)}]\n")
    done = sgim_cli("teach", str(config), "--out", str(tmp_path / "a" / "out"), cwd=tmp_path)
    assert one_line(done) == (f"error: human.names: {name!r} is invalid: expected a name of at most 64 letters, "
                              f"digits, '_', '.', '+' or '-' (it names the file demonstrations/<name>.parquet)")
    assert tree(tmp_path) == {"teach.toml"} and not Path("/tmp/sgim-x.parquet").exists()


def start_teaching(config: Path, out: Path) -> tuple[subprocess.Popen, str, str]:
    """A real ``sgim teach`` (the condition that asks the person); its process, base URL and token."""
    process = subprocess.Popen([SGIM, "teach", str(config), "--out", str(out), "--condition", "mimic:human",
                                "--timeout", "120"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env=environment(), preexec_fn=limit_memory)
    line = process.stdout.readline()
    assert line.startswith("open http://"), (line, process.stderr.read() if process.poll() is not None else "")
    base, token = line.split()[-1].split("?token=")
    return process, base, token


def answered(data: bytes) -> bool:
    """Whether ``data`` holds an HTTP answer's headers and its whole body."""
    head, sep, body = data.partition(b"\r\n\r\n")
    length = [int(line.split(b":")[1]) for line in head.split(b"\r\n") if line.lower().startswith(b"content-length:")]
    return bool(sep) and len(body) >= (length[0] if length else 0)


def raw_request(base: str, data: bytes, read: bool = True) -> bytes:
    """Send ``data`` on a new connection to the server at ``base``; its answer (empty when closed)."""
    import socket

    host, port = base.split("//")[1].strip("/").split(":")
    with socket.create_connection((host, int(port)), timeout=30) as connection:
        connection.sendall(data)
        answer = b""
        while read and not answered(answer):
            chunk = connection.recv(65536)
            if not chunk:
                break
            answer += chunk
        return answer


def test_a_second_teach_on_the_same_out_is_refused_and_sigterm_stops_the_first_cleanly(tmp_path):
    config = tmp_path / "teach.toml"
    config.write_text(TEACH)
    out = tmp_path / "out"
    first, _, _ = start_teaching(config, out)
    try:
        second = sgim_cli("teach", str(config), "--out", str(out), "--condition", "mimic:human")
        assert one_line(second) == (f"error: {out} is being written by another teaching run (process {first.pid}) "
                                    f"(its lock {out / '.lock'} is held); wait for it to finish, or choose another "
                                    f"--out")
    finally:
        first.send_signal(signal.SIGTERM)
        stdout, stderr = first.communicate(timeout=60)
    assert first.returncode == 0 and "Traceback" not in stderr, stderr
    assert "stopped at" in stdout and (out / "checkpoint.json").exists()


def test_the_server_answers_4xx_to_huge_numbers_and_prints_nothing_when_clients_drop(tmp_path):
    import socket
    import struct

    config = tmp_path / "teach.toml"
    config.write_text(TEACH)
    process, base, token = start_teaching(config, tmp_path / "out")
    host = base.split("//")[1].strip("/")
    try:
        body = json.dumps({"trace": {"points": [[10 ** 400, 1], [1, 1]], "times": [0, 1]}}).encode()
        head = (f"POST /api/preview HTTP/1.1\r\nHost: {host}\r\nX-Sgim-Token: {token}\r\n"
                f"Content-Type: application/json\r\nContent-Length: {len(body)}\r\n\r\n").encode()
        answer = raw_request(base, head + body)
        assert answer.startswith(b"HTTP/1.1 400") and b"expected a list of finite" in answer, answer[:200]
        state = f"GET /api/state HTTP/1.1\r\nHost: {host}\r\nX-Sgim-Token: {token}\r\n\r\n".encode()
        for i in range(40):                                  # clients that leave at every stage of a request
            kind = i % 4
            if kind == 0:
                raw_request(base, state[: len(state) // 2], read=False)          # half the headers, then gone
            elif kind == 1:
                raw_request(base, head + body[:10], read=False)                   # a body cut short
            elif kind == 2:
                raw_request(base, state, read=False)                              # gone before the answer
            else:                                                                 # reset (RST), not closed
                name, port = host.split(":")
                connection = socket.create_connection((name, int(port)))
                connection.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
                connection.sendall(state)
                connection.close()
        assert raw_request(base, state).startswith(b"HTTP/1.1 200")              # still serving
    finally:
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=60)
    assert process.returncode == 0 and stderr == "", stderr


def test_idle_slow_and_surplus_connections_are_closed(tmp_path):
    import socket
    import threading

    from sgim.web.server import Room, RoomServer
    from sgim.web.teach import Humans, Teaching

    experiment_ = __import__("sgim").experiment.Experiment(conditions=("sagg-riac",), seeds=(0,), movements=100,
                                                           eval_every=100, teachers={"factory": "none", "params": {}})
    teaching = Teaching(experiment_, tmp_path / "out", Humans(("human",)), "sagg-riac")
    server = RoomServer(Room(teaching.env, teaching.desk, teaching.live), idle=2.0, deadline=3.0, connections=3)
    thread = threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True)
    thread.start()
    address = server.server_address[:2]
    try:
        held = [socket.create_connection(address, timeout=20) for _ in range(6)]      # 3 slots, 3 surplus
        closed = [c.recv(1) == b"" for c in held]         # every one ends: surplus at once, idle after 2 s
        assert all(closed) and server.refused == 3
        slow = socket.create_connection(address, timeout=20)
        started, ended = time.monotonic(), False
        for byte in b"GET /api/state HTTP/1.1\r\nHost: x\r\n" * 10:           # a slowloris: a byte every 0.2 s
            try:
                slow.sendall(bytes([byte]))
                time.sleep(0.2)
                slow.setblocking(False)
                ended = slow.recv(1) == b""
            except BlockingIOError:
                pass
            except OSError:
                ended = True
            finally:
                slow.setblocking(True)
            if ended:
                break
        assert ended and time.monotonic() - started < 60        # shut down by the deadline, long before its end
    finally:
        server.shutdown()
        server.server_close()
        teaching.close()
