"""PenJoysticks pinned on closed forms and scripted moves: kinematics, grasping, holding, releasing, the game that
needs two primitives, sequences as folds of ``step``, the teachers and the benchmark."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import sgim
from sgim.envs import PenJoysticks
from sgim.envs import pen_joysticks_moves as moves
from sgim.envs import pen_joysticks_world as world
from sgim.envs.pen_joysticks import draw_decomposition, game_decomposition
from sgim.experiment.spec import build_environment, build_teachers
from sgim.teachers import ProceduralTeacher
from sgim.teachers.pen_joysticks import pen_joysticks_procedural_teachers, pen_joysticks_teachers

STAY = np.r_[world.REST_POSTURE, np.zeros(6)]       # final angles = rest, no via: the arm does not move
primitives = arrays(float, 9, elements=st.floats(-1.0, 1.0, allow_nan=False))


@pytest.fixture(scope="module")
def env():
    return PenJoysticks()


@pytest.fixture(scope="module")
def teachers(env):
    return {t.name: t for t in pen_joysticks_teachers(env)}


def _state(pen=world.PEN_REST, handles=world.HANDLES_REST, posture=world.REST_POSTURE):
    """One sequence's state with the objects placed by hand, nothing grasped yet."""
    return world.State(np.array(posture, float), np.concatenate([np.reshape(pen, (1, 2)), handles]),
                       np.zeros(3, bool), np.zeros(4))


def _to(posture):
    """The primitive going to ``posture`` with no via weights."""
    return np.r_[posture, np.zeros(6)]


def test_the_tip_is_the_sum_of_the_links_with_cumulated_angles():
    np.testing.assert_allclose(world.tip(world.REST_POSTURE), [0.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(world.tip(np.zeros(3)), [1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(world.tip(np.array([0.5, 0.5, 0.0])), [-0.5, 0.5], atol=1e-15)     # elbow bent left
    np.testing.assert_allclose(world.tip(np.array([0.0, 1.0, 0.0])), [0.0, 0.0], atol=1e-15)      # folded on the base


def test_a_sequence_starts_at_rest_with_only_the_tip_produced(env):
    assert env.initial_state().grasped.tolist() == [False, False, False]
    out = env.execute(STAY)
    assert list(out) == ["tip"]
    np.testing.assert_allclose(out["tip"], [0.0, 1.0], atol=1e-15)


def test_a_primitive_starts_at_its_start_posture_and_ends_exactly_at_its_final_angles():
    start = np.array([[0.2, -0.3, 0.7]])
    theta = np.array([[-0.4, 0.9, 0.1, 0.8, -1.0, 0.3, 0.5, -0.6, 1.0]])
    path = world.postures(start, theta)[0]
    assert path.shape == (50, 3)
    assert np.array_equal(path[0], start[0]) and np.array_equal(path[-1], theta[0, :3])
    tau = 20 / 49
    smooth = 3 * tau ** 2 - 2 * tau ** 3
    via = 0.5 * (theta[0, 3::2] * np.sin(np.pi * tau) + theta[0, 4::2] * np.sin(2 * np.pi * tau))
    np.testing.assert_allclose(path[20], np.clip(start[0] + (theta[0, :3] - start[0]) * smooth + via, -1, 1))


@pytest.mark.parametrize(("gap", "grasped"), [(0.019, True), (0.021, False)])
def test_the_pen_is_grasped_within_002_of_the_tip_and_carried_to_the_last_tip(env, gap, grasped):
    final = np.array([0.1, 0.3, -0.2])
    state = env.step(_state(pen=[-gap, 1.0]), _to(final))       # the tip starts at (0, 1) and moves right
    out = env.outcomes(state)
    assert ("pen" in out) is grasped and ("draw" in out) is grasped
    if grasped:
        np.testing.assert_allclose(out["pen"], world.tip(final), atol=1e-15)
        np.testing.assert_allclose(out["draw"], np.r_[0.0, 1.0, world.tip(final)], atol=1e-15)   # from the grasp
    else:
        np.testing.assert_array_equal(state.objects[0], [-gap, 1.0])


def test_the_pen_is_dropped_at_the_end_of_the_primitive_and_the_next_one_draws_a_new_stroke(env):
    carry, kept = moves.pen_moves(np.array([[0.4, 0.2]]))
    assert kept.tolist() == [0]
    first = env.step(env.initial_state(), carry[0])
    np.testing.assert_allclose(first.objects[0], [0.4, 0.2], atol=1e-12)        # dropped where the tip ended
    assert first.grasped[0]
    end = np.array([0.3, -0.2, 0.4])
    out = env.execute_sequence(np.stack([carry[0], _to(end)]))
    # the next primitive starts with the tip on the dropped pen: it takes it up and draws a new stroke from there
    np.testing.assert_allclose(out["draw"], np.r_[0.4, 0.2, world.tip(end)], atol=1e-12)
    np.testing.assert_allclose(out["pen"], out["tip"])


def test_a_joystick_follows_the_tip_projected_on_its_disc_and_stays_deflected_when_pushed_to_its_stop(env):
    push, kept = moves.joystick_moves(1, np.array([[-1.0, 0.0]]))                # j2 to its stop, facing j1
    assert kept.tolist() == [0]
    out = env.execute(push[0])
    np.testing.assert_allclose(out["j2"], [-1.0, 0.0], atol=1e-12)
    assert set(out) == {"tip", "j2"}
    np.testing.assert_allclose(np.linalg.norm(out["tip"] - world.LEVER_BASES[1]), moves.RIM_PUSH)
    later = env.execute_sequence(np.stack([push[0], STAY, _to([0.0, 0.2, 0.1])]))   # no spring: it stays
    np.testing.assert_allclose(later["j2"], out["j2"], atol=1e-15)


def test_a_joystick_released_with_the_tip_on_its_handle_is_taken_along_by_the_next_primitive(env):
    move, _ = moves.joystick_moves(0, np.array([[0.5, 0.0]]))
    away = _to([0.0, 0.0, 0.0])                                   # the tip goes to (1, 0), far out of j1's disc
    out = env.execute_sequence(np.stack([move[0], away]))
    offset = world.tip(np.zeros(3)) - world.LEVER_BASES[0]
    np.testing.assert_allclose(out["j1"], offset / np.linalg.norm(offset), atol=1e-12)   # on the rim towards it


def test_the_arm_holds_one_object_at_a_time(env):
    through_j2, _ = moves.joystick_moves(1, np.array([[0.0, 0.0]]))
    alone = env.execute(through_j2[0])
    assert set(alone) == {"tip", "j2"}
    out = env.outcomes(env.step(_state(pen=[0.0, 1.0]), through_j2[0]))    # the pen under the tip at the start
    assert set(out) == {"tip", "pen", "draw"}                              # passes j2's handle holding the pen
    np.testing.assert_allclose(out["pen"], alone["tip"], atol=1e-12)


@given(primitives)
def test_one_primitive_never_produces_the_game_nor_moves_two_objects(theta):
    out = PenJoysticks().execute(theta)
    assert "game" not in out
    assert sum(name in out for name in ("pen", "j1", "j2")) <= 1
    assert ("pen" in out) == ("draw" in out)


@pytest.mark.parametrize(("x", "y"), [(0.5, -0.5), (-0.75, 0.25), (1.0, -1.0)])
def test_two_primitives_moving_both_joysticks_put_the_character_at_j1_x_and_j2_y(env, teachers, x, y):
    space_a, goal_a, space_b, goal_b = game_decomposition(np.array([x, y]))
    assert (space_a, space_b) == ("j2", "j1")
    push = teachers["j2_user"].demonstrate("j2", goal_a, np.random.default_rng(0)).policy     # j2 to its stop
    move = teachers["j1_user"].demonstrate("j1", goal_b, np.random.default_rng(0)).policy
    out = env.execute_sequence(np.stack([push, move]))
    np.testing.assert_allclose(out["game"], [x, y], atol=1e-9)
    np.testing.assert_allclose(out["j1"], [x, 0.0], atol=1e-9)
    assert "game" not in env.execute_sequence(np.stack([move, move]))           # one joystick twice: no game


@given(st.lists(primitives, min_size=1, max_size=4), st.lists(st.integers(0, 3), min_size=4, max_size=4))
def test_a_sequence_is_its_primitives_folded_through_step_from_the_initial_state(thetas, scripted):
    env = PenJoysticks()
    # some primitives are scripted grasps, so that sequences hold, release and take objects up again
    shown = [moves.pen_primitives()[5], moves.joystick_primitives(0)[7], moves.joystick_primitives(1)[3]]
    thetas = np.array([shown[k - 1] if k else theta for theta, k in zip(thetas, scripted, strict=False)])
    state = env.initial_state()
    for theta in thetas:
        before = world.State(*(a.copy() for a in (state.posture, state.objects, state.grasped, state.stroke)))
        after = env.step(state, theta)
        assert all(np.array_equal(getattr(state, f), getattr(before, f)) for f in before.__dataclass_fields__)
        state = after
    folded, direct = env.outcomes(state), env.execute_sequence(thetas)
    assert folded.keys() == direct.keys() and all(np.array_equal(folded[k], direct[k]) for k in folded)
    for name, value in direct.items():
        assert env.outcome_spaces[name].contains(value)


def test_the_batched_forms_match_one_at_a_time(env):
    rng = np.random.default_rng(0)
    thetas = env.policy_space.sample(rng, 40)
    batch = env.execute_batch(thetas)
    sequences = [np.concatenate([thetas[i: i + 1], env.policy_space.sample(rng, i % 4)]) for i in range(40)]
    for theta, row, sequence, out in zip(thetas, batch, sequences, env.execute_sequences(sequences), strict=True):
        for one, other in ((env.execute(theta), env.execute_sequence(theta[None])), (env.execute(theta), row),
                           (env.execute_sequence(sequence), out)):
            assert one.keys() == other.keys()
            for key in one:
                np.testing.assert_allclose(one[key], other[key], atol=1e-12, rtol=0)


def test_sequences_longer_than_max_length_or_outside_the_box_are_refused():
    env = PenJoysticks(max_length=2)
    with pytest.raises(ValueError, match="1 <= L <= max_length = 2"):
        env.execute_sequence(np.zeros((3, 9)))
    with pytest.raises(ValueError, match="1 <= L <= max_length"):
        env.execute_sequences([np.zeros((1, 9)), np.zeros((0, 9))])
    with pytest.raises(ValueError, match="outside the policy box"):
        env.execute(np.full(9, 1.5))
    with pytest.raises(ValueError, match="max_length must be an integer >= 1"):
        PenJoysticks(max_length=0)
    assert PenJoysticks.max_length == 4 and env.params() == {"max_length": 2}


@pytest.mark.parametrize(("name", "space", "cell"), [("pen_user", "pen", moves.PEN_CELL),
                                                     ("j1_user", "j1", moves.JOYSTICK_CELL),
                                                     ("j2_user", "j2", moves.JOYSTICK_CELL)])
def test_each_policy_teacher_demonstrates_its_object_moved_to_a_target_of_its_grid(env, teachers, name, space, cell):
    teacher = teachers[name]
    assert len(teacher) > 40
    assert set(teacher.spaces) == ({"tip", "pen", "draw"} if space == "pen" else {"tip", space})
    for policy, out in zip(teacher.policies, teacher.outcomes, strict=True):
        value = out[space]
        np.testing.assert_array_equal(env.execute(policy)[space], value)
        on_grid = np.abs(value / cell - np.round(value / cell)) <= moves.TOLERANCE / cell
        on_rim = abs(np.linalg.norm(value) - 1.0) <= moves.TOLERANCE
        assert on_grid.all() or (space != "pen" and on_rim and on_grid.any())


def test_the_pen_user_covers_its_whole_grid_within_reach(teachers):
    targets = moves.disc_grid(moves.PEN_CELL)
    targets = targets[np.linalg.norm(targets, axis=1) <= moves.REACH]
    assert len(teachers["pen_user"]) == len(targets)


def test_the_game_decomposition_with_the_teachers_nearest_demonstrations_lands_near_every_game_goal(env, teachers):
    expert = {t.name: t for t in pen_joysticks_procedural_teachers(env)}["game_expert"]
    rng = np.random.default_rng(0)
    goals = env.benchmark()["game"]
    for goal in goals:
        p = expert.decompose("game", goal, rng)
        space_a, goal_a, space_b, goal_b = p.space_a, p.goal_a, p.space_b, p.goal_b
        first = teachers[f"{space_a}_user"].demonstrate(space_a, goal_a, rng)
        second = teachers[f"{space_b}_user"].demonstrate(space_b, goal_b, rng)
        out = env.execute_sequence(np.stack([first.policy, second.policy]))
        # composing changes nothing: the character is at the two demonstrations' own outcomes
        np.testing.assert_allclose(out["game"], [second.outcome[0], first.outcome[1]], atol=1e-9)
        assert np.linalg.norm(out["game"] - goal) <= 0.2          # goals are half a grid step off the demos


def test_the_draw_decomposition_with_the_pen_users_nearest_demonstrations_draws_near_every_draw_goal(env, teachers):
    expert = {t.name: t for t in pen_joysticks_procedural_teachers(env)}["draw_expert"]
    rng = np.random.default_rng(0)
    for goal in env.benchmark()["draw"]:
        p = expert.decompose("draw", goal, rng)
        space_a, goal_a, space_b, goal_b = p.space_a, p.goal_a, p.space_b, p.goal_b
        assert (space_a, space_b) == ("pen", "pen")
        first = teachers["pen_user"].demonstrate("pen", goal_a, rng)
        second = teachers["pen_user"].demonstrate("pen", goal_b, rng)
        out = env.execute_sequence(np.stack([first.policy, second.policy]))
        np.testing.assert_allclose(out["draw"], np.r_[first.outcome, second.outcome], atol=1e-12)
        assert np.linalg.norm(out["draw"] - goal) <= 0.2 + 1e-12       # each end a half-step off a demo


def test_a_procedural_teacher_asked_about_a_space_it_does_not_know_decomposes_a_goal_of_its_own(env):
    teacher = ProceduralTeacher("draw_expert", {"draw": lambda goal, rng: draw_decomposition(goal)}, env.outcome_spaces)
    assert teacher.name == "draw_expert" and teacher.spaces == ["draw"] and isinstance(teacher, sgim.Decomposer)
    p = teacher.decompose("draw", [0.1, 0.2, 0.3, 0.4], np.random.default_rng(0))
    assert (p.space_a, p.goal_a.tolist(), p.space_b, p.goal_b.tolist()) == ("pen", [0.1, 0.2], "pen", [0.3, 0.4])
    rng = np.random.default_rng(0)
    other = teacher.decompose("game", np.zeros(2), rng)
    again = np.random.default_rng(0)
    again.integers(1)                                                       # which of its spaces: the only one
    drawn = env.outcome_spaces["draw"].sample(again)                        # the goal it drew in that space
    assert other.pair == ("pen", "pen") and np.array_equal(np.r_[other.goal_a, other.goal_b], drawn)
    with pytest.raises(ValueError, match="decomposes \\['hop'\\], which are not among the outcome spaces"):
        ProceduralTeacher("x", {"hop": lambda goal, rng: draw_decomposition(goal)}, env.outcome_spaces)


def test_the_benchmark_goals_lie_in_their_boxes_and_the_teachers_reach_near_them(env, teachers):
    goals = env.benchmark()
    assert {k: len(v) for k, v in goals.items()} == {"tip": 52, "pen": 52, "draw": 72, "j1": 44, "j2": 44,
                                                     "game": 48}
    rng = np.random.default_rng(0)
    for name, points in goals.items():
        assert points.shape[1] == env.outcome_spaces[name].dim and env.outcome_spaces[name].contains(points).all()
    for name, teacher in (("tip", "pen_user"), ("pen", "pen_user"), ("j1", "j1_user"), ("j2", "j2_user")):
        for goal in goals[name]:
            demo = teachers[teacher].demonstrate(name, goal, rng)
            assert np.linalg.norm(demo.outcome - goal) <= 0.18        # the nearest demonstration, a half-step off
    _, reached = moves.joystick_moves(0, goals["j1"])                  # and the scripted move aimed at it reaches it
    assert len(reached) == len(goals["j1"])


def test_the_teachers_are_named_in_an_experiment_file_and_sgim_pb_runs_with_them():
    env = build_environment({"factory": "pen_joysticks", "params": {"max_length": 3}})
    built = build_teachers({"factory": "pen_joysticks", "seed": 0, "params": {}}, env)
    assert [t.name for t in built] == ["pen_user", "j1_user", "j2_user", "game_expert", "draw_expert"]
    policy_only = build_teachers({"factory": "pen_joysticks", "seed": 0, "params": {"procedural": False}}, env)
    assert [t.name for t in policy_only] == ["pen_user", "j1_user", "j2_user"]
    learner = sgim.SGIMACTS(env, built, seed=0).run(200)
    assert learner.condition == "sgim-pb" and learner.history["teacher"].ne("").any()
    with pytest.raises(TypeError, match="PenJoysticks"):
        pen_joysticks_teachers(sgim.envs.PlanarArm())
    with pytest.raises(ValueError, match="pen_cell must be a number"):
        pen_joysticks_teachers(env, pen_cell=0.0)
