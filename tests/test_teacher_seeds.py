"""Teachers built per run (``teachers.seed = "per-run"``, ``sgim reproduce --teacher-seeds per-run``)."""

import numpy as np
from typer.testing import CliRunner

from sgim.cli import app
from sgim.experiment import Experiment
from sgim.experiment.spec import PER_RUN, environment_and_teachers, paper_teachers_spec


def thrower(experiment: Experiment, seed: int) -> np.ndarray:
    _, teachers = environment_and_teachers(experiment, seed)
    return next(t for t in teachers if t.name == "thrower").policies


def test_per_run_teachers_come_from_the_runs_seed_and_fixed_ones_do_not():
    per_run = Experiment(seeds=(0, 1), teachers=paper_teachers_spec(PER_RUN))
    fixed = Experiment(seeds=(0, 1))
    assert not np.array_equal(thrower(per_run, 0), thrower(per_run, 1))
    np.testing.assert_array_equal(thrower(per_run, 0), thrower(fixed, 1))      # seed 0's thrower, as fixed uses
    assert per_run.run_hash("sgim-acts") != fixed.run_hash("sgim-acts")        # records are never mixed up


def test_a_bad_teacher_seed_is_one_line_and_exit_2(tmp_path):
    result = CliRunner().invoke(app, ["reproduce", "--teacher-seeds", "each", "--out", str(tmp_path)])
    assert result.exit_code == 2
    assert result.output.strip() == "error: --teacher-seeds 'each' is invalid: expected a seed >= 0 or 'per-run'"
