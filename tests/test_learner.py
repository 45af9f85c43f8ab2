"""The learner: episodes, budgets, determinism, and the statistical sanity checks of goal babbling."""

import numpy as np
import pandas as pd
import pytest
from scipy.stats import mannwhitneyu

import sgim
from sgim.config import ConfigError


def by_name(teachers, *names):
    return [t for t in teachers if t.name in names]


def test_default_strategies_are_autonomous_plus_mimic_and_emulate_of_each_teacher(env, teachers):
    learner = sgim.SGIMACTS(env, teachers)
    assert [s.name for s in learner.strategies] == [
        "autonomous", "mimic:thrower", "emulate:thrower", "mimic:placer", "emulate:placer",
        "mimic:placer_miscorresponding", "emulate:placer_miscorresponding"]
    assert learner.condition == "sgim-acts"


@pytest.mark.parametrize("strategies, condition", [
    (["random"], "random"), (["autonomous"], "sagg-riac"), (["mimic:placer"], "mimic:placer"),
    (["emulate:thrower"], "emulate:thrower")])
def test_baselines_are_the_same_learner_with_another_strategy_list(env, teachers, strategies, condition):
    learner = sgim.SGIMACTS(env, teachers, sgim.Config(strategies=strategies), seed=0).run(50)
    assert learner.condition == condition
    assert set(learner.history["strategy"]) == set(strategies)


@pytest.mark.parametrize("nb_actions", [1, 3, 7, 10, 20])
@pytest.mark.parametrize("n", [1, 25, 99])
def test_run_spends_exactly_n_movements_whatever_nb_actions(env, teachers, nb_actions, n):
    learner = sgim.SGIMACTS(env, teachers, sgim.Config(nb_actions=nb_actions), seed=1)
    learner.run(n)
    assert len(learner.memory) == n == learner.movements
    assert learner.history["movements"].iloc[-1] == n
    assert np.all(np.diff(learner.history["movements"]) <= nb_actions)


def test_run_can_continue(env, teachers):
    whole = sgim.SGIMACTS(env, teachers, seed=4).run(300)
    parts = sgim.SGIMACTS(env, teachers, seed=4).run(100).run(200)
    pd.testing.assert_frame_equal(whole.history, parts.history)


def test_same_seed_gives_an_identical_history_and_another_seed_another(env, teachers):
    a = sgim.SGIMACTS(env, teachers, seed=7).run(600).history
    b = sgim.SGIMACTS(env, teachers, seed=7).run(600).history
    c = sgim.SGIMACTS(env, teachers, seed=8).run(600).history
    pd.testing.assert_frame_equal(a, b)
    assert not a[["goal_0", "gamma2"]].equals(c[["goal_0", "gamma2"]])


def test_history_has_the_spec_columns(env, teachers):
    history = sgim.SGIMACTS(env, teachers, seed=0).run(200).history
    assert list(history.columns) == [
        "condition", "seed", "episode", "movements", "strategy", "teacher", "request", "outcome_space", "mode",
        "goal_0", "goal_1", "gamma1", "gamma2", "progress", "leaf", "selected_space", "dropped"]
    assert history["episode"].tolist() == list(range(len(history)))
    autonomous = history[history["strategy"] == "autonomous"]
    assert (autonomous["teacher"] == "").all()
    social = history[history["strategy"].str.contains(":")]
    assert (social["teacher"] == social["strategy"].str.split(":").str[1]).all()
    place = history[history["outcome_space"] == "place"]
    assert place["goal_1"].isna().all() and place["goal_0"].notna().all()
    assert set(history["mode"]) <= {1, 2, 3}
    assert ((history["gamma1"] >= 0) & (history["gamma1"] <= 1) & (history["gamma2"] <= history["gamma1"])).all()


def test_mimicry_executes_the_perceived_demonstration_then_copies_within_epsilon(env, teachers):
    misc = by_name(teachers, "placer_miscorresponding")
    learner = sgim.SGIMACTS(env, misc, sgim.Config(strategies=["mimic:placer_miscorresponding"]), seed=2)
    learner.run(40)
    thetas = learner.memory.thetas.view()
    perceived = {row.tobytes() for row in misc[0].perceived}
    raw = {row.tobytes() for row in misc[0].policies}
    for start in range(0, 40, 10):
        first = thetas[start]
        assert first.tobytes() in perceived and first.tobytes() not in raw
        gap = np.abs(thetas[start + 1: start + 10] - first)
        assert gap.max() <= 0.05 + 1e-12 and gap.max() > 0


def test_emulation_takes_the_demonstrated_outcome_as_the_episode_goal(env, teachers):
    placer = by_name(teachers, "placer")
    learner = sgim.SGIMACTS(env, placer, sgim.Config(strategies=["emulate:placer"]), seed=3).run(300)
    history = learner.history
    demo_angles = {round(out["place"][0], 12) for out in placer[0].outcomes}
    demo_throws = {tuple(np.round(out["throw"], 12)) for out in placer[0].outcomes}
    for _, row in history.iterrows():
        if row["outcome_space"] == "place":
            assert round(row["goal_0"], 12) in demo_angles
        else:
            assert (round(row["goal_0"], 12), round(row["goal_1"], 12)) in demo_throws


def test_emulating_a_teacher_that_cannot_place_works_on_its_throws(env, teachers):
    thrower = by_name(teachers, "thrower")
    history = sgim.SGIMACTS(env, thrower, sgim.Config(strategies=["emulate:thrower"]), seed=0).run(500).history
    assert (history["outcome_space"] == "throw").all()
    assert set(history["selected_space"]) == {"throw", "place"}       # it was asked for both


def test_mode_one_draws_strategies_and_spaces_uniformly(env, teachers):
    config = sgim.Config(p1=1.0, p2=0.0, p3=0.0, nb_actions=1)
    history = sgim.SGIMACTS(env, teachers, config, seed=0).run(2100).history
    assert (history["mode"] == 1).all()
    counts = history["strategy"].value_counts()
    assert len(counts) == 7 and counts.min() > 230
    requested = history["strategy"].str.startswith("emulate")     # emulation may switch the space
    share = (history.loc[~requested, "outcome_space"] == "place").mean()
    assert 0.45 < share < 0.55


def test_mode_three_goals_lie_near_the_worst_goal_of_the_drawn_region(env, teachers):
    from sgim.strategy import select_goal_and_strategy

    config = sgim.Config(strategies=["autonomous"], p1=0.0, p2=0.0, p3=1.0)
    learner = sgim.SGIMACTS(env, [], config, seed=0).run(1000)
    rng = np.random.default_rng(5)
    near = 0
    for _ in range(300):
        choice = select_goal_and_strategy(learner.mapping, 1, config, rng)
        region = choice.region
        assert choice.mode == 3 and region.children is None
        assert np.all(choice.goal >= region.low) and np.all(choice.goal <= region.high)
        worst = learner.mapping.worst_goal(region, 0)
        spread = config.mode3_spread * env.outcome_spaces[region.space].width
        near += worst is not None and bool(np.all(np.abs(choice.goal - worst) <= 4 * spread))
    assert near > 250                   # Gaussian around the worst goal (4σ), clipped to the region


def test_nearest_neighbour_infer_is_the_nearest_outcomes_policy(env, teachers):
    learner = sgim.SGIMACTS(env, teachers, sgim.Config(inverse_model="nn"), seed=0).run(500)
    goal = np.array([2.0, 3.0])
    theta = learner.infer("throw", goal)
    index = learner.memory.index["throw"]
    nearest = np.argmin(env.outcome_spaces["throw"].distance(index.points.view(), goal))
    assert np.array_equal(theta, learner.memory.thetas[index.ids[nearest]])


def test_infer_before_any_placing_is_a_lookup_error(env):
    learner = sgim.SGIMACTS(env, [], sgim.Config(strategies=["autonomous"]))
    with pytest.raises(LookupError, match="no movement has produced a 'place' outcome"):
        learner.infer("place", np.array([0.0]))
    with pytest.raises(ValueError, match="unknown outcome space 'lift'"):
        learner.infer("lift", np.array([0.0]))


def test_evaluate_is_one_before_learning_and_leaves_the_learner_untouched(env, teachers):
    learner = sgim.SGIMACTS(env, teachers, seed=0)
    assert sgim.evaluate(learner, env) == {"throw": 1.0, "place": 1.0, "mean": 1.0}
    learner.run(300)
    state = learner.rng.bit_generator.state
    errors = sgim.evaluate(learner, env)
    assert learner.rng.bit_generator.state == state and len(learner.memory) == 300
    assert 0 < errors["throw"] < 1 and errors["mean"] == pytest.approx((errors["throw"] + errors["place"]) / 2)


def test_lwlr_interpolates_the_placers_demonstrations_exactly(env, teachers):
    """The placer's policies lie on one line of policy space: LWLR's policy-space kernel keeps to that family,
    so L⁻¹ of an angle between demonstrations places there (to the ridge's bias); the nearest neighbour can
    only repeat one."""
    placer = by_name(teachers, "placer")
    angles = np.array([out["place"][0] for out in placer[0].outcomes])
    goal = np.array([(angles[10] + angles[11]) / 2])
    for model, expected_gap in (("lwlr", 2e-4), ("nn", 0.09)):        # lwlr: only the ridge biases it
        learner = sgim.SGIMACTS(env, placer, sgim.Config(inverse_model=model, strategies=["mimic:placer"]))
        learner.memory.thetas.extend(placer[0].policies)
        for i, out in enumerate(placer[0].outcomes):
            for name, value in out.items():
                learner.memory.index[name].add(value, i)
        reached = env.execute(learner.infer("place", goal))
        gap = abs(reached["place"][0] - goal[0])
        assert (gap < expected_gap) if model == "lwlr" else (gap > expected_gap)


def test_lwlr_without_the_policy_kernel_blends_unrelated_policies(env, teachers):
    """The plain outcome-space LWLR (SPEC's wording) averages redundant neighbours: worse than both."""
    errors = {width: sgim.evaluate(sgim.SGIMACTS(env, [], sgim.Config(strategies=["random"], lwlr_policy_width=width),
                                                 seed=0).run(2000), env)["throw"] for width in (0.0, 0.1)}
    assert errors[0.0] > 3 * errors[0.1]


def test_lwlr_inverse_model_runs_and_is_deterministic(env, teachers):
    config = sgim.Config(inverse_model="lwlr")
    a = sgim.SGIMACTS(env, teachers, config, seed=5).run(300)
    b = sgim.SGIMACTS(env, teachers, config, seed=5).run(300)
    pd.testing.assert_frame_equal(a.history, b.history)
    assert sgim.evaluate(a, env) == sgim.evaluate(b, env)


def test_sagg_riac_throws_better_than_random_and_the_placer_helps_placing(env, teachers):
    """Fixed seeds, 2000 movements: one-sided Mann-Whitney over 5 seeds."""
    def errors(strategies, teachers_, kind):
        return [sgim.evaluate(sgim.SGIMACTS(env, teachers_, sgim.Config(strategies=strategies), seed=s)
                              .run(2000), env)[kind] for s in range(5)]
    placer = by_name(teachers, "placer")
    random_throw = errors(["random"], [], "throw")
    sagg_throw = errors(["autonomous"], [], "throw")
    assert mannwhitneyu(sagg_throw, random_throw, alternative="less").pvalue < 0.05
    sagg_place = errors(["autonomous"], [], "place")
    sgim_place = errors(None, placer, "place")
    assert mannwhitneyu(sgim_place, sagg_place, alternative="less").pvalue < 0.05


@pytest.mark.parametrize("changes, message", [
    ({"p1": 1.5}, r"p1 = 1.5 is invalid: expected a probability in \[0, 1\]"),
    ({"p1": 0.1}, "p1 \\+ p2 \\+ p3 = 1.05 is invalid: expected probabilities summing to 1"),
    ({"nb_actions": 0}, "nb_actions = 0 is invalid: expected an integer >= 1"),
    ({"g_max": 2.5}, "g_max = 2.5 is invalid"),
    ({"alpha_p": -1}, "alpha_p = -1 is invalid: expected a positive number"),
    ({"progress": "sigmoid"}, "progress = 'sigmoid' is invalid: expected one of 'tanh', 'cosh'"),
    ({"inverse_model": "gp"}, "inverse_model = 'gp' is invalid"),
    ({"strategies": ["imitate:placer"]}, "unknown strategy 'imitate:placer'"),
    ({"strategies": []}, "at least one strategy"),
    ({"strategies": "autonomous"}, "a list of strategy names"),
    ({"kappa_mimic": 0}, "kappa_mimic = 0 is invalid"),
    ({"epsilon": float("nan")}, "epsilon = nan is invalid"),
])
def test_config_rejects_bad_values_naming_the_field(changes, message):
    with pytest.raises(ConfigError, match=message):
        sgim.Config(**changes)


def test_unknown_teacher_is_rejected_when_the_learner_is_built(env, teachers):
    with pytest.raises(ConfigError, match=r"mimic:teacher4.*among \['placer', 'placer_miscorresponding', 'thrower'\]"):
        sgim.SGIMACTS(env, teachers, sgim.Config(strategies=["mimic:teacher4"]))


def test_config_from_dict_rejects_unknown_keys():
    with pytest.raises(ConfigError, match="nbA"):
        sgim.Config.from_dict({"nbA": 10})
    assert sgim.Config.from_dict({"nb_actions": 5}).nb_actions == 5


def test_config_round_trips_through_plain_values():
    config = sgim.Config(strategies=["autonomous", "mimic:placer"], kappa_mimic=4.0)
    assert sgim.Config.from_dict(config.to_dict()) == config


def test_goal_directed_episode_starts_with_the_inverse_model_then_steps_nelder_mead(env):
    from sgim.policy import level

    learner = sgim.SGIMACTS(env, [], sgim.Config(strategies=["autonomous"], p1=1.0, p2=0.0, p3=0.0), seed=0)
    learner.run(500)
    goal = np.array([3.0, 4.0])
    expected_first = learner.infer("throw", goal)
    before = len(learner.memory)
    searches = []
    original = level.LocalSearch.__init__

    def spy(self, *args, **kwargs):
        original(self, *args, **kwargs)
        searches.append(self)

    level.LocalSearch.__init__ = spy
    try:
        for _ in range(30):
            learner.policy.goal_directed("throw", goal, 10)
    finally:
        level.LocalSearch.__init__ = original
    assert np.array_equal(learner.memory.thetas[before], expected_first)          # movement 1 is L⁻¹(τg)
    assert len(learner.memory) == before + 300
    assert sum(s.simplex is not None for s in searches) >= 10                     # k = 3: Nelder–Mead steps


def test_a_movement_without_the_goals_type_scores_one(env):
    from sgim.policy.level import Competence

    learner = sgim.SGIMACTS(env, [], sgim.Config(strategies=["random"]), seed=0)
    competence = Competence(learner.memory, "place", np.array([0.5]), 5)
    score = learner.policy._store(np.full(14, 0.9), env.execute(np.full(14, 0.9)), "place", np.array([0.5]),
                                  competence)
    assert score == 1.0 and competence.gamma == 1.0
