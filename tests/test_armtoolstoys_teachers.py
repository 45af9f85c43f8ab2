"""ArmToolsToys's teachers: the stick users demonstrate their toy, the hand-only teacher touches no stick."""

import numpy as np
import pytest

import sgim
from sgim.envs import ArmToolsToys
from sgim.experiment.spec import build_teachers
from sgim.teachers.armtoolstoys import armtoolstoys_teachers


@pytest.fixture(scope="module")
def env():
    return ArmToolsToys()


@pytest.fixture(scope="module")
def teachers(env):
    return {t.name: t for t in armtoolstoys_teachers(env, seed=0, stick_cell=0.4, hand_cell=0.4)}


def _moved(out, env, name):
    return not np.array_equal(out[name], env.execute(np.zeros(20))[name])


@pytest.mark.parametrize(("teacher", "toy", "other"), [("stick1_user", "magnet1", "scratch1"),
                                                         ("stick2_user", "scratch1", "magnet1")])
def test_a_stick_user_demonstrates_its_toy_moved_near_the_goal_and_never_the_other(env, teachers, teacher, toy,
                                                                                 other):
    moved = [o[toy] for o in teachers[teacher].outcomes if _moved(o, env, toy)]
    assert len(moved) > 5
    goal = moved[len(moved) // 2] + 0.02                      # near a demonstrated trajectory of the toy
    demo = teachers[teacher].demonstrate(toy, goal, np.random.default_rng(0))
    out = env.execute(demo.policy)
    assert demo.space == toy and np.array_equal(out[toy], demo.outcome) and _moved(out, env, toy)
    assert np.linalg.norm(demo.outcome - goal) <= np.linalg.norm(moved[len(moved) // 2] - goal) + 1e-12
    assert not any(_moved(o, env, other) for o in teachers[teacher].outcomes)


def test_the_hand_only_teacher_moves_the_hand_and_no_stick(env, teachers):
    outs = teachers["hand_only"].outcomes
    assert len(outs) > 10
    assert not any(_moved(o, env, "stick1") or _moved(o, env, "stick2") for o in outs)
    assert len(np.unique(np.array([o["hand"][12:14] for o in outs]), axis=0)) == len(outs)


def test_the_teachers_are_named_in_an_experiment_file_and_sgim_acts_asks_them(env):
    built = build_teachers({"factory": "armtoolstoys", "seed": 0, "params": {"stick_cell": 0.5, "hand_cell": 0.5}},
                           env)
    assert [t.name for t in built] == ["stick1_user", "stick2_user", "hand_only"]
    learner = sgim.SGIMACTS(env, built, seed=0).run(300)
    assert learner.condition == "sgim-acts" and len(learner.strategies) == 7
    assert learner.history["teacher"].ne("").any()
    with pytest.raises(TypeError, match="ArmToolsToys"):
        armtoolstoys_teachers(sgim.envs.PlanarArm())
