"""What a hostile environment, a huge number, a bad output path or Ctrl-C do: one line, exit 2 (130 for
Ctrl-C), nothing lost; no θ outside the policy box or non-finite is ever executed.

Through the command: its entry point ``main`` (so click's own errors are covered), typer's runner (with
the real default process pool where a worker is involved: ``--jobs 2``), or a real ``sgim`` subprocess
where only a process will do (Ctrl-C, a size that would exhaust the memory). The environments are those
of ``tests/hostile.py``, importable by the workers as ``hostile``.
"""

import errno
import glob
import importlib
import os
import pickle
import pkgutil
import re
import resource
import signal
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st
from typer.testing import CliRunner

import sgim
from hostile import Arm, HostileArm
from sgim.cli import app, main
from sgim.environment import CheckedEnvironment, ContractError, ExecutionError, UnsafePolicyError
from sgim.experiment import Experiment, sweep
from sgim.experiment import records as records_module
from sgim.experiment.records import load_runs
from sgim.policy.inverse import lwlr

HERE = Path(__file__).parent
SGIM = str(Path(sys.executable).parent / "sgim")
SMALL = ["--movements", "100", "--eval-every", "100", "--no-progress"]


def limit_memory() -> None:
    """A child that would build a 10⁹-element list gets MemoryError, not the machine's OOM killer."""
    resource.setrlimit(resource.RLIMIT_AS, (6 * 2**30, resource.RLIM_INFINITY))
    signal.signal(signal.SIGINT, signal.SIG_DFL)       # as from a terminal, even if our parent ignores it


def sgim_cli(*args, cwd=None, program=None, umask=None) -> subprocess.CompletedProcess:
    """Run the real ``sgim`` (or a ``python -c`` program) with tests/ on PYTHONPATH."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")])}

    def prepare():
        limit_memory()
        if umask is not None:
            os.umask(umask)

    command = [sys.executable, "-c", program, *args] if program else [SGIM, *args]
    return subprocess.run(command, capture_output=True, text=True, env=env, cwd=cwd, timeout=180,
                          preexec_fn=prepare)


def one_line(done: subprocess.CompletedProcess, code: int = 2) -> str:
    """The single line of stderr of a command that failed with ``code``, with no traceback."""
    lines = done.stderr.strip().splitlines()
    assert done.returncode == code, done.stderr
    assert len(lines) == 1 and "Traceback" not in done.stderr + done.stdout, done.stderr
    return lines[0]


def invoke(*args: str) -> subprocess.CompletedProcess:
    """The command through typer's runner (in this process; its process pool is the real one)."""
    result = CliRunner().invoke(app, [str(a) for a in args])
    assert not isinstance(result.exception, AssertionError | NameError | AttributeError), result.exception
    return subprocess.CompletedProcess(args, result.exit_code, result.stdout, result.stderr)


def entry_point(capsys, *args: str) -> subprocess.CompletedProcess:
    """The ``sgim`` script's own entry point, in this process."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(sys, "argv", ["sgim", *map(str, args)])
        with pytest.raises(SystemExit) as info:
            main()
    captured = capsys.readouterr()
    return subprocess.CompletedProcess(args, info.value.code, captured.out, captured.err)


def toml(tmp_path: Path, factory: str, params: str = "", seeds: int = 2, conditions: str = '"sagg-riac"') -> Path:
    path = tmp_path / f"{factory}.toml"
    path.write_text(textwrap.dedent(f"""\
        [experiment]
        seeds = {seeds}
        movements = 100
        eval_every = 100
        conditions = [{conditions}]
        [environment]
        factory = "hostile:{factory}"
        params = {{ {params} }}
        [teachers]
        factory = "none"
    """))
    return path


# -- 1. every sgim error crosses a process boundary ----------------------------------------------------

EXAMPLES = {
    "ConfigError": lambda cls: cls("p1", 1.5, "a probability in [0, 1]"),
    "ContractError": lambda cls: cls("environment Arm returned outcome 'hand' of type str"),
    "Damaged": lambda cls: cls("checksum"),
    "MovementTimeout": lambda cls: cls("no outcome after 2 s"),
    "RunFailed": lambda cls: cls("a worker process was killed by SIGSEGV while running environment Arm"),
    "Terminated": lambda cls: cls(),
    "ExecutionError": lambda cls: cls("Arm", np.array([0.5, -0.25]), RuntimeError("motor fault")),
    "HTTPError": lambda cls: cls(403, "a wrong or missing token"),
    "InvalidNumber": lambda cls: cls("g_max", True, "an integer >= 1"),
    "MujocoModelError": lambda cls: cls("arm.xml: no actuated joint"),
    "NonFiniteOutcomeWarning": lambda cls: cls("environment Arm returned a non-finite outcome"),
    "OutcomeFunctionError": lambda cls: cls("outcome 'throw' returned a str"),
    "OutputError": lambda cls: cls("cannot write out: No space left on device"),
    "RecordError": lambda cls: cls("out/runs/x: missing"),
    "RenderError": lambda cls: cls("no offscreen OpenGL context (EGL, OSMesa)"),
    "RequestError": lambda cls: cls("request 7 is no longer pending", missing=True),
    "ServoError": lambda cls: cls("actuator '#0': its joint 'joint0' has no range"),
    "SpecError": lambda cls: cls("experiment.seeds = [] is invalid"),
    "SweepInterrupted": lambda cls: cls("out", 3, 12, True),
    "UnsafePolicyError": lambda cls: cls("internal error: sgim produced theta=[nan]"),
}


def sgim_exception_classes() -> dict[str, type]:
    """Every exception and warning class defined in a module of sgim."""
    found = {}
    for info in pkgutil.walk_packages(sgim.__path__, "sgim."):
        if info.name == "sgim.__main__" or info.name.startswith("sgim.envs.gym"):
            continue                                   # runs the command; needs the optional gymnasium
        module = importlib.import_module(info.name)
        for value in vars(module).values():
            if isinstance(value, type) and issubclass(value, BaseException) and value.__module__ == info.name:
                found[value.__name__] = value
    return found


def test_every_sgim_exception_survives_pickling_with_its_message_and_attributes():
    classes = sgim_exception_classes()
    assert set(classes) == set(EXAMPLES)                # a new error class needs an example here
    for name, cls in classes.items():
        error = EXAMPLES[name](cls)
        copy = pickle.loads(pickle.dumps(error))
        assert type(copy) is cls and str(copy) == str(error) and copy.args == error.args, name
        assert {k: v for k, v in vars(copy).items() if not isinstance(v, np.ndarray)} == \
            {k: v for k, v in vars(error).items() if not isinstance(v, np.ndarray)}, name
    theta = pickle.loads(pickle.dumps(EXAMPLES["ExecutionError"](classes["ExecutionError"]))).theta
    assert theta.tolist() == [0.5, -0.25]


def test_an_environment_that_raises_in_the_process_pool_is_one_line_naming_the_theta(tmp_path):
    done = invoke("run", toml(tmp_path, "RaisingArm"), "--out", tmp_path / "out", "--jobs", "2", "--no-progress")
    assert re.fullmatch(r"error: environment RaisingArm raised RuntimeError while executing theta=\[0\.[89]\d*, "
                        r"-?[\d.e-]+\]: motor fault at joint 0 \(0\.[89]\d\d rad\)", one_line(done))


def test_a_long_theta_and_a_multi_line_cause_still_make_one_line():
    error = ExecutionError("Arm", np.linspace(0, 1, 14), ValueError("first\nsecond"))
    assert str(error).count("\n") == 1                  # the cause's own lines: the CLI joins them
    assert "theta=[0, 0.0769231, 0.153846, " in str(error) and str(error).index("first") > str(error).index(", 1]")


# -- 2. no θ outside the box or non-finite is ever executed ---------------------------------------------

def test_huge_outcomes_through_the_process_pool_are_dropped_and_counted_not_fed_to_lwlr(tmp_path):
    out = tmp_path / "out"
    done = invoke("run", toml(tmp_path, "HugeArm", "scale = 1e160"), "--out", out, "--jobs", "2", "--no-progress")
    assert done.returncode == 0 and done.stderr == "", done.stderr
    assert load_runs(out, "episodes")["dropped"].sum() == 2 * 100       # every movement's outcome, none stored


def test_a_far_outcome_is_warned_about_once_and_a_merely_distant_one_is_stored():
    with pytest.warns(sgim.NonFiniteOutcomeWarning, match=r"environment HostileArm returned a far \(more than "
                                                          r"1e\+06 box widths outside its space\) outcome 'hand'"):
        learner = sgim.SGIMACTS(HostileArm(scale=1e7), [], sgim.Config(strategies=["random"])).run(50)
    assert len(learner.memory.index["hand"]) == 0 and learner.history["dropped"].sum() == 50
    learner = sgim.SGIMACTS(HostileArm(scale=1e5), [], sgim.Config(strategies=["random"])).run(50)
    assert len(learner.memory.index["hand"]) == 50      # 10⁵ box widths out: a real, if wild, outcome


@pytest.mark.parametrize("adaptive", [False, True])
def test_lwlr_on_huge_singular_or_nan_neighbours_gives_the_nearest_neighbours_theta(adaptive):
    space = sgim.OutcomeSpace([0, 0], [1, 1])
    rng = np.random.default_rng(0)
    thetas = rng.random((4, 5, 3))
    dists = np.sort(rng.random((4, 5)), axis=1)
    outcomes = rng.random((4, 5, 2))
    outcomes[0] *= 1e160                                 # squares overflow: singular
    outcomes[1] *= 1e200
    outcomes[2] = 0.5                                    # every neighbour at one point: singular without ridge
    for ridge, width in ((1e-3, 0.0), (0.0, 0.0), (1e-3, 10.0)):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            policies = lwlr(space, rng.random((4, 2)), dists, outcomes, thetas, ridge, width, adaptive=adaptive)
        assert np.isfinite(policies).all()
        np.testing.assert_array_equal(policies[:2], thetas[:2, 0])
    normal = lwlr(space, rng.random((1, 2)), dists[3:], outcomes[3:], thetas[3:], 1e-3, 0.0, adaptive=adaptive)
    assert not np.allclose(normal, thetas[3, 0])         # a regular regression is still a regression


@pytest.mark.parametrize("theta", [[np.nan, 0.0], [np.inf, 0.0], [1.5, 0.0], [0.0, -1.0000001]])
def test_a_theta_outside_the_box_or_non_finite_is_never_sent(theta):
    env = HostileArm(batch=True)
    checked = CheckedEnvironment(env)
    with pytest.raises(UnsafePolicyError, match=r"internal error: sgim produced theta=.* for environment "
                                                 r"HostileArm, non-finite or outside its policy box"):
        checked.execute(np.array(theta))
    with pytest.raises(UnsafePolicyError):
        checked.execute_batch(np.array([[0.0, 0.0], theta]))
    assert env.sent == []


def test_a_teacher_whose_correspondence_returns_nan_is_rejected_at_construction():
    with pytest.raises(ValueError, match=r"teacher t: correspondence returned non-finite values for "
                                         r"demonstrations \[1\]"):
        sgim.Teacher("t", [[0.0, 0.0], [0.5, 0.5]], env=Arm(),
                     correspondence=lambda p: p * np.nan if p[0] > 0 else p)


hostile = st.fixed_dictionaries({
    "scale": st.sampled_from([1e-6, 1.0, 1e3, 1e5, 1e7, 1e160, 1e200, 1e308]),
    "offset": st.sampled_from([0.0, -3.0, 1e5, 1e300]),
    "nan": st.sampled_from([0.0, 0.05, 0.5]),
    "fail": st.sampled_from([0.0, 0.002, 0.02]),
    "delay": st.sampled_from([0.0, 1e-4]),
    "batch": st.booleans(),
})


@given(params=hostile, seed=st.integers(0, 2**16), inverse=st.sampled_from(["lwlr", "nn"]),
       strategies=st.sampled_from([["autonomous"], ["random", "autonomous"]]))
def test_no_executed_theta_is_ever_outside_the_box_or_non_finite(params, seed, inverse, strategies):
    env = HostileArm(**params)
    learner = sgim.SGIMACTS(env, [], sgim.Config(strategies=strategies, inverse_model=inverse), seed=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sgim.NonFiniteOutcomeWarning)
        try:
            learner.run(150)
            sgim.evaluate(learner)
        except ExecutionError as exc:                     # the environment's own failure, named
            assert "hostile failure" in str(exc)
    sent = np.array(env.sent)
    assert len(sent) and np.isfinite(sent).all() and env.policy_space.contains(sent).all()


# -- 3. huge sizes: one line before anything is allocated -----------------------------------------------

SIZE_CASES = [
    (["--movements", "1e23"], "error: Invalid value for '--movements': Input should be a valid integer"),
    (["--movements", str(10**23)], "error: experiment.movements = 100,000,000,000,000,000,000,000 is invalid: "
                                   "expected at most 100,000,000 (every movement is kept in memory)"),
    (["--seeds", "20000", "--conditions", "random,sagg-riac,sgim-acts,mimic:placer,emulate:placer,mimic:thrower"],
     "error: 6 conditions × 20,000 seeds = 120,000 runs is too many: expected at most 100,000 runs"),
    (["--movements", "100000000", "--eval-every", "10"], "error: experiment.eval_every = 10 is invalid: "
                                                          "10,000,001 evaluations of 100,000,000 movements"),
    (["--seeds", "0,99999999999999999999"], "error: experiment.seeds = 99,999,999,999,999,999,999 is invalid"),
]


@pytest.mark.parametrize("args, message", SIZE_CASES, ids=[" ".join(c[0])[:40] for c in SIZE_CASES])
def test_huge_sizes_are_one_line_before_anything_is_allocated(tmp_path, capsys, args, message):
    done = entry_point(capsys, "reproduce", "--out", tmp_path / "out", "--no-progress", *args)
    assert one_line(done).startswith(message)
    assert not (tmp_path / "out").exists()


def test_a_billion_seeds_is_one_line_from_the_option_and_from_a_file(tmp_path):
    path = tmp_path / "big.toml"
    path.write_text("[experiment]\nseeds = 1000000000\nmovements = 1000000000000\n")
    for args, message in ((["reproduce", "--seeds", "1000000000"], "error: --seeds: 1,000,000,000 seeds is too many: "
                                                                    "expected at most 100,000"),
                          (["run", str(path)], "error: experiment.seeds: 1,000,000,000 seeds is too many")):
        done = sgim_cli(*args, "--out", str(tmp_path / "out"))           # memory-limited: a list would fail
        assert one_line(done).startswith(message)
    path.write_text("[experiment]\nmovements = 1000000000000\n")
    line = one_line(invoke("run", path, "--out", tmp_path / "out"))
    assert line.startswith("error: experiment.movements = 1,000,000,000,000 is invalid: expected at most 100,000,000")
    assert not (tmp_path / "out").exists()


# -- 4. output paths ------------------------------------------------------------------------------------

RUNS = ["reproduce", "--seeds", "2", "--conditions", "random,sagg-riac", *SMALL, "--jobs", "1"]
EXPERIMENT = dict(conditions=("random", "sagg-riac"), seeds=(0, 1), movements=100, eval_every=100,
                  environment={"factory": "hostile:Arm", "params": {}}, teachers={"factory": "none"})


def test_out_naming_a_file_or_a_path_below_a_file_is_one_line(tmp_path):
    (tmp_path / "file").write_text("not a directory")
    line = one_line(invoke(*RUNS, "--out", tmp_path / "file"))
    assert line == f"error: --out {tmp_path / 'file'} is a file, not a directory; choose another --out"
    line = one_line(invoke(*RUNS, "--out", tmp_path / "file" / "below" / "out"))
    assert line == (f"error: --out {tmp_path / 'file' / 'below' / 'out'} cannot be created: {tmp_path / 'file'} is "
                    f"a file; choose another --out")
    assert (tmp_path / "file").read_text() == "not a directory"


def read_only(patch: pytest.MonkeyPatch, out: Path) -> None:
    """What a read-only directory answers a non-root user (root, as in CI, would be let through)."""
    import builtins

    from sgim.experiment import lifecycle, runner

    def refuse(path):
        raise PermissionError(errno.EACCES, "Permission denied", str(path))

    def guarded(call, writes):
        def checked(path, *args, **kwargs):
            if str(path).startswith(str(out)) and writes(*args, **kwargs):
                refuse(path)
            return call(path, *args, **kwargs)
        return checked

    for module in (runner, lifecycle):                  # the sweep, and the lock it takes first
        patch.setattr(module, "open", guarded(builtins.open, lambda mode="r", *a, **k: bool(set(mode) & set("wax+"))),
                      raising=False)
    patch.setattr(os, "open", guarded(os.open, lambda flags, *a, **k: bool(flags & (os.O_WRONLY | os.O_CREAT))))
    patch.setattr(os, "mkdir", guarded(os.mkdir, lambda *a, **k: True))


def test_a_read_only_out_is_one_line(tmp_path, monkeypatch):
    out = tmp_path / "readonly"
    out.mkdir()
    read_only(monkeypatch, out)
    assert one_line(invoke(*RUNS, "--out", out)) == (
        f"error: cannot write {out}: {out / '.lock'}: Permission denied; 0 of 4 runs are complete and kept in {out}; "
        f"run the same command to resume (it reuses them and runs the other 4)")
    assert not list(out.iterdir())


def test_a_full_disk_is_one_line_keeping_the_finished_runs_and_a_rerun_completes_identically(tmp_path, monkeypatch):
    out, reference = tmp_path / "full", tmp_path / "reference"
    write_table, calls = records_module.pq.write_table, []

    def full_after_two_runs(table, where, **kwargs):
        calls.append(where)
        if len(calls) > 2 * len(records_module.KINDS):   # two runs' records fit, then the disk is full
            raise OSError(errno.ENOSPC, "No space left on device", str(where))
        write_table(table, where, **kwargs)

    monkeypatch.setattr(records_module.pq, "write_table", full_after_two_runs)
    line = one_line(invoke(*RUNS, "--out", out))
    assert line.startswith(f"error: cannot write {out}: {out / 'runs'}")
    assert line.endswith("No space left on device; 2 of 4 runs are complete and kept in "
                         f"{out}; run the same command to resume (it reuses them and runs the other 2)")
    assert len(list(out.glob("runs/*/*.parquet"))) == 2 * len(records_module.KINDS)
    assert not list(out.glob("runs/*/.*.tmp"))
    monkeypatch.setattr(records_module.pq, "write_table", write_table)               # space was freed
    rerun = invoke(*RUNS, "--out", out)
    assert rerun.returncode == 0 and "2 runs done, 2 reused" in rerun.stdout, rerun.stderr
    sweep(Experiment(**{**EXPERIMENT, "environment": {"factory": "ballarm", "params": {}},
                        "teachers": {"factory": "paper", "seed": 0, "params": {}}}), reference, jobs=1,
          show_progress=False)
    for kind in ("episodes", "evaluations"):
        pd.testing.assert_frame_equal(load_runs(out, kind), load_runs(reference, kind))


# -- 5. scheduler ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("address", ["localhost:38909x", "tcp://", "nonsense://host:1"])
def test_a_malformed_scheduler_address_is_one_line_and_writes_nothing(tmp_path, address):
    done = invoke(*RUNS, "--out", tmp_path / "out", "--scheduler", address)
    assert one_line(done).startswith(f"error: --scheduler {address}")
    assert not (tmp_path / "out").exists()


# -- 6, 10. reports: complete records, of what was asked ---------------------------------------------

SWEPT = '"random", "sagg-riac"'


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    out = tmp_path_factory.mktemp("swept")
    done = invoke("run", toml(out, "Arm", seeds=3, conditions=SWEPT), "--out", out / "out", "--no-progress")
    assert done.returncode == 0, done.stderr
    return out


def test_report_refuses_records_with_a_missing_episodes_file_naming_it(swept, tmp_path):
    import shutil

    out = tmp_path / "copy"
    shutil.copytree(swept / "out", out)
    (out / "runs" / "random" / "seed-0001.episodes.parquet").unlink()
    line = one_line(invoke("report", out))
    files = 6 * len(records_module.KINDS)
    assert line == (f"error: {out}: incomplete records: 1 of the {files} record files of its 2 conditions × 3 "
                    f"seeds are missing (runs/random/seed-0001.episodes.parquet); run the sweep's command again to "
                    f"complete them")
    rerun = invoke("run", swept / "Arm.toml", "--out", out, "--no-progress")        # writes the report again
    assert rerun.returncode == 0 and "1 runs done, 5 reused" in rerun.stdout, rerun.stderr


def test_a_sweep_of_fewer_seeds_reports_the_runs_it_was_asked_for_and_says_what_else_is_there(swept, tmp_path):
    import shutil

    out = tmp_path / "copy"
    shutil.copytree(swept / "out", out)
    assert "6 runs, 2 conditions × 3 seeds (0…2)" in (out / "report.md").read_text()
    fewer = (swept / "Arm.toml").read_text().replace("seeds = 3", "seeds = [0, 2]")
    (tmp_path / "fewer.toml").write_text(fewer)
    done = invoke("run", tmp_path / "fewer.toml", "--out", out, "--no-progress")
    assert done.returncode == 0 and "0 runs done, 4 reused" in done.stdout, done.stderr
    assert f"report: {out / 'report.md'} (2 conditions × 2 seeds)" in done.stdout
    text = (out / "report.md").read_text()
    assert "4 runs, 2 conditions × 2 seeds (0, 2)" in text
    assert "The directory holds records of 2 more runs, not used here" in text


# -- 7, 11. benchmark and outcomes of the wrong kind ----------------------------------------------------

@pytest.mark.parametrize("factory, message", [
    ("EmptyBenchmarkArm", "error: environment.factory = 'hostile:EmptyBenchmarkArm': environment EmptyBenchmarkArm: "
                          "the benchmark has no goals of 'hand'"),
    ("StringArm", "error: environment StringArm returned outcome 'hand' of type str ('out of reach') for theta=["),
])
def test_an_empty_benchmark_and_a_string_outcome_are_one_line_naming_the_environment(tmp_path, factory, message):
    done = invoke("run", toml(tmp_path, factory), "--out", tmp_path / "out", "--jobs", "2", "--no-progress")
    assert one_line(done).startswith(message)


def test_outcomes_that_are_not_numbers_raise_a_contract_error_in_python_too():
    for value in ("far", None, ["a", "b"], {"x": 1}):
        with pytest.raises(ContractError, match=f"environment Arm returned outcome 'hand' of type "
                                                f"{type(value).__name__}"):
            CheckedEnvironment(Arm())._clean({"hand": value}, np.zeros(2))


# -- 8. Ctrl-C and progress -----------------------------------------------------------------------------

def test_ctrl_c_says_how_many_runs_were_kept_and_the_same_command_resumes(tmp_path):
    out = tmp_path / "out"
    args = ["reproduce", "--seeds", "3", "--conditions", "random,sagg-riac", "--movements", "2000", "--eval-every",
            "1000", "--jobs", "2", "--out", str(out)]
    process = subprocess.Popen([SGIM, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True, preexec_fn=limit_memory)
    deadline = time.monotonic() + 120
    while not glob.glob(str(out / "runs" / "*" / "*.episodes.parquet")):
        assert process.poll() is None and time.monotonic() < deadline, process.communicate()
        time.sleep(0.01)
    os.killpg(process.pid, signal.SIGINT)                 # the terminal sends Ctrl-C to the whole group
    stdout, stderr = process.communicate(timeout=60)
    kept = len(list(out.glob("runs/*/*.episodes.parquet")))
    done = subprocess.CompletedProcess(args, process.returncode, stdout, stderr)
    assert one_line(done, 130) == (f"interrupted: {kept} of 6 runs are complete and kept in {out}; run the same "
                                   f"command to resume (it reuses them and runs the other {6 - kept})")
    assert 1 <= kept < 6
    rerun = invoke(*args, "--no-progress")
    assert rerun.returncode == 0 and f"{6 - kept} runs done, {kept} reused" in rerun.stdout, rerun.stderr


def test_a_slow_run_reports_progress_by_time_not_only_every_500_movements(monkeypatch):
    from sgim.experiment import runner
    from sgim.experiment.spec import Experiment

    clock = iter(np.arange(0.0, 1e6, 0.4))                # every reading of the clock is 0.4 s later
    monkeypatch.setattr(runner.time, "monotonic", lambda: next(clock))
    messages = []
    progress = type("Queue", (), {"put": lambda self, message: messages.append(message)})()
    experiment = Experiment(conditions=("sagg-riac",), seeds=(0,), movements=100, eval_every=100,
                            environment={"factory": "hostile:Arm", "params": {}}, teachers={"factory": "none"})
    runner.run_task(runner.Task(experiment.to_dict(), "sagg-riac", 0), progress)
    moved = [m for _, _, m in messages]
    assert len(moved) >= 30 and moved == sorted(moved) and moved[-1] <= 100 and 0 < moved[0] < 10


def test_the_progress_text_says_it_counts_the_movements_of_the_runs_in_progress():
    from sgim.experiment.progress import running_text

    assert running_text({("random", 0): 1000, ("random", 1): 1500}, 8000) == \
        "2 runs in progress: 2,500 of their 16,000 movements done"
    assert running_text({("random", 0): 10}, 8000) == "1 run in progress: 10 of its 8,000 movements done"


# -- 9. jobs and file modes -----------------------------------------------------------------------------

def test_jobs_beyond_the_runs_are_capped_and_said(tmp_path):
    done = invoke("run", toml(tmp_path, "Arm"), "--jobs", "1000", "--out", tmp_path / "out", "--no-progress")
    assert done.returncode == 0 and "2 runs done, 0 reused" in done.stdout, done.stderr
    assert "(--jobs 1000 capped at 2, the runs to do)" in done.stdout


def test_records_and_manifest_follow_the_umask_like_the_report(tmp_path):
    mask = os.umask(0o022)
    try:
        assert invoke("run", toml(tmp_path, "Arm"), "--jobs", "1", "--out", tmp_path / "a", "--no-progress",
                      "--checkpoint-every", "50").returncode == 0
        os.umask(0o077)
        sweep(Experiment(**EXPERIMENT), tmp_path / "b", jobs=1, show_progress=False, checkpoint_every=50)
    finally:
        os.umask(mask)
    for out, mode in ((tmp_path / "a", 0o644), (tmp_path / "b", 0o600)):
        files = [out / "manifest.json", *out.glob("runs/*/*.parquet"), *out.glob("report.md")]
        runs = 2 if out.name == "a" else 4
        assert len(files) == 1 + runs * len(records_module.KINDS) + (out.name == "a")    # manifest, records, report
        assert {path.name: path.stat().st_mode & 0o777 for path in files} == {path.name: mode for path in files}


# -- what the other commands do with a user's mistake ----------------------------------------------------------

def test_a_report_that_cannot_write_its_figures_is_one_line(swept, tmp_path):
    import shutil

    out = tmp_path / "copy"
    shutil.copytree(swept / "out", out)
    shutil.rmtree(out / "figures", ignore_errors=True)
    (out / "figures").write_text("a file where the figures go")
    assert one_line(invoke("report", out)).startswith("error: cannot read or write ")


def test_teaching_an_environment_that_cannot_draw_itself_is_one_line(tmp_path):
    line = one_line(invoke("teach", toml(tmp_path, "Arm"), "--out", tmp_path / "teach"))
    assert line.startswith("error: environment Arm cannot be demonstrated on the page: it has no sketch")


def test_a_condition_with_its_own_nb_actions_must_divide_eval_every():
    from sgim.experiment.spec import SpecError

    with pytest.raises(SpecError, match=r"eval_every = 20 is invalid: expected a multiple of 'r''s "
                                        r"learner.nb_actions \(7\)"):
        Experiment(**{**EXPERIMENT, "eval_every": 20,
                      "conditions": ({"name": "r", "strategies": ["random"], "learner": {"nb_actions": 7}},)})
