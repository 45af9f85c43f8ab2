"""ArmToolsToys pinned on hand-built movements: rest, grasping, capturing, still objects, determinism."""

import numpy as np
import pytest

import sgim
from sgim.envs import ArmToolsToys
from sgim.envs import armtoolstoys_moves as moves
from sgim.envs import armtoolstoys_world as world
from sgim.envs.armtoolstoys import MODULES

STILL = ("magnet2", "magnet3", "scratch2", "scratch3", "static1", "static2", "static3", "static4")
REST = {"stick1": (-0.75 + 0.5 * np.cos(0.75 * np.pi), 0.25 + 0.5 * np.sin(0.75 * np.pi)),
        "stick2": (0.75 + 0.5 * np.cos(0.25 * np.pi), 0.25 + 0.5 * np.sin(0.25 * np.pi)),
        "magnet1": (-0.3, 1.1), "magnet2": (-0.5, 1.5), "magnet3": (-0.3, 1.5), "scratch1": (0.3, 1.1),
        "scratch2": (0.3, 1.5), "scratch3": (0.5, 1.5), "static1": (-0.7, 1.1), "static2": (-0.5, 1.1),
        "static3": (0.5, 1.1), "static4": (0.7, 1.1)}


@pytest.fixture(scope="module")
def env():
    return ArmToolsToys()


def test_rest_movement_points_up_with_open_gripper_and_leaves_every_object_in_place(env):
    out = env.execute(np.zeros(20))
    assert set(out) == set(MODULES)
    np.testing.assert_allclose(out["hand"], np.tile([0.0, 1.0, 1.0], 5), atol=1e-12)
    for name, position in REST.items():
        np.testing.assert_allclose(out[name], np.tile(position, 5), atol=1e-12)


def test_outcome_spaces_are_the_fifteen_modules_with_their_boxes(env):
    assert list(env.outcome_spaces) == list(MODULES)
    assert env.outcome_spaces["hand"].dim == 15 and env.outcome_spaces["hand"].high.max() == 1.0
    assert all(env.outcome_spaces[n].dim == 10 and env.outcome_spaces[n].high.max() == 1.5 for n in REST)


def _synthetic(hand_path, angle, gripper):
    """tools() on one hand-written trajectory: hand (steps, 2), angle (steps,), gripper (steps,)."""
    return world.tools(np.asarray(hand_path, float)[None], np.asarray(angle, float)[None],
                       np.asarray(gripper, float)[None])


def test_closing_on_the_handle_holds_the_stick_and_its_end_follows_the_hand():
    handle = world.STICK_HANDLES[0]
    path = np.array([handle + np.array([0.02, 0.0]), handle + np.array([0.02, 0.0]), [0.0, 0.8], [0.3, 0.5]])
    ends, _ = _synthetic(path, [0.5, 0.5, 0.25, 0.0], [1, -1, -1, -1])
    np.testing.assert_allclose(ends[0, 1, 0], path[1] + [0.0, 0.5], atol=1e-12)         # grasped at step 1
    np.testing.assert_allclose(ends[0, 2, 0], path[2] + 0.5 * np.array([np.cos(np.pi / 4), np.sin(np.pi / 4)]))
    np.testing.assert_allclose(ends[0, 3, 0], path[3] + [0.5, 0.0], atol=1e-12)
    np.testing.assert_allclose(ends[0, :, 1], np.broadcast_to(REST["stick2"], (4, 2)))    # the other stick rests


def test_a_gripper_closed_from_the_first_step_or_too_far_from_the_handle_grasps_nothing():
    handle = world.STICK_HANDLES[0]
    rest_end = world.stick_end(handle, world.STICK_ANGLES[0])
    ends, _ = _synthetic([handle, handle, [0.0, 1.0]], [0.5, 0.5, 0.5], [-1, -1, -1])    # 0 → −1 is no closing
    np.testing.assert_allclose(ends[0, :, 0], np.broadcast_to(rest_end, (3, 2)))
    ends, _ = _synthetic([handle, handle + np.array([0.031, 0.0]), [0.0, 1.0]], [0.5, 0.5, 0.5], [1, -1, -1])
    np.testing.assert_allclose(ends[0, :, 0], np.broadcast_to(rest_end, (3, 2)))


def test_opening_the_gripper_releases_the_stick_where_it_is():
    handle = world.STICK_HANDLES[0]
    ends, _ = _synthetic([handle, handle, [0.0, 0.8], [0.5, 0.5]], [0.5, 0.5, 0.0, 1.0], [1, -1, -1, 1])
    np.testing.assert_allclose(ends[0, 3, 0], ends[0, 2, 0])
    np.testing.assert_allclose(ends[0, 2, 0], [0.5, 0.8], atol=1e-12)


@pytest.mark.parametrize(("gap", "captured"), [(0.009, True), (0.011, False)])
def test_the_stick_end_within_001_of_magnet_1_captures_it_and_the_magnet_follows(gap, captured):
    handle, magnet = world.STICK_HANDLES[0], world.TOYS[0]
    below = magnet - [0.0, 0.5 + gap]                   # angle 0.5: the end is 0.5 above the hand
    path = [handle, handle, below, [0.0, 0.6]]
    ends, toys = _synthetic(path, [0.5, 0.5, 0.5, 0.5], [1, -1, -1, -1])
    if captured:
        np.testing.assert_allclose(toys[0, 2, 0], ends[0, 2, 0])
        np.testing.assert_allclose(toys[0, 3, 0], [0.0, 1.1], atol=1e-12)
    else:
        np.testing.assert_allclose(toys[0, :, 0], np.broadcast_to(magnet, (4, 2)))
    np.testing.assert_allclose(toys[0, :, 1], np.broadcast_to(world.TOYS[1], (4, 2)))     # scratch 1 unmoved


def test_a_scripted_sweep_holds_stick_1_and_moves_magnet_1_through_the_real_policy(env):
    theta = moves.sweeps(0, [[-0.5, 1.3]], via=world.TOYS[0])[0]
    out = env.execute(theta)
    hand, stick, magnet = (out[n].reshape(5, -1) for n in ("hand", "stick1", "magnet1"))
    np.testing.assert_allclose(np.linalg.norm(stick[2:] - hand[2:, :2], axis=1), 0.5)     # held from step 14
    assert np.all(hand[2:, 2] == -1.0)
    np.testing.assert_allclose(magnet[4], [-0.5, 1.3], atol=0.005)
    np.testing.assert_allclose(magnet[4], stick[4])
    np.testing.assert_allclose(out["scratch1"], np.tile(REST["scratch1"], 5))


def test_still_objects_never_move_and_the_cat_and_dog_do(env):
    thetas = np.concatenate([env.policy_space.sample(np.random.default_rng(3), 300),
                             moves.sweeps(0, moves.grid(0.5), world.TOYS[0]),
                             moves.sweeps(1, moves.grid(0.5), world.TOYS[1])])
    outs = env.execute_batch(thetas)
    for name in STILL:
        assert all(np.array_equal(out[name], np.tile(REST[name], 5)) for out in outs), name
    cats = np.array([out["cat"] for out in outs])
    assert len(np.unique(cats, axis=0)) == len(thetas)
    assert sum(not np.allclose(out["magnet1"], np.tile(REST["magnet1"], 5)) for out in outs) > 5


def test_execute_is_deterministic_per_theta_and_environment_seed(env):
    theta = env.policy_space.sample(np.random.default_rng(5))
    first, again, other = env.execute(theta), ArmToolsToys(seed=0).execute(theta.copy()), ArmToolsToys(1).execute(theta)
    for name in MODULES:
        np.testing.assert_array_equal(first[name], again[name])
    assert not np.array_equal(first["cat"], other["cat"])
    np.testing.assert_array_equal(first["hand"], other["hand"])
    negative_zero = np.zeros(20)
    negative_zero[3] = -0.0
    np.testing.assert_array_equal(env.execute(negative_zero)["dog"], env.execute(np.zeros(20))["dog"])


def test_a_batch_gives_exactly_what_single_movements_give(env):
    thetas = np.concatenate([env.policy_space.sample(np.random.default_rng(7), 20),
                             moves.sweeps(1, [[0.6, 1.2], [1.0, 0.2]], world.TOYS[1])])
    for theta, out in zip(thetas, env.execute_batch(thetas), strict=True):
        single = env.execute(theta)
        assert all(np.array_equal(single[n], out[n]) for n in MODULES)


def test_exploration_grids_count_the_last_position_on_100_by_100_cells(env):
    grids = sgim.exploration.grids(env)
    rest = env.execute(np.zeros(20))
    assert grids["magnet1"].share(rest["magnet1"][None]) == 1 / 10_000
    assert grids["hand"].dims == (12, 13) and grids["stick1"].dims == (8, 9)
    moved = rest["magnet1"].copy()
    moved[8] += 0.03                       # one cell further along x at the last sample
    moved[6] += 1.0                        # an earlier sample does not count
    assert grids["magnet1"].share(np.stack([rest["magnet1"], moved])) == 2 / 10_000


def test_benchmark_holds_reachable_goals_in_every_module(env):
    bench = env.benchmark()
    assert set(bench) == set(MODULES)
    for name in STILL:
        np.testing.assert_allclose(bench[name], np.tile(REST[name], 5)[None])
    assert len(bench["magnet1"]) > 10 and len(bench["stick2"]) > 10 and len(bench["hand"]) == 64
    assert all(bench[n].shape[1] == env.outcome_spaces[n].dim for n in MODULES)


def test_a_policy_outside_the_box_is_refused(env):
    with pytest.raises(ValueError, match="outside the policy box"):
        env.execute(np.full(20, 1.5))
    with pytest.raises(ValueError, match="shape"):
        env.execute(np.zeros(19))


def _tools_step_by_step(hand, angle, gripper):
    """The definition's rules applied one step at a time (the reference ``world.tools`` is checked against)."""
    m, steps = gripper.shape
    ends, toys = np.empty((m, steps, 2, 2)), np.empty((m, steps, 2, 2))
    closes = world._closes(gripper)
    for i in range(m):
        handle, direction = world.STICK_HANDLES.copy(), world.STICK_ANGLES.copy()
        held, captured, toy = np.zeros(2, bool), np.zeros(2, bool), world.TOYS.copy()
        for t in range(steps):
            held &= gripper[i, t] == -1.0
            reach = np.linalg.norm(hand[i, t] - handle, axis=-1) <= world.GRASP_DISTANCE
            held |= closes[i, t] & reach & ~held.any()
            handle = np.where(held[:, None], hand[i, t], handle)
            direction = np.where(held, angle[i, t], direction)
            end = world.stick_end(handle, direction)
            captured |= np.linalg.norm(end - toy, axis=-1) <= world.CAPTURE_DISTANCE
            toy = np.where(captured[:, None], end, toy)
            ends[i, t], toys[i, t] = end, toy
    return ends, toys


def test_sticks_and_toys_followed_grasp_by_grasp_equal_the_rules_applied_step_by_step():
    """Random trajectories hovering over the handles and toys, with many closings, releases and regrasps."""
    rng = np.random.default_rng(11)
    m, steps = 300, 41
    anchors = np.concatenate([world.STICK_HANDLES, world.TOYS - [0.0, 0.5], [[0.0, 0.9]]])
    hand = anchors[rng.integers(len(anchors), size=(m, steps))] + rng.normal(0, 0.02, (m, steps, 2))
    angle = rng.choice([0.5, 0.25, 0.75], size=(m, steps)) + rng.normal(0, 0.01, (m, steps))
    gripper = np.where(rng.random((m, steps)) < 0.5, 1.0, -1.0)
    expected = _tools_step_by_step(hand, angle, gripper)
    found = world.tools(hand, angle, gripper)
    assert (np.abs(expected[0] - expected[0][:, :1]).max(axis=(1, 2, 3)) > 0).sum() > 100   # many sticks moved
    for want, got in zip(expected, found, strict=True):
        np.testing.assert_array_equal(got, want)


def test_the_distractors_walks_are_numpys_own_per_movement_generators():
    env = ArmToolsToys(seed=2**40 + 5)
    thetas = env.policy_space.sample(np.random.default_rng(4), 40)
    thetas[0, :3] = -0.0
    reference = env._walks.reference(thetas)
    assert env._walks.fast
    np.testing.assert_array_equal(env.animal_steps(thetas), reference)
    np.testing.assert_array_equal(env.animal_steps(thetas[5:7]), reference[5:7])     # a few rows: Python ints
    words = sgim.envs.armtoolstoys_walks.digests(thetas[:1]).tolist()[0]
    own = np.random.default_rng([env.seed, *words]).normal(0.0, world.ANIMAL_STEP, (world.LAST_STEP + 1, 2, 2))
    np.testing.assert_array_equal(reference[0], own)
