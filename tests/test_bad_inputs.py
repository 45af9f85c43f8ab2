"""Every bad input gets a clear message and loses nothing: config, CLI, TOML, environments, teachers, files."""

import math
import warnings

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

import sgim
from sgim.cli import app
from sgim.config import ConfigError

runner = CliRunner()


class Arm:
    """A tiny valid environment; the cases below break one thing at a time."""

    policy_space = sgim.Box([-1, -1], [1, 1])
    outcome_spaces = {"hand": sgim.OutcomeSpace([-2, -2], [2, 2])}

    def execute(self, theta):
        return {"hand": np.array([theta[0] + theta[1], theta[0] - theta[1]])}


def broken(name, execute=None, **attrs):
    cls = type(name, (Arm,), dict(attrs))
    if execute is not None:
        cls.execute = execute
    return cls()


def learn(env):
    sgim.SGIMACTS(env, [], sgim.Config(strategies=["autonomous"])).run(20)


ENV_CASES = [
    ("env returns a list", broken("ListArm", lambda self, t: [1, 2]), TypeError,
     "environment ListArm: execute must return a dict of outcome name -> array, got list"),
    ("env returns an unknown outcome", broken("FootArm", lambda self, t: {"foot": np.zeros(2)}), ValueError,
     r"environment FootArm returned an unknown outcome 'foot'; its outcome_spaces are \['hand'\]"),
    ("env returns the wrong shape", broken("FlatArm", lambda self, t: {"hand": np.zeros(3)}), ValueError,
     r"environment FlatArm returned outcome 'hand' with shape \(3,\); expected \(2,\)"),
    ("env raises", broken("CrashArm", lambda self, t: 1 / 0), sgim.ExecutionError,
     r"environment CrashArm raised ZeroDivisionError while executing theta=\[.*\]: division by zero"),
    ("env without execute", type("NoExec", (), {"policy_space": Arm.policy_space,
                                                 "outcome_spaces": Arm.outcome_spaces})(), TypeError,
     "environment NoExec has no 'execute'"),
    ("policy space not a Box", broken("ListBox", policy_space=[[-1, 1]]), TypeError,
     "environment ListBox: policy_space must be a sgim.Box, got list"),
    ("no outcome spaces", broken("Mute", outcome_spaces={}), TypeError,
     "environment Mute: outcome_spaces must be a non-empty dict"),
    ("outcome space not an OutcomeSpace", broken("BoxOut", outcome_spaces={"hand": sgim.Box([0], [1])}), TypeError,
     "outcome space 'hand' must be a sgim.OutcomeSpace, got Box"),
]


@pytest.mark.parametrize("case, env, error, message", ENV_CASES, ids=[c[0] for c in ENV_CASES])
def test_bad_environments_fail_at_once_naming_the_environment(case, env, error, message):
    with pytest.raises(error, match=message):
        learn(env)


def test_an_exception_carries_the_theta_that_caused_it():
    env = broken("PickyArm", lambda self, t: (_ for _ in ()).throw(RuntimeError("motor fault")) if t[0] > 0.5
                 else Arm.execute(self, t))
    with pytest.raises(sgim.ExecutionError) as info:
        sgim.SGIMACTS(env, [], sgim.Config(strategies=["random"]), seed=0).run(200)
    assert info.value.theta[0] > 0.5 and "motor fault" in str(info.value)


def test_non_finite_outcomes_are_not_stored_but_counted_and_warned_once():
    def execute(self, t):
        return {"hand": np.array([math.nan if t[0] > 0 else t[0], t[1]])}

    env = broken("NanArm", execute)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        learner = sgim.SGIMACTS(env, [], sgim.Config(strategies=["random"]), seed=0).run(300)
    assert sum(issubclass(w.category, sgim.NonFiniteOutcomeWarning) for w in caught) == 1
    assert "environment NanArm returned a non-finite outcome 'hand'" in str(caught[0].message)
    stored = learner.memory.index["hand"].points.view()
    assert np.isfinite(stored).all() and 0 < len(stored) < 300 and len(learner.memory) == 300
    assert learner.history["dropped"].sum() == 300 - len(stored)


TEACHER_CASES = [
    ("demonstration outside the box", dict(policies=[[0, 0], [3, 0]]), r"demonstrations \[1\] are outside"),
    ("demonstration of the wrong size", dict(policies=[[0, 0, 0]]), "demonstrations have 3 parameters"),
    ("demonstrations that produce nothing", dict(policies=[[0, 0]], outcomes=[{}],
                                                 outcome_spaces=Arm.outcome_spaces), "produce no outcome"),
    ("outcome of an unknown type", dict(policies=[[0, 0]], outcomes=[{"foot": [0, 0]}],
                                        outcome_spaces=Arm.outcome_spaces), "unknown outcome 'foot'"),
    ("non-finite demonstrated outcome", dict(policies=[[0, 0]], outcomes=[{"hand": [np.nan, 0]}],
                                             outcome_spaces=Arm.outcome_spaces), "must be 2 finite numbers"),
    ("correspondence changes the shape", dict(policies=[[0, 0]], correspondence=lambda p: p[:1]),
     "correspondence must map a policy of shape"),
    ("neither env nor outcomes", dict(policies=[[0, 0]], env=None), "give env=..., or both outcomes"),
]


@pytest.mark.parametrize("case, kwargs, message", TEACHER_CASES, ids=[c[0] for c in TEACHER_CASES])
def test_bad_teachers_are_rejected_at_construction(case, kwargs, message):
    kwargs = {"env": Arm(), **kwargs}
    if kwargs["env"] is None or "outcomes" in kwargs:
        kwargs.pop("env")
        teacher_env = Arm()
        with pytest.raises(ValueError, match=message):
            teacher = sgim.Teacher("t", **kwargs)
            teacher.check_policies(teacher.policies, teacher_env.policy_space)
        return
    with pytest.raises(ValueError, match=message):
        sgim.Teacher("t", **kwargs)


def test_teacher_outside_the_learners_box_is_rejected_by_the_learner():
    teacher = sgim.Teacher("far", [[5.0, 5.0]], outcomes=[{"hand": [0, 0]}], outcome_spaces=Arm.outcome_spaces)
    with pytest.raises(ValueError, match=r"teacher far: demonstrations \[0\] are outside the policy box"):
        sgim.SGIMACTS(Arm(), [teacher])


def test_two_teachers_with_one_name_are_rejected():
    t = sgim.Teacher("same", [[0.0, 0.0]], env=Arm())
    with pytest.raises(ValueError, match="two teachers are named 'same'"):
        sgim.SGIMACTS(Arm(), [t, t])


TOML_CASES = [
    ("unknown table", "[optimizer]\nlr = 1\n", "optimizer: unknown table; valid tables are experiment, environment"),
    ("unknown key", "[learner]\nnbA = 10\n", "learner.nbA: unknown key; valid keys are"),
    ("wrong type", "[experiment]\nmovements = 'lots'\n",
     "experiment.movements = 'lots' is invalid: expected an integer >= 1"),
    ("probability above 1", "[learner]\np1 = 1.5\n", "learner.p1 = 1.5 is invalid: expected a probability in [0, 1]"),
    ("probabilities not summing to 1", "[learner]\np1 = 0.2\n",
     "learner.p1 + p2 + p3 = 1.15 is invalid: expected probabilities summing to 1"),
    ("unknown teacher", "[experiment]\nconditions = ['emulate:teacher4']\n",
     "experiment.conditions: condition 'emulate:teacher4' uses unknown teacher 'teacher4'"),
    ("unknown condition", "[experiment]\nconditions = ['imitation']\n", "unknown condition 'imitation'"),
    ("bad strategy in a custom condition", "[experiment]\nconditions = [{name='x', strategies=['copy']}]\n",
     "experiment.conditions: 'x': unknown strategy 'copy'"),
    ("strategies in the learner table", "[learner]\nstrategies = ['random']\n", "learner.strategies: unknown key"),
    ("unknown environment", "[environment]\nfactory = 'robot'\n",
     "environment.factory = 'robot' is invalid: expected one of ['armtoolstoys', 'ballarm', 'mujoco_arm', "
     "'planar_arm'] or an import path"),
    ("import path that fails", "[environment]\nfactory = 'nowhere.envs:Arm'\n",
     "environment.factory = 'nowhere.envs:Arm': cannot import 'nowhere.envs'"),
    ("bad environment parameter", "[environment]\nparams = { elbow = 2 }\n",
     "environment.params: BallArm.__init__() got an unexpected keyword argument 'elbow'"),
    ("invalid environment value", "[environment]\nparams = { pivot_height = 0.1 }\n",
     "environment.params: pivot_height (0.1) must be >= arm_length"),
    ("no seeds", "[experiment]\nseeds = []\n", "experiment.seeds = [] is invalid: expected at least one seed"),
    ("negative seed", "[experiment]\nseeds = [-1]\n", "experiment.seeds = -1 is invalid: expected an integer >= 0"),
    ("duplicate conditions", "[experiment]\nconditions = ['random', 'random']\n", "expected distinct condition names"),
    ("not TOML", "[learner\n", "not valid TOML"),
    ("negative teacher seed", "[teachers]\nseed = -3\n", "teachers.seed = -3 is invalid"),
    ("evaluations that would cut episodes", "[experiment]\neval_every = 105\n",
     "experiment.eval_every = 105 is invalid: expected a multiple of learner.nb_actions (10)"),
]


@pytest.mark.parametrize("case, text, message", TOML_CASES, ids=[c[0] for c in TOML_CASES])
def test_bad_toml_exits_2_with_one_line(tmp_path, case, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    result = runner.invoke(app, ["run", str(path), "--out", str(tmp_path / "out"), "--no-progress"])
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], result.output
    assert not (tmp_path / "out" / "runs").exists()                 # nothing ran


CLI_CASES = [
    ("seeds not a number", ["--seeds", "many"], "expected a number of seeds"),
    ("movements zero", ["--movements", "0"], "Invalid value for '--movements'"),
    ("unknown condition", ["--conditions", "random,copycat"], "error: unknown condition 'copycat'"),
    ("jobs zero", ["--jobs", "0"], "Invalid value for '--jobs'"),
    ("unknown option", ["--episodes", "3"], "No such option"),
]


@pytest.mark.parametrize("case, args, message", CLI_CASES, ids=[c[0] for c in CLI_CASES])
def test_bad_command_lines_exit_2(tmp_path, case, args, message):
    result = runner.invoke(app, ["reproduce", "--out", str(tmp_path), "--no-progress", *args])
    assert result.exit_code == 2 and message in result.output, result.output


def test_report_on_a_directory_without_records(tmp_path):
    result = runner.invoke(app, ["report", str(tmp_path)])
    assert result.exit_code == 2 and f"error: {tmp_path}: no evaluations records" in result.output
    result = runner.invoke(app, ["report", str(tmp_path / "nowhere")])
    assert result.exit_code == 2 and "no such directory" in result.output


def test_report_on_a_parquet_without_the_needed_columns(tmp_path):
    from sgim.experiment.records import KINDS, RunKey, write_record, write_seal

    key, identity = RunKey("x", 0), {"condition": "x", "seed": 0, "run_hash": "h"}
    digests = {kind: write_record(key.path(tmp_path, kind), pd.DataFrame({"condition": ["x"], "seed": [0]}),
                                  {**identity, "kind": kind}) for kind in KINDS}
    write_seal(key, tmp_path, identity, digests)         # sealed records, as a sweep writes them
    result = runner.invoke(app, ["report", str(tmp_path)])
    assert result.exit_code == 2 and "evaluations records lack columns ['mean', 'movements']" in result.output


def test_a_corrupt_manifest_is_named(tmp_path):
    (tmp_path / "manifest.json").write_text("{not json")
    result = runner.invoke(app, ["reproduce", "--out", str(tmp_path), "--no-progress", "--seeds", "1",
                                 "--movements", "10", "--eval-every", "10", "--conditions", "random"])
    assert result.exit_code == 2 and f"error: {tmp_path / 'manifest.json'}: not valid JSON" in result.output


def test_unknown_strategy_name_lists_the_valid_ones():
    with pytest.raises(ConfigError, match="valid names are 'random', 'autonomous', 'mimic:<teacher>'"):
        sgim.Config(strategies=["autonomous", "babble"])


def test_a_custom_distance_that_does_not_broadcast_is_rejected_at_construction():
    def scalar(a, b):
        return float(np.abs(np.asarray(a) - b).max())           # one number for a whole batch

    with pytest.raises(ValueError, match=r"distance scalar\(a, b\) must broadcast over leading axes"):
        sgim.OutcomeSpace([0, 0], [1, 1], distance=scalar)


def test_evaluate_without_a_benchmark_says_what_to_do():
    learner = sgim.SGIMACTS(Arm(), [], sgim.Config(strategies=["random"])).run(10)
    with pytest.raises(TypeError, match=r"environment Arm has no benchmark\(\): define one"):
        sgim.evaluate(learner)
    with pytest.raises(ValueError, match=r"benchmark goals of 'hand' must have shape \(n, 2\), got \(3,\)"):
        sgim.evaluate(learner, benchmark={"hand": np.zeros(3)})
    assert 0 <= sgim.evaluate(learner, benchmark={"hand": np.zeros((3, 2))})["hand"] <= 1


def test_an_environment_cannot_modify_the_learners_policy():
    def execute(self, theta):
        theta[0] = 0.0
        return {"hand": np.zeros(2)}

    with pytest.raises(sgim.ExecutionError, match="read-only"):
        learn(broken("Meddler", execute))


def test_a_tiny_local_scale_does_not_overflow():
    learner = sgim.SGIMACTS(Arm(), [], sgim.Config(strategies=["autonomous"], local_scale=1e-4,
                                                  local_tolerance=0.5), seed=0).run(300)
    assert len(learner.memory) == 300
