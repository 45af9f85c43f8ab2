"""PlanarArm's kinematics pinned by closed forms, its benchmark and teachers, and its example config."""

import math
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from typer.testing import CliRunner

import sgim
from conftest import assert_execute_matches_batch
from sgim.cli import app
from sgim.teachers import planar_teachers

CONFIG = Path(__file__).parents[1] / "configs" / "planar_arm.toml"
COVER = 1 - math.exp(-10.0 * 0.5)     # the fraction of the way to its target a joint covers at full gain


@pytest.fixture(scope="module")
def arm():
    return sgim.envs.PlanarArm()


@pytest.fixture(scope="module")
def teachers(arm):
    return planar_teachers(arm, seed=0)


def policy(*joints):
    """θ from [(target in [-1, 1], gain in [-1, 1]), ...] per joint."""
    return np.array([v for joint in joints for v in joint], dtype=float)


def test_full_gain_towards_zero_keeps_the_arm_stretched_along_x(arm):
    out = arm.execute(policy((0, 1), (0, 1), (0, 1)))
    assert out["hand"].tolist() == [1.0, 0.0] and out["direction"].tolist() == [0.0]


def test_a_joint_without_gain_stays_at_rest_whatever_its_target(arm):
    out = arm.execute(policy((1, -1), (-1, -1), (0.7, -1)))
    assert out["hand"].tolist() == [1.0, 0.0]
    bent = sgim.envs.PlanarArm(rest_angles=[0.5, 0.0, -0.5])
    np.testing.assert_allclose(bent.joint_angles(policy((1, -1), (-1, -1), (0.7, -1))[None]), [[0.5, 0.0, -0.5]])


def test_the_servo_covers_one_minus_exp_minus_k_d_of_the_way(arm):
    # gain parameter 0 is k = max_gain / 2 = 5/s for 0.5 s: the joint covers 1 - exp(-2.5) of the way to 2 * 0.5
    q = arm.joint_angles(policy((0.5, 0.0), (0, -1), (0, -1))[None])[0]
    assert q[0] == pytest.approx(1.0 * (1 - math.exp(-2.5)), abs=1e-15)
    assert q[1] == 0.0 and q[2] == 0.0


def test_moving_the_base_swings_the_whole_arm(arm):
    out = arm.execute(policy((0.6, 1), (0, 1), (0, 1)))
    q1 = 2.0 * 0.6 * COVER
    np.testing.assert_allclose(out["hand"], [math.cos(q1), math.sin(q1)], atol=1e-15)
    assert out["direction"][0] == pytest.approx(q1, abs=1e-15)


def test_an_elbow_at_a_right_angle_puts_the_hand_at_the_links_sum():
    # links (1, 0.5), q = (pi/2, -pi/2): the first link points up, the second along +x
    arm = sgim.envs.PlanarArm(n_joints=2, link_lengths=[1.0, 0.5])
    theta = arm.policy_for(np.array([[math.pi / 2, -math.pi / 2]]))[0]
    out = arm.execute(theta)
    np.testing.assert_allclose(out["hand"], [0.5, 1.0], atol=1e-12)
    assert out["direction"][0] == pytest.approx(0.0, abs=1e-12)


def test_direction_is_the_wrapped_sum_of_the_joint_angles(arm):
    out = arm.execute(policy((1, 1), (1, 1), (1, 1)))          # 3 * 2 * COVER ≈ 5.96 rad
    total = 3 * 2.0 * COVER
    assert out["direction"][0] == pytest.approx(total - 2 * math.pi, abs=1e-12)
    angles = np.cumsum([2.0 * COVER] * 3)
    hand = [sum(np.cos(angles)) / 3, sum(np.sin(angles)) / 3]
    np.testing.assert_allclose(out["hand"], hand, atol=1e-15)


def test_policy_for_inverts_joint_angles(arm):
    low, high = arm.joint_range()
    q = np.random.default_rng(0).uniform(low, high, size=(50, 3))
    np.testing.assert_allclose(arm.joint_angles(arm.policy_for(q)), q, atol=1e-12)
    with pytest.raises(ValueError, match="joint_range"):
        arm.policy_for(high[None] + 0.1)


thetas = arrays(np.float64, 6, elements=st.floats(-1, 1))


@given(thetas)
def test_every_outcome_is_finite_and_inside_its_documented_range(theta):
    arm = sgim.envs.PlanarArm()
    out = arm.execute(theta)
    assert set(out) == {"hand", "direction"}
    assert np.linalg.norm(out["hand"]) <= arm.reach + 1e-12
    for key, (low, high) in arm.outcome_range().items():
        assert np.all(np.isfinite(out[key])) and np.all(out[key] >= low) and np.all(out[key] <= high)
    assert -math.pi < out["direction"][0] <= math.pi


@given(st.lists(thetas, min_size=1, max_size=8), st.integers(1, 5))
def test_execute_equals_the_matching_row_of_execute_batch(rows, n_joints):
    arm = sgim.envs.PlanarArm(n_joints=n_joints)
    assert_execute_matches_batch(arm, np.array([np.resize(row, 2 * n_joints) for row in rows]))


@pytest.mark.parametrize("theta, message", [
    (np.zeros(5), r"shape \(6,\)"),
    (np.zeros((2, 6)), r"shape \(6,\)"),
    (np.r_[np.zeros(5), -1.5], "dimension 5 is -1.5"),
    (np.r_[np.nan, np.zeros(5)], "finite"),
])
def test_bad_policies_raise_value_errors_naming_the_problem(arm, theta, message):
    with pytest.raises(ValueError, match=message):
        arm.execute(theta)


def test_execute_batch_rejects_policies_outside_the_box(arm):
    with pytest.raises(ValueError, match="row 1, dimension 2"):
        arm.execute_batch(np.array([np.zeros(6), [0, 0, 3, 0, 0, 0]]))


@pytest.mark.parametrize("kwargs, message", [
    ({"n_joints": 0}, "n_joints"),
    ({"link_lengths": [1.0, 1.0]}, "one value per joint"),
    ({"link_lengths": [1.0, -1.0, 1.0]}, "link_lengths must be positive"),
    ({"max_angle": 0.0}, "max_angle must be positive"),
    ({"duration": 0}, "duration"),
    ({"rest_angles": [0.0, 3.0, 0.0]}, r"joints \[1\] are outside"),
])
def test_bad_constants_are_rejected(kwargs, message):
    with pytest.raises(ValueError, match=message):
        sgim.envs.PlanarArm(**kwargs)


def test_params_rebuild_the_same_arm():
    arm = sgim.envs.PlanarArm(n_joints=4, max_angle=[1.0, 2.0, 1.5, 0.5], rest_angles=[0.1, 0, 0, 0])
    again = sgim.envs.PlanarArm(**arm.params())
    theta = np.linspace(-1, 1, 8)
    assert arm.params() == again.params()
    np.testing.assert_array_equal(arm.execute(theta)["hand"], again.execute(theta)["hand"])


def test_benchmark_is_fixed_and_every_goal_is_reachable(arm):
    bench = arm.benchmark()
    again = sgim.envs.PlanarArm().benchmark()
    assert set(bench) == {"hand", "direction"}
    assert all(np.array_equal(bench[k], again[k]) for k in bench)
    hands = bench["hand"]
    assert 250 < len(hands) < 317                 # of the 317 grid points within reach, those the limits allow
    q, reached = arm.solve_hand(hands)
    assert reached.all()
    outs = arm.execute_batch(arm.policy_for(q))
    np.testing.assert_allclose([out["hand"] for out in outs], hands, atol=1e-6)
    # behind the base and at the base itself, the joint limits (2 rad < 2pi/3) forbid the posture
    assert not np.any(np.all(np.isclose(hands, [-1.0, 0.0]), axis=1))
    assert not np.any(np.all(np.isclose(hands, [0.0, 0.0]), axis=1))
    angles = bench["direction"][:, 0]
    assert len(angles) == 64 and angles.max() == pytest.approx(math.pi)
    np.testing.assert_allclose(np.diff(angles), 2 * math.pi / 64)


def test_stiff_joints_reach_only_some_directions():
    arm = sgim.envs.PlanarArm(max_angle=0.5)       # the last link points within ±3 * 0.5 * COVER of +x
    angles = arm.benchmark()["direction"][:, 0]
    assert 0 < len(angles) < 64
    assert np.max(np.abs(angles)) <= 1.5 * COVER
    assert len(angles) == np.sum(np.abs(-math.pi + 2 * math.pi * (np.arange(64) + 1) / 64) <= 1.5 * COVER)


def test_teachers_are_deterministic_in_seed(arm):
    first = planar_teachers(arm, seed=0)
    again, other = planar_teachers(arm, seed=0), planar_teachers(arm, seed=1)
    assert [t.name for t in first] == ["expert", "novice"]
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a.policies, b.policies)
    assert not np.array_equal(first[0].policies, other[0].policies)     # other elbow configurations
    assert not np.array_equal(first[1].policies, other[1].policies)     # other noise


def test_the_expert_knows_the_whole_workspace_and_the_novice_only_its_front(arm, teachers):
    expert, novice = teachers
    expert_hands = np.array([out["hand"] for out in expert.outcomes])
    novice_hands = np.array([out["hand"] for out in novice.outcomes])
    assert len(expert) > 10 * len(novice)
    centres = np.round((expert_hands - 0.05) / 0.1) * 0.1 + 0.05
    np.testing.assert_allclose(expert_hands, centres, atol=1e-6)          # exact, on its grid
    assert np.all(np.sign(expert_hands[:, 0]) != 0) and len(np.unique(np.sign(expert_hands), axis=0)) == 4
    assert novice_hands[:, 0].min() > -0.25                                 # its front half, give or take noise
    rng = np.random.default_rng(0)
    for goal, expert_gap in (([-0.6, 0.3], 0.08), ([0.5, 0.5], 0.08)):
        gap = np.linalg.norm(expert.demonstrate("hand", np.array(goal), rng).outcome - goal)
        assert gap < expert_gap
    behind = novice.demonstrate("hand", np.array([-0.6, 0.3]), rng).outcome
    assert np.linalg.norm(behind - [-0.6, 0.3]) > 0.4


def test_planar_teachers_need_a_planar_arm():
    with pytest.raises(TypeError, match="PlanarArm"):
        planar_teachers(sgim.envs.BallArm())
    with pytest.raises(ValueError, match="novice_noise"):
        planar_teachers(sgim.envs.PlanarArm(), novice_noise=-1)


def test_sgim_acts_learns_to_reach(arm, teachers):
    learner = sgim.SGIMACTS(arm, teachers, seed=0)
    before = sgim.evaluate(learner)["mean"]
    learner.run(500)
    assert before == 1.0 and sgim.evaluate(learner)["mean"] < 0.1


def test_the_example_config_runs_at_small_size(tmp_path):
    text = CONFIG.read_text()
    for key, value in {"seeds": 1, "movements": 200, "eval_every": 100}.items():
        text, found = re.subn(rf"^{key} = .*$", f"{key} = {value}", text, flags=re.M)
        assert found == 1
    small = tmp_path / "planar_arm.toml"
    small.write_text(text)
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["run", str(small), "--out", str(out), "--jobs", "1", "--no-progress"])
    assert result.exit_code == 0, result.output
    assert "7 runs done, 0 reused" in result.output
    evaluations = sgim.experiment.records.load_runs(out, "evaluations")
    assert list(evaluations.columns) == ["condition", "seed", "movements", "hand", "direction", "mean",
                                         "explored_hand", "explored_direction"]
    assert set(evaluations["condition"]) == {"random", "sagg-riac", "mimic:expert", "emulate:expert", "mimic:novice",
                                             "emulate:novice", "sgim-acts"}
