"""The drawing protocol of ``sgim teach`` (docs/your-own-environment.md §8) in every environment that has it: the
fits from a person's drag or handles to a policy, the scenes, and what the server accepts from an environment."""

import os

import numpy as np
import pytest

import sgim
from sgim.envs.ballarm_drawing import ARROW
from sgim.web.room import scene_of


def arc(env, end, n=40):
    angles = np.linspace(0.0, end, n)
    return np.stack([np.cos(angles), env.H + np.sin(angles)], axis=1)


@pytest.mark.parametrize("end", [0.8, -2.5, 3.0])
def test_a_steady_drag_with_rest_places_the_ball_exactly_where_it_was_let_go(env, end):
    times = np.linspace(0.0, 1.0, 40)                                   # steady to the end: no pause at the end
    theta = env.fit_sketch(arc(env, end), times, rest=True)
    placed = env.execute(theta)["place"][0]
    assert abs(placed - sgim.envs.ballarm.wrap_angle(end)) < 1e-9       # no undershoot (it was 3.3 % short)
    assert env.policy_space.contains(theta)


def aimed(env, launch, speed):
    release = launch - np.pi / 2
    tip = np.array([env.L * np.cos(release), env.H + env.L * np.sin(release)])
    return np.stack([tip, tip + ARROW * speed * np.array([np.cos(launch), np.sin(launch)])])


@pytest.mark.parametrize("launch, speed", [(np.pi / 4, 5.0), (np.pi / 3, 9.0), (2.5, 12.0), (1.0, 0.0)])
def test_the_aiming_handles_set_the_release_state_exactly_whatever_their_timing(env, launch, speed):
    handles = aimed(env, launch, speed)
    theta = env.fit_sketch(handles, [0.0, 0.0], aim=True)
    phi, velocity = env._release(theta)
    assert abs(sgim.envs.ballarm.wrap_angle(phi - (launch - np.pi / 2))) < 1e-8 and abs(velocity - speed) < 1e-8
    for times in ([0.0, 0.003], [0.0, 5.0]):                            # milliseconds or seconds: the same throw
        np.testing.assert_array_equal(env.fit_sketch(handles, times, aim=True), theta)
    np.testing.assert_allclose(env.sketch_handles(theta), handles, atol=1e-8)   # the handles sit where they were


def test_an_unreachable_release_snaps_to_the_nearest_reachable_one(env):
    theta = env.fit_sketch(aimed(env, 0.3, 40.0), [0.0, 0.0], aim=True)  # faster than 7·A·T·L allows there
    assert env.policy_space.contains(theta)
    _, velocity = env._release(theta)
    assert velocity < 40.0


def test_a_placed_ball_stays_on_the_tip_and_a_thrown_one_lands_where_execute_says(env):
    placed = env.fit_sketch(arc(env, 1.0), np.linspace(0, 1, 40), rest=True)
    frames = env.sketch(placed)
    tip = np.array(frames[-1][0][1])
    ball = np.array(frames[-1][1])
    np.testing.assert_allclose(ball.mean(axis=0)[:1], tip[:1], atol=0.02)     # on the tip at the end, not flying
    assert env.sketch_trail(placed) == []
    thrown = env.fit_sketch(aimed(env, np.pi / 3, 12.0), [0, 0], aim=True)    # far enough to bounce off the wall
    trail = np.array(env.sketch_trail(thrown)[0])
    landing = env.execute(thrown)["throw"][0]
    assert trail[:, 0].max() == pytest.approx(env.wall, abs=0.2) and trail[-1, 0] == pytest.approx(landing)


def test_every_built_in_scene_passes_the_servers_checks_with_units():
    for env in (sgim.envs.BallArm(), sgim.envs.PlanarArm(), sgim.envs.ArmToolsToys()):
        scene = scene_of(env)
        assert set(scene["outcomes"]) == set(env.outcome_spaces) and scene["axes"]["x"]
        view, focus = scene["view"], scene["focus"]
        assert view[0] <= focus[0] < focus[2] <= view[2] and view[1] <= focus[1] < focus[3] <= view[3]


class Scribble:
    """An environment whose drawing is broken: its scene's view is upside down."""

    policy_space = sgim.envs.BallArm().policy_space
    outcome_spaces = sgim.envs.BallArm().outcome_spaces
    execute = sgim.envs.BallArm().execute

    def sketch_scene(self):
        return {"view": [0, 1, 1, 0], "still": []}

    def sketch(self, theta):
        return [[]]

    def sketch_outcome(self, space, value):
        return []

    def fit_sketch(self, points, times):
        return np.zeros(14)


def test_a_broken_scene_is_one_line_naming_what_is_wrong():
    with pytest.raises(TypeError, match=r"environment Scribble: sketch_scene\(\) is invalid \(ValueError: view must "
                                        r"be \(x0, y0, x1, y1\) with x0 < x1 and y0 < y1"):
        scene_of(Scribble())


def test_armtoolstoys_drag_through_a_handle_grasps_the_stick_and_moves_it():
    env = sgim.envs.ArmToolsToys()
    from sgim.envs.armtoolstoys_world import STICK_HANDLES

    handle = STICK_HANDLES[0] + [0.04, 0.03]                             # the drag passes near, not on, the handle
    path = np.concatenate([np.linspace([0.0, 1.0], handle, 15), np.linspace(handle, [-0.3, 0.7], 15)])
    rest = env.execute(np.zeros(20))
    grasped = env.execute(env.fit_sketch(path, np.linspace(0, 2, 30), grasp=True))
    assert not np.allclose(grasped["stick1"], rest["stick1"])           # the stick moved with the hand
    np.testing.assert_allclose(grasped["hand"].reshape(5, 3)[-1, :2], [-0.3, 0.7], atol=0.05)
    free = env.execute(env.fit_sketch(path, np.linspace(0, 2, 30)))
    np.testing.assert_array_equal(free["stick1"], rest["stick1"])        # without grasp the gripper stays open
    frames = env.sketch(env.fit_sketch(path, np.linspace(0, 2, 30), grasp=True))
    assert len(frames) == 41 and all(len(frame) == len(frames[0]) for frame in frames)


@pytest.fixture(scope="module")
def arm():
    if os.environ.get("CI") != "true":
        pytest.importorskip("sgim.envs.mujoco", reason="MuJoCo is not installed (pip install 'sgim[mujoco]')")
    from sgim.envs.mujoco.arm import MujocoArm

    return MujocoArm(threads=1)


def test_mujoco_arm_palm_is_the_models_kinematics(arm):
    q = np.random.default_rng(0).uniform(arm.ctrl_low, arm.ctrl_high, (20, 3))
    np.testing.assert_allclose(arm.palm(q), arm.hand_positions(q), atol=1e-12)
    path = arm.palm(arm.q0 + np.linspace(0, 1, 30)[:, None] * (q[3] - arm.q0))      # a reachable path
    np.testing.assert_allclose(arm.palm(arm.follow_palm(path)), path, atol=1e-6)     # followed


@pytest.mark.parametrize("x", [-0.65, -0.5, -0.35])
def test_mujoco_arm_a_drag_set_down_over_the_shelf_places_the_ball_there(arm, x):
    start = arm.palm(arm.q0)[0]
    path = np.stack([np.linspace(start[0], x, 30), np.linspace(start[1], 1.0, 30)], axis=1)
    theta = arm.fit_sketch(path, np.linspace(0, 1.2, 30), set_down=True)
    out = arm.execute(theta)
    assert abs(out["place"][0] - x) < 0.01
    frames = arm.sketch(theta)
    assert len(frames) == 76 and np.allclose(frames[-1][0][-1], out["reach"], atol=1e-9)   # the palm, drawn
