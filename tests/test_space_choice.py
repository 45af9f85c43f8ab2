"""The baselines' strategy level: outcome space uniformly, by ε-greedy progress, or one flat space."""

import numpy as np
import pytest

import sgim
from sgim.experiment.spec import Experiment, SpecError
from sgim.flat import FLAT, FlatOutcomes
from sgim.space_choice import SpaceChoice


class Line:
    """θ ∈ [-1, 1]²: outcome 'a' = θ, outcome 'b' = (θ₀,) (a 2-D and a 1-D space)."""

    policy_space = sgim.Box([-1, -1], [1, 1])
    outcome_spaces = {"a": sgim.OutcomeSpace([-1, -1], [1, 1]), "b": sgim.OutcomeSpace([-1], [1])}

    def execute(self, theta):
        return {"a": np.array(theta, dtype=float), "b": np.array([theta[0]])}

    def benchmark(self):
        return {"a": np.zeros((1, 2)), "b": np.zeros((1, 1))}


def test_space_choice_values_are_validated_with_the_field_named():
    with pytest.raises(sgim.ConfigError, match="space_choice"):
        sgim.Config(space_choice="softmax")
    with pytest.raises(sgim.ConfigError, match="space_epsilon"):
        sgim.Config(space_choice="progress", space_epsilon=1.5)
    with pytest.raises(sgim.ConfigError, match="'autonomous' strategies only"):
        sgim.Config(strategies=["mimic:t"], space_choice="flat")


def test_random_space_choice_draws_every_space_and_goals_uniform_in_it():
    learner = sgim.SGIMACTS(Line(), [], sgim.Config(strategies=["autonomous"], space_choice="random"), seed=0)
    learner.run(4000)
    history = learner.history
    assert set(history["mode"]) == {0}
    assert 0.42 < (history["outcome_space"] == "a").mean() < 0.58
    assert history.loc[history.outcome_space == "b", "goal_1"].isna().all()


def test_progress_is_the_gain_over_the_outcome_reached_for_the_nearest_earlier_goal():
    spaces = Line.outcome_spaces
    level = SpaceChoice(spaces, sgim.Config(space_choice="progress", space_progress_rate=0.5))
    assert level.update("a", np.array([0.0, 0.0]), np.array([0.3, 0.4])) == 0.0    # first goal: no progress
    far = level.update("a", np.array([0.9, 0.9]), np.array([0.9, 0.5]))           # s′ = (0.3, 0.4)
    expected = (np.linalg.norm([0.6, 0.5]) - 0.4) / 2
    assert far == pytest.approx(expected)
    assert level.interest()["a"] == pytest.approx(0.5 * expected) and level.interest()["b"] == 0.0
    assert level.update("b", np.array([0.2]), None) == 0.0 and level.goals["b"].n == 0


def test_progress_choice_is_greedy_on_interest_except_with_probability_epsilon():
    spaces = Line.outcome_spaces
    rng = np.random.default_rng(0)
    greedy = SpaceChoice(spaces, sgim.Config(space_choice="progress", space_epsilon=0.0))
    greedy.average["b"] = -0.2                                       # |EMA|: a falling competence is interesting
    assert {greedy.choose(rng).space for _ in range(50)} == {"b"}
    exploring = SpaceChoice(spaces, sgim.Config(space_choice="progress", space_epsilon=0.2))
    exploring.average["b"] = 0.1
    share = np.mean([exploring.choose(rng).space == "a" for _ in range(4000)])
    assert share == pytest.approx(0.1, abs=0.02)                    # ε / 2 spaces


def test_flat_outcomes_concatenate_every_space_in_order():
    flat = FlatOutcomes(Line())
    out = flat.execute(np.array([0.5, -0.25]))
    np.testing.assert_array_equal(out[FLAT], [0.5, -0.25, 0.5])
    assert flat.outcome_spaces[FLAT].dim == 3 and list(flat.outcome_spaces)[:2] == ["a", "b"]
    learner = sgim.SGIMACTS(Line(), [], sgim.Config(strategies=["autonomous"], space_choice="flat"), seed=1)
    learner.run(100)
    assert set(learner.history["outcome_space"]) == {FLAT}
    assert set(sgim.evaluate(learner, Line())) == {"a", "b", "mean"}
    shares = sgim.exploration.explored(learner)                       # the learner's own (wrapped) environment
    assert set(shares) == {"a", "b", FLAT} and shares["a"] == sgim.exploration.explored(learner, Line())["a"]


def test_a_progress_learner_restored_from_its_state_continues_exactly():
    config = sgim.Config(strategies=["autonomous"], space_choice="progress")
    straight = sgim.SGIMACTS(Line(), [], config, seed=3).run(400)
    first = sgim.SGIMACTS(Line(), [], config, seed=3).run(200)
    resumed = sgim.SGIMACTS(Line(), [], config, seed=3).restore(*first.state()).run(200)
    assert straight.history.equals(resumed.history)
    assert straight.strategy_level.average == resumed.strategy_level.average


def test_a_condition_table_may_set_its_own_learner_fields():
    amb = {"name": "amb", "strategies": ["autonomous"], "learner": {"space_choice": "progress"}}
    experiment = Experiment(conditions=("sagg-riac", amb), seeds=(0,), learner={"nb_actions": 5}, eval_every=10)
    config = experiment.condition_config("amb", [])
    assert (config.space_choice, config.nb_actions, config.strategies) == ("progress", 5, ("autonomous",))
    assert experiment.condition_config("sagg-riac", []).space_choice == "interest"
    with pytest.raises(SpecError, match=r"amb.*space_choice"):
        Experiment(conditions=({**amb, "learner": {"space_choice": "best"}},), seeds=(0,)).condition_config("amb", [])
    with pytest.raises(SpecError, match="learner"):
        Experiment(conditions=({**amb, "learner": {"strategies": ["random"]}},), seeds=(0,))
