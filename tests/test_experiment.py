"""The experiment layer: sweeps, records, reuse, executors, figures, report and the CLI's errors."""

import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from sgim.cli import app
from sgim.experiment import Experiment, sweep
from sgim.experiment.records import RecordError, RunKey, load_runs, read_record
from sgim.report import build_report

runner = CliRunner()
TINY = ["--seeds", "2", "--movements", "300", "--eval-every", "100", "--conditions", "random,sgim-acts",
        "--no-progress"]
FIGURES = {"error.png", "error_per_type.png", "strategies.png", "outcomes.png", "consistency.png", "exploration.png",
           "demonstrations.png", "interest_map.png", "outcomes_reached.png"}


def tiny(**changes):
    values = dict(conditions=("random", "sgim-acts"), seeds=(0, 1), movements=300, eval_every=100)
    values.update(changes)
    return Experiment(**values)


def frames(out: Path, kind: str) -> pd.DataFrame:
    return load_runs(out, kind).sort_values(["condition", "seed", "movements"]).reset_index(drop=True)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("tiny")
    result = runner.invoke(app, ["reproduce", *TINY, "--out", str(out), "--jobs", "2"])
    assert result.exit_code == 0, result.output
    return out, result.output


def test_tiny_reproduce_writes_readable_records_and_every_figure(tiny_run):
    out, output = tiny_run
    assert "4 runs done, 0 reused" in output and f"report: {out / 'report.md'}" in output
    evaluations, episodes = frames(out, "evaluations"), frames(out, "episodes")
    assert len(evaluations) == 2 * 2 * 4                                  # at 0, 100, 200, 300 movements
    assert list(evaluations.columns) == ["condition", "seed", "movements", "throw", "place", "mean",
                                         "explored_throw", "explored_place"]
    assert evaluations.groupby(["condition", "seed"])["movements"].max().eq(300).all()
    assert set(episodes["condition"]) == {"random", "sgim-acts"}
    assert episodes.groupby(["condition", "seed"])["movements"].max().eq(300).all()
    assert {p.name for p in (out / "figures").iterdir()} == FIGURES
    assert all((out / "figures" / name).stat().st_size > 10_000 for name in FIGURES)
    report = (out / "report.md").read_text()
    for claim in ("C1", "C2", "C3", "C4", "C5", "C6"):
        assert f"| {claim}: " in report
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["seeds"] == [0, 1] and manifest["finished"] and manifest["sgim_version"]
    assert manifest["settings"]["movements"] == 300
    assert len(manifest["strategies"]["sgim-acts"]) == 7


def test_running_twice_reuses_the_records(tiny_run):
    out, _ = tiny_run
    before = {p: p.stat().st_mtime_ns for p in (out / "runs").rglob("*.parquet")}
    result = runner.invoke(app, ["reproduce", *TINY, "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "0 runs done, 4 reused" in result.output
    assert before == {p: p.stat().st_mtime_ns for p in (out / "runs").rglob("*.parquet")}


def test_a_changed_config_in_the_same_directory_is_refused_unless_forced(tiny_run, tmp_path):
    out, _ = tiny_run
    changed = [a if a != "300" else "200" for a in TINY]
    result = runner.invoke(app, ["reproduce", *changed, "--out", str(out)])
    assert result.exit_code == 2
    assert result.output.strip().splitlines() == [
        f"error: {out} holds records of a different experiment (movements: 300 → 200): use --force to discard "
        f"them, or choose another --out"]
    copy = tmp_path / "copy"
    subprocess.run(["cp", "-r", str(out), str(copy)], check=True)
    forced = runner.invoke(app, ["reproduce", *changed, "--out", str(copy), "--force"])
    assert forced.exit_code == 0 and "4 runs done" in forced.output
    assert frames(copy, "evaluations")["movements"].max() == 200


def test_more_seeds_in_the_same_directory_only_run_the_new_ones(tmp_path):
    first = sweep(tiny(seeds=(0,)), tmp_path, jobs=1, show_progress=False)
    second = sweep(tiny(seeds=(0, 1)), tmp_path, jobs=1, show_progress=False)
    assert len(first.ran) == 2 and len(second.ran) == 2 and len(second.reused) == 2
    assert json.loads((tmp_path / "manifest.json").read_text())["seeds"] == [0, 1]


def test_records_are_identical_between_the_process_pool_and_a_dask_cluster(tiny_run, tmp_path):
    from distributed import LocalCluster

    out, _ = tiny_run
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cluster:
        sweep(tiny(), tmp_path, scheduler=cluster.scheduler_address, show_progress=False)
    for kind in ("episodes", "evaluations"):
        pd.testing.assert_frame_equal(frames(out, kind), frames(tmp_path, kind))


def test_inline_and_pool_executors_agree(tiny_run, tmp_path):
    out, _ = tiny_run
    sweep(tiny(), tmp_path, jobs=1, show_progress=False)
    pd.testing.assert_frame_equal(frames(out, "episodes"), frames(tmp_path, "episodes"))


def test_a_record_of_another_run_is_not_reused(tiny_run, tmp_path):
    out, _ = tiny_run
    path = RunKey("random", 0).path(out, "evaluations")
    with pytest.raises(RecordError, match="seed is 0, expected 1"):
        read_record(path, {"seed": 1})


def test_report_names_a_corrupt_or_foreign_parquet_file(tiny_run, tmp_path):
    out, _ = tiny_run
    bad = tmp_path / "bad"
    subprocess.run(["cp", "-r", str(out), str(bad)], check=True)
    target = RunKey("random", 1).path(bad, "episodes")
    target.write_bytes(target.read_bytes()[:200])
    result = runner.invoke(app, ["report", str(bad)])
    damaged = f"error: {target}: its checksum is not the one its seal seed-0001.seal.json records"
    assert result.exit_code == 2
    assert result.output.startswith(damaged)
    pd.DataFrame({"x": [1, 2]}).to_parquet(target)
    result = runner.invoke(app, ["report", str(bad)])
    assert result.exit_code == 2 and result.output.startswith(damaged)
    with pytest.raises(RecordError, match="a Parquet file, but not an sgim record"):     # unsealed reading
        read_record(target)


def test_report_rebuilds_from_records(tiny_run):
    out, _ = tiny_run
    report = build_report(out)
    assert list(report.table.index) == ["random", "sgim-acts"]
    assert [c.key for c in report.claims] == [f"C{i}" for i in range(1, 11)]
    assert all(c.sentence and c.statistic for c in report.claims)
    assert report.claims[1].holds is None and "needs conditions" in report.claims[1].summary
    assert report.claims[0].holds is None and "needs conditions" in report.claims[0].summary   # C1: all nine


BAD_TOML = [
    ("[learner]\nnbA = 10\n", "error: learner.nbA: unknown key; valid keys are "),
    ("[experiment]\nmovements = 'lots'\n", "error: experiment.movements = 'lots' is invalid: expected an integer >= 1"),
    ("[learner]\np1 = 1.5\n", "error: learner.p1 = 1.5 is invalid: expected a probability in [0, 1]"),
    ("[experiment]\nconditions = ['mimic:teacher4']\n",
     "error: experiment.conditions: condition 'mimic:teacher4' uses unknown teacher 'teacher4'; the teachers are "
     "['placer', 'placer_miscorresponding', 'thrower']"),
]


@pytest.mark.parametrize("text, message", BAD_TOML)
def test_a_bad_toml_exits_2_with_one_line_naming_the_field(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    result = subprocess.run([sys.executable, "-m", "sgim", "run", str(path), "--out", str(tmp_path / "o")],
                            capture_output=True, text=True)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(message), result.stderr
    assert "Traceback" not in result.stderr + result.stdout


def test_run_from_toml(tmp_path):
    path = tmp_path / "exp.toml"
    path.write_text(f"""
[experiment]
out = "{tmp_path / 'out'}"
seeds = [3]
movements = 200
eval_every = 100
conditions = ["sagg-riac", {{ name = "mix", strategies = ["autonomous", "emulate:placer"] }}]

[learner]
nb_actions = 5
""")
    result = runner.invoke(app, ["run", str(path), "--jobs", "1", "--no-progress"])
    assert result.exit_code == 0, result.output
    episodes = frames(tmp_path / "out", "episodes")
    assert set(episodes["condition"]) == {"sagg-riac", "mix"} and set(episodes["seed"]) == {3}
    assert set(episodes.loc[episodes["condition"] == "mix", "strategy"]) <= {"autonomous", "emulate:placer"}
    manifest = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert manifest["strategies"]["mix"] == ["autonomous", "emulate:placer"]
    assert episodes["movements"].diff().dropna().loc[lambda d: d > 0].max() <= 5


def test_help_is_complete():
    for command in ("reproduce", "run", "report"):
        result = runner.invoke(app, [command, "--help"])
        assert result.exit_code == 0
    text = runner.invoke(app, ["reproduce", "--help"]).output
    for option in ("--seeds", "--movements", "--eval-every", "--conditions", "--out", "--jobs", "--scheduler",
                   "--force", "--checkpoint-every"):
        assert option in text
