import math

import numpy as np
import pytest

import sgim
from sgim.teachers.paper import N_PLACER_DEMOS, placer_policies


def test_placer_places_every_requested_angle_with_null_velocity(env):
    angles = np.linspace(-math.pi + 0.01, math.pi, 101)
    thetas = placer_policies(env, angles)
    sim = env.simulate(thetas)
    assert np.max(np.abs(sim["velocity"])) <= 1e-9
    gap = env.outcome_spaces["place"].difference(sim["angle"][:, None], angles[:, None])
    assert np.max(np.abs(gap)) <= 1e-9
    nonzero = angles != 0
    assert np.all(thetas[nonzero, 10] != 0) and np.all(thetas[nonzero, 12] != 0)   # φ̈₆, φ̈₇


def test_paper_teachers_names_and_sizes(teachers):
    assert [t.name for t in teachers] == ["thrower", "placer", "placer_miscorresponding"]
    thrower, placer, misc = teachers
    assert thrower.spaces == ["throw"]
    assert len(placer) == N_PLACER_DEMOS and set(placer.spaces) == {"throw", "place"}
    assert np.array_equal(placer.policies, misc.policies)


def test_miscorresponding_placer_demonstrations_do_not_place_as_perceived(env, teachers):
    _, placer, misc = teachers
    assert np.max(np.abs(env.simulate(placer.perceived)["velocity"])) <= 1e-9
    assert np.all(np.abs(env.simulate(misc.perceived)["velocity"]) >= env.v_max)
    np.testing.assert_array_equal(misc.perceived[:, 10], -placer.policies[:, 10])
    np.testing.assert_array_equal(misc.perceived[:, 12], -placer.policies[:, 12])


def test_placer_answers_with_the_nearest_angle(teachers):
    placer = teachers[1]
    rng = np.random.default_rng(0)
    demo = placer.demonstrate("place", np.array([1.0]), rng)
    angles = np.array([out["place"][0] for out in placer.outcomes])
    assert demo.space == "place"
    assert demo.outcome[0] == pytest.approx(angles[np.argmin(np.abs(angles - 1.0))])


def test_nearest_demonstration_uses_the_angular_distance(teachers):
    placer = teachers[1]
    demo = placer.demonstrate("place", np.array([math.pi]), np.random.default_rng(0))
    angles = np.array([out["place"][0] for out in placer.outcomes])
    wrapped = np.abs((angles - math.pi + math.pi) % (2 * math.pi) - math.pi)
    assert demo.outcome[0] == pytest.approx(angles[np.argmin(wrapped)])


def test_thrower_asked_to_place_returns_random_throws(teachers):
    thrower = teachers[0]
    rng = np.random.default_rng(1)
    demos = [thrower.demonstrate("place", np.array([0.3]), rng) for _ in range(30)]
    assert all(d.space == "throw" for d in demos)
    assert len({d.policy.tobytes() for d in demos}) > 10


def test_thrower_covers_the_throwing_box(env, teachers):
    thrower = teachers[0]
    throws = np.array([out["throw"] for out in thrower.outcomes])
    assert env.outcome_spaces["throw"].contains(throws).all()
    cells = {tuple(np.floor(t).astype(int)) for t in throws}
    assert len(cells) == len(thrower)                          # one demonstration per cell
    assert len(thrower) >= 60


def test_same_seed_gives_identical_teachers_and_another_seed_another_thrower(env, teachers):
    again = sgim.teachers.paper_teachers(env, seed=0)
    for a, b in zip(teachers, again, strict=True):
        assert np.array_equal(a.policies, b.policies) and np.array_equal(a.perceived, b.perceived)
    other = sgim.teachers.paper_teachers(env, seed=1)
    assert not np.array_equal(other[0].policies, teachers[0].policies)
    assert np.array_equal(other[1].policies, teachers[1].policies)


def test_teacher_rejects_demonstrations_outside_the_box(env):
    with pytest.raises(ValueError, match=r"demonstrations \[1\] are outside the policy box"):
        sgim.Teacher("bad", np.array([np.zeros(14), np.full(14, 2.0)]), env=env)


def test_teacher_rejects_demonstrations_that_produce_nothing(env):
    spaces = env.outcome_spaces
    with pytest.raises(ValueError, match="produce no outcome"):
        sgim.Teacher("mute", np.zeros((2, 14)), outcomes=[{"throw": [1, 1]}, {}], outcome_spaces=spaces)


@pytest.mark.parametrize("name", ["", "a:b", "has space", 3])
def test_teacher_names_must_fit_in_strategy_names(env, name):
    with pytest.raises(ValueError, match="teacher name"):
        sgim.Teacher(name, np.zeros((1, 14)), env=env)


def test_given_outcomes_are_used_without_executing():
    spaces = {"hand": sgim.OutcomeSpace([0, 0], [1, 1])}
    teacher = sgim.Teacher("t", np.zeros((2, 3)), outcomes=[{"hand": [0.1, 0.1]}, {"hand": [0.9, 0.9]}],
                           outcome_spaces=spaces)
    assert teacher.demonstrate("hand", np.array([0.8, 0.8]), np.random.default_rng(0)).outcome.tolist() == [0.9, 0.9]
