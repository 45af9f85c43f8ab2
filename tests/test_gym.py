"""Gymnasium both ways: sgim environments as one-step Gymnasium environments, and Gymnasium tasks as sgim ones."""

import os
import re
import subprocess
import sys
import warnings

import numpy as np
import pytest

if os.environ.get("CI") != "true":                     # under CI the test extra is installed: never skip there
    pytest.importorskip("gymnasium", reason="Gymnasium is not installed (pip install 'sgim[test]')")
import gymnasium
from gymnasium.utils.env_checker import check_env

import sgim
from sgim.envs.gym import OneStepEnv, OpenLoopEnvironment, Outcome, mountain_car, register
from sgim.experiment import Experiment, sweep
from sgim.experiment.records import load_runs

REACHES_THE_FLAG = np.array([-1.0, 1.0, 1.0, 1.0])      # back up the left hill, then full throttle
PENDULUM_ANGLE = {"angle": Outcome(sgim.OutcomeSpace([-np.pi], [np.pi], periodic=True),
                                   lambda t: [np.arctan2(t.final[1], t.final[0])])}


@pytest.fixture(scope="module")
def car():
    return mountain_car(benchmark_movements=100)


def test_importing_sgim_does_not_import_gymnasium():
    code = "import sys, sgim; sgim.envs.PlanarArm().execute([0] * 6); assert 'gymnasium' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("env_id", ["sgim/BallArm-v0", "sgim/PlanarArm-v0"])
def test_registered_environments_pass_the_gymnasium_checker_without_warnings(env_id):
    env = gymnasium.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    assert env.action_space.shape == env.unwrapped.env.policy_space.low.shape


def test_armtoolstoys_is_registered_and_steps_one_movement():
    env = gymnasium.make("sgim/ArmToolsToys-v0", seed=2)
    env.reset(seed=0)
    observation, *_, info = env.step(np.zeros(20))
    assert len(observation) == 15 and int(observation["magnet1"]["produced"]) == 1
    np.testing.assert_array_equal(observation["hand"]["value"], info["outcomes"]["hand"])


def test_the_observation_flags_which_outcomes_the_movement_produced():
    env = gymnasium.make("sgim/BallArm-v0")
    start, _ = env.reset(seed=0)
    assert {k: int(v["produced"]) for k, v in start.items()} == {"throw": 0, "place": 0}
    placed, reward, terminated, truncated, info = env.step(np.zeros(14))      # at rest: drops the ball, places at 0
    assert (reward, terminated, truncated) == (0.0, True, False)
    assert int(placed["place"]["produced"]) == 1 and placed["place"]["value"].tolist() == [0.0]
    np.testing.assert_array_equal(placed["throw"]["value"], info["outcomes"]["throw"])
    env.reset()
    thrown, *_, info = env.step(np.r_[1.0, 1.0, np.zeros(12)])              # still turning at the end: no place
    assert "place" not in info["outcomes"]
    assert int(thrown["place"]["produced"]) == 0 and thrown["place"]["value"].tolist() == [0.0]
    assert int(thrown["throw"]["produced"]) == 1


def test_make_passes_keyword_arguments_and_accepts_the_module_prefix():
    assert gymnasium.make("sgim/PlanarArm-v0", n_joints=4).action_space.shape == (8,)
    env = gymnasium.make("sgim.envs.gym:sgim/BallArm-v0")
    assert isinstance(env.unwrapped, OneStepEnv)
    register()                                                               # idempotent
    assert gymnasium.spec("sgim/PlanarArm-v0").kwargs == {"environment": "sgim.envs:PlanarArm"}


def test_one_step_env_rejects_actions_outside_the_box_and_rendering():
    env = OneStepEnv(sgim.envs.PlanarArm())
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action is outside the policy box: dimension 1 is 2"):
        env.step(np.array([0.0, 2.0, 0, 0, 0, 0]))
    with pytest.raises(ValueError, match="render"):
        OneStepEnv(sgim.envs.PlanarArm(), render_mode="human")


def test_an_environment_without_outcome_range_gets_unbounded_observations():
    class Line:
        policy_space = sgim.Box([-1], [1])
        outcome_spaces = {"x": sgim.OutcomeSpace([-1], [1])}

        def execute(self, theta):
            return {"x": 3 * theta}

    env = OneStepEnv(Line())
    assert np.isinf(env.observation_space["x"]["value"].high).all()
    obs, *_ = env.step(np.array([1.0]))
    assert obs["x"]["value"].tolist() == [3.0]


# -- the adapter ---------------------------------------------------------------------------------------------

def test_mountain_car_imports_without_pygame(car):
    car.execute(np.zeros(4))
    assert "pygame" not in sys.modules


def test_open_loop_actions_are_piecewise_constant_over_equal_segments(car):
    theta = np.array([0.3, -0.3, 0.2, -0.2])
    trajectory = car.rollout(theta)
    assert trajectory.steps == 200 and not trajectory.terminated
    np.testing.assert_allclose(trajectory.actions[:, 0], np.repeat(theta, 50), rtol=1e-7)    # float32 actions
    assert trajectory.observations.shape == (201, 2)


def test_theta_is_scaled_to_the_action_box():
    pendulum = OpenLoopEnvironment("Pendulum-v1", segments=2, horizon=10, outcomes=PENDULUM_ANGLE)
    np.testing.assert_allclose(pendulum.actions(np.array([-1.0, 0.5])), [[-2.0], [1.0]])  # torque box [-2, 2]
    assert pendulum.policy_space.dim == 2 and set(pendulum.execute(np.zeros(2))) == {"angle"}


def test_execute_is_deterministic_and_arrival_is_produced_only_at_the_flag(car):
    first, again = car.execute(REACHES_THE_FLAG), car.execute(REACHES_THE_FLAG)
    assert first.keys() == again.keys() == {"final", "swing", "arrival"}
    for key in first:
        np.testing.assert_array_equal(first[key], again[key])
    assert first["final"][0] >= 0.45 and 0 < first["arrival"][0] < 1
    stays = car.execute(np.zeros(4))
    assert set(stays) == {"final", "swing"}
    assert stays["swing"][0] <= stays["final"][0] <= stays["swing"][1]


def test_default_benchmarks_are_cells_the_random_sample_reached(car):
    bench = car.benchmark()
    assert set(bench) == {"final", "swing", "arrival"}
    assert np.array_equal(bench["final"], mountain_car(benchmark_movements=100).benchmark()["final"])
    for key, goals in bench.items():
        space = car.outcome_spaces[key]
        assert goals.ndim == 2 and goals.shape[1] == space.dim and len(goals) > 0 and space.contains(goals).all()
    assert np.all(bench["swing"][:, 0] <= bench["swing"][:, 1])     # a swing's lowest point is below its highest


@pytest.mark.parametrize("kwargs, error, message", [
    ({"env": "CartPole-v1"}, TypeError, "Box action space"),
    ({"segments": 0}, ValueError, "segments"),
    ({"horizon": 3}, ValueError, "horizon"),
    ({"outcomes": {}}, ValueError, "outcomes is empty"),
])
def test_the_adapter_rejects_what_it_cannot_parameterise(kwargs, error, message):
    values = {"env": "MountainCarContinuous-v0", "outcomes": {"final": Outcome(sgim.OutcomeSpace([-1.2], [0.6]),
                                                                               lambda t: t.final[:1])}}
    with pytest.raises(error, match=message):
        OpenLoopEnvironment(**{**values, **kwargs})


def test_a_benchmark_nobody_reaches_asks_for_explicit_goals():
    never = OpenLoopEnvironment("MountainCarContinuous-v0", horizon=20, benchmark_movements=5, outcomes={
        "far": Outcome(sgim.OutcomeSpace([5.0], [6.0]), lambda t: t.final[:1])})
    with pytest.raises(ValueError, match=re.escape("Outcome(benchmark=...)")):
        never.benchmark()


def test_a_teacher_can_demonstrate_on_the_adapter(car):
    teacher = sgim.Teacher("pumper", policies=[REACHES_THE_FLAG, [1.0, -1.0, 1.0, 1.0]], env=car)
    assert teacher.spaces == ["final", "swing", "arrival"]             # both demonstrations reach the flag
    learner = sgim.SGIMACTS(car, [teacher], config=sgim.Config(strategies=["mimic:pumper"]), seed=0).run(100)
    assert len(learner.memory) == 100 and learner.memory.count("arrival") > 10    # mimicry reaches it too


def test_sgim_learns_mountain_car_and_writes_records(tmp_path):
    experiment = Experiment(conditions=("random", "sagg-riac"), seeds=(0,), movements=300, eval_every=100,
                            environment={"factory": "sgim.envs.gym:mountain_car",
                                         "params": {"benchmark_movements": 100}},
                            teachers={"factory": "none", "seed": 0, "params": {}})
    result = sweep(experiment, tmp_path / "car", jobs=1, show_progress=False)
    assert len(result.ran) == 2
    evaluations = load_runs(tmp_path / "car", "evaluations").sort_values(["condition", "movements"])
    types = ["final", "swing", "arrival"]
    assert list(evaluations.columns) == ["condition", "seed", "movements", *types, "mean",
                                         *(f"explored_{t}" for t in types)]
    assert evaluations["movements"].tolist() == [0, 100, 200, 300] * 2
    final = evaluations[evaluations["movements"] == 300]
    assert (final["mean"] < 0.2).all() and (evaluations[evaluations["movements"] == 0]["mean"] == 1.0).all()
    episodes = load_runs(tmp_path / "car", "episodes")
    assert set(episodes["outcome_space"]) <= {"final", "swing", "arrival"} and episodes["movements"].max() == 300


def test_the_adapter_takes_an_environment_instance_too():
    adapted = OpenLoopEnvironment(gymnasium.make("Pendulum-v1"), outcomes=PENDULUM_ANGLE, segments=1, horizon=5)
    assert adapted.horizon == 5 and adapted.rollout(np.zeros(1)).steps == 5
    with pytest.raises(ValueError, match="make_kwargs"):
        OpenLoopEnvironment(gymnasium.make("Pendulum-v1"), outcomes=PENDULUM_ANGLE, horizon=5, make_kwargs={"g": 9.81})
