"""The engine: progress is bounded, no region is narrower than the minimum, an untried pair has a defined
interest, a request that brings no demonstration is evidence about the teacher, and a teacher's budget and
spacing are respected (docs/decisions/engine.md)."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import sgim
from sgim.outcome import InterestMapping, progress

LINE = {"line": sgim.OutcomeSpace([0.0], [1.0])}


class Person(sgim.Teacher):
    """A scripted person: answers its first ``answers`` requests as a scripted teacher would, then gives none."""

    def __init__(self, name, policies, env, answers, reason="declined", **limits):
        super().__init__(name, policies, env=env, kappa=4.0)
        self.answers, self.reason, self.asked = answers, reason, 0
        for key, value in limits.items():
            setattr(self, key, value)

    def demonstrate(self, space, goal, rng):
        self.asked += 1
        if self.asked > self.answers:
            return sgim.NoDemonstration(self.reason)
        return super().demonstrate(space, goal, rng)


@pytest.fixture(scope="module")
def demos(teachers):
    return np.vstack([teachers[0].policies, teachers[1].policies])      # what the thrower and the placer show


@given(gamma1=st.floats(0, 1), gamma2=st.floats(0, 1), n=st.integers(1, 1000),
       alpha=st.floats(1e-3, 1e9, allow_subnormal=False))
def test_progress_is_finite_and_bounded_for_any_jump(gamma1, gamma2, n, alpha):
    value = progress(gamma1, gamma2, n, alpha)
    assert math.isfinite(value) and -1.0 <= value <= 1.0
    assert math.isfinite(progress(gamma1, gamma2, n, alpha, "cosh"))
    if gamma2 <= gamma1:                              # competence never falls: the default form is then >= 0
        assert value >= 0.0


def test_the_first_outcome_of_a_type_scores_at_most_one_not_ten_to_the_forty():
    assert progress(1.0, 0.05, 10, 1000.0) == pytest.approx(1.0)
    assert progress(1.0, 0.05, 10, 1000.0, "cosh") > 1e40


@given(st.lists(st.sampled_from([0.2, 0.2000001, 0.7, 0.70000001]), min_size=40, max_size=120),
       st.integers(0, 2**32 - 1))
def test_no_leaf_is_narrower_than_the_minimum_even_for_repeated_goals(goals, seed):
    config = sgim.Config(g_max=3, min_region_width=0.01)
    mapping = InterestMapping(LINE, [1.0, 2.0], config)
    rng = np.random.default_rng(seed)
    for i, g in enumerate(goals):
        mapping.update("line", i % 2, np.array([g]), 0.5, float(rng.random()), rng)
    for region in mapping.regions:
        if region.children is None:
            assert (region.high - region.low)[0] >= 0.01 - 1e-12


def test_no_leaf_of_a_run_is_narrower_than_the_minimum(env, teachers):
    learner = sgim.SGIMACTS(env, teachers, seed=4).run(3000)
    for region in learner.mapping.regions:
        if region.children is None:
            space = env.outcome_spaces[region.space]
            assert np.all(region.high - region.low >= learner.config.min_region_width * space.width - 1e-12)


def test_an_untried_pair_takes_the_mean_interest_of_the_known_ones():
    mapping = InterestMapping({"a": sgim.OutcomeSpace([0.0], [1.0]), "b": sgim.OutcomeSpace([0.0], [1.0])},
                              [1.0, 1.0], sgim.Config())
    rng = np.random.default_rng(0)
    mapping.update("a", 0, np.array([0.5]), 0.5, 0.6, rng)
    mapping.update("a", 1, np.array([0.5]), 0.5, 0.2, rng)
    root_b = mapping.tree("b", 0).root.id
    assert mapping.untried[root_b].all() and not mapping.untried[mapping.tree("a", 0).root.id].any()
    assert mapping.interest[root_b].tolist() == pytest.approx([0.4, 0.4])
    draws = [mapping.draw_pair(rng)[0].space for _ in range(3000)]
    # weights v − min: a/0 → 0.4, a/1 → 0, b/0 and b/1 → 0.2 each: b is drawn half of the time
    assert 0.46 < draws.count("b") / 3000 < 0.54


def test_a_child_without_goals_of_a_strategy_inherits_its_parents_interest():
    mapping = InterestMapping(LINE, [1.0, 1.0], sgim.Config(g_max=3))
    rng = np.random.default_rng(1)
    mapping.update("line", 1, np.array([0.11]), 0.5, 0.4, rng)
    for g in (0.1, 0.12, 0.15, 0.18):
        mapping.update("line", 0, np.array([g]), 0.5, 0.8, rng)
    root = mapping.tree("line", 0).root
    assert root.children is not None
    right = root.children[1] if root.children[0].members[1] else root.children[0]
    assert right.members[1] == [] and mapping.interest[right.id, 1] == pytest.approx(0.4)
    assert not mapping.untried[right.id, 1]


def scripted_person_run(env, teachers, demos, answers, movements, seed, alone=False, reason="declined", **limits):
    person = Person("human", demos, env, answers, reason, **limits)
    learner = sgim.SGIMACTS(env, [person] if alone else [*teachers, person], seed=seed)
    learner.run(movements)
    return learner, person


def test_a_declined_request_is_recorded_with_the_strategy_asked(env, teachers, demos):
    learner, person = scripted_person_run(env, teachers, demos, answers=0, movements=1500, seed=0, alone=True)
    history = learner.history
    asked = history[history["teacher"] == "human"]
    assert len(asked) == person.asked > 0
    assert set(asked["request"]) == {"declined"}
    assert set(asked["strategy"]) <= {"mimic:human", "emulate:human"}
    assert set(history.loc[history["teacher"] == "", "request"]) == {""}
    assert learner.requests.counts["human"]["declined"] == person.asked


#: the documented bound (docs/decisions/engine.md): once a person stops answering, at most this share of the
#: episodes from the 50th after their last answer on asks them (seen: 1–6 % on seeds 0–2)
DECLINED_SHARE = 0.12


@pytest.mark.parametrize("alone", [False, True], ids=["with-the-paper-teachers", "alone"])
def test_a_teacher_who_stops_answering_is_soon_seldom_asked(env, teachers, demos, alone):
    learner, person = scripted_person_run(env, teachers, demos, answers=20, movements=6000, seed=1, alone=alone)
    history = learner.history
    asked = (history["teacher"] == "human").to_numpy()
    last_answer = int(np.flatnonzero((history["request"] == "answered").to_numpy() & asked).max())
    later = asked[last_answer + 50:]
    assert len(later) >= 200 and later.mean() <= DECLINED_SHARE, (later.mean(), person.asked)
    assert learner.requests.availability["human"] < 0.1


def test_a_teacher_that_times_out_is_treated_like_one_that_declines(env, teachers, demos):
    learner, _ = scripted_person_run(env, teachers, demos, answers=0, movements=1000, seed=2, reason="timed out")
    assert learner.requests.counts["human"]["timed out"] > 0
    assert learner.requests.availability["human"] < 1.0
    kappa = dict(zip([s.name for s in learner.strategies], learner.mapping.kappa, strict=True))
    assert kappa["mimic:human"] == pytest.approx(4.0 / learner.requests.availability["human"])
    assert kappa["mimic:thrower"] == 2.0                      # the scripted teachers always answer


def test_a_teachers_budget_is_never_exceeded_and_its_spacing_is_kept(env, teachers, demos):
    learner, person = scripted_person_run(env, teachers, demos, answers=10**6, movements=4000, seed=3,
                                          budget=12, spacing=100)
    history = learner.history
    asked = history[history["teacher"] == "human"]
    assert (asked["request"] == "answered").sum() == person.asked == 12      # every request answered, 12 in all
    starts = (asked["movements"] - learner.config.nb_actions).to_numpy()
    assert np.all(np.diff(starts) >= 100)


def test_a_learner_whose_only_teacher_is_spent_explores_without_asking(env, demos):
    person = Person("human", demos, env, answers=10**6, budget=3)
    learner = sgim.SGIMACTS(env, [person], sgim.Config(strategies=["mimic:human"]), seed=0).run(500)
    history = learner.history
    assert person.asked == 3 and (history["request"] == "not asked").sum() == len(history) - 3


def test_an_emulation_whose_demonstration_lands_elsewhere_credits_the_chosen_pair_with_zero(env, teachers):
    learner = sgim.SGIMACTS(env, teachers, sgim.Config(strategies=["emulate:placer"]), seed=5).run(400)
    trees = learner.mapping.trees.values()
    credited = sum(tree.goals.n for tree in trees)
    zeros = sum(np.count_nonzero(tree.progress.view() == 0.0) for tree in trees)
    # one credit per episode for τd, plus one zero for each episode whose τg's leaf was another one
    assert credited > learner.episodes and zeros >= credited - learner.episodes


def test_a_restored_learner_with_a_declining_teacher_continues_exactly(env, teachers, demos):
    def make():
        return sgim.SGIMACTS(env, [*teachers, Person("human", demos, env, answers=5)], seed=7)

    straight = make().run(1400)
    first = make().run(700)
    resumed = make()
    resumed.teachers["human"].asked = first.teachers["human"].asked
    resumed.restore(*first.state()).run(700)
    assert straight.history.equals(resumed.history)
    assert straight.requests.counts == resumed.requests.counts


def test_a_mode_three_goal_lies_inside_the_region_drawn():
    space = sgim.OutcomeSpace([0.0], [1.0])
    region = InterestMapping({"line": space}, [1.0], sgim.Config()).tree("line", 0).root
    region.high = np.array([0.5])
    assert region.clip(np.array([0.5]))[0] < 0.5 and region.clip(np.array([-1.0]))[0] == 0.0
