"""MuJoCo environments: any MJCF model (MujocoEnvironment) and the throwing/placing/reaching MujocoArm."""

import os

import numpy as np
import pytest

if os.environ.get("CI") != "true":                     # under CI the extra is installed: never skip there
    # sgim.envs.mujoco first: it chooses MuJoCo's offscreen OpenGL backend before mujoco is imported
    pytest.importorskip("sgim.envs.mujoco", reason="MuJoCo is not installed (pip install 'sgim[mujoco]')")

import sgim
from sgim.envs.mujoco import (
    MujocoArm,
    MujocoEnvironment,
    MujocoModelError,
    Outcome,
    OutcomeFunctionError,
    Release,
)
from sgim.teachers.mujoco_arm import mirrored_elbow, mujoco_arm_teachers

PENDULUM = """
<mujoco>
  <compiler angle="radian"/>
  <option timestep="0.005"/>
  <worldbody>
    <body name="pole" pos="0 0 1">
      <joint name="hinge" type="hinge" axis="0 1 0" range="-1.5 1.5"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.5" size="0.02" mass="0.5"/>
      <site name="tip" pos="0 0 -0.5"/>
    </body>
  </worldbody>
  <actuator><position joint="hinge" kp="20" dampratio="1" forcerange="-5 5" ctrlrange="-1.5 1.5"/></actuator>
  <sensor><framepos name="tip" objtype="site" objname="tip"/></sensor>
</mujoco>
"""
TIP = Outcome(sgim.OutcomeSpace([-0.5, 0.5], [0.5, 1.0]), lambda t: t.sensor("tip")[-1, [0, 2]])


@pytest.fixture(scope="module")
def arm():
    return MujocoArm(threads=2)


def test_zero_movement_drops_the_ball_where_the_hand_holds_it_up_in_the_air(arm):
    out = arm.execute(np.zeros(arm.policy_space.dim))
    assert out.keys() == {"reach"}                           # a drop is neither a throw nor a placing
    np.testing.assert_allclose(out["reach"], [0.4917, 1.5157], atol=1e-3)     # arm.xml's start keyframe


def test_the_example_throw_is_a_flight_and_the_example_placing_rests_on_the_shelf(arm):
    thrown, placed = arm.execute(arm.example("throw")), arm.execute(arm.example("place"))
    assert thrown.keys() == {"throw", "reach"} and thrown["throw"][0] > 3.0 and thrown["throw"][1] > 1.8
    assert placed.keys() == {"place", "reach"} and abs(placed["place"][0] + 0.5) < 2e-3


def test_random_movements_rarely_place_and_never_both_throw_and_place(arm):
    outs = arm.execute_batch(arm.policy_space.sample(np.random.default_rng(5), 1000))
    placed = sum("place" in out for out in outs)
    assert placed < 10                                       # under 1 %: the placer's outcome is the rare one
    assert not any("place" in out and "throw" in out for out in outs)
    assert 500 < sum("throw" in out for out in outs) < 900


def test_a_slow_release_is_a_drop_not_a_throw(arm):
    theta = arm.example("throw")
    slow = MujocoArm(threads=1, v_throw=50.0)                # no hand is that fast
    assert "throw" in arm.execute(theta) and "throw" not in slow.execute(theta)


def test_the_placing_benchmark_is_every_shelf_point_the_placer_reaches(arm):
    goals = arm.benchmark()["place"][:, 0]
    np.testing.assert_allclose(goals, arm.shelf_points())
    assert len(goals) == 13 and goals.min() == pytest.approx(-0.65) and goals.max() == pytest.approx(-0.35)
    _, placer, _ = mujoco_arm_teachers(arm, seed=0, thrower_movements=40)
    shown = np.array([out["place"][0] for out in placer.outcomes])
    assert len(shown) == 12 and np.abs(shown[:, None] - goals[None, :]).min(axis=1).max() < 0.015


def test_a_held_posture_ends_with_the_palm_where_forward_kinematics_puts_it(arm):
    posture = np.array([[1.2, -0.8, 0.3]])
    out = arm.execute(arm.hold_policy(posture)[0])
    np.testing.assert_allclose(out["reach"], arm.hand_positions(posture)[0], atol=5e-3)


def test_the_same_theta_gives_bitwise_the_same_outcome_alone_in_a_batch_and_with_any_thread_count(arm):
    thetas = arm.policy_space.sample(np.random.default_rng(3), 7)
    alone = arm.execute(thetas[4])
    for threads in (1, 2, 3):
        env = MujocoArm(threads=threads)
        for batch in (env.execute_batch(thetas), env.execute_batch(thetas[::-1])[::-1]):
            for row, single in zip(batch, arm.execute_batch(thetas), strict=True):
                assert row.keys() == single.keys()
                assert all(np.array_equal(row[key], single[key]) for key in row)
        assert all(np.array_equal(batch[4][key], alone[key]) for key in alone)


def test_the_teachers_place_where_they_aim_and_the_mirrored_elbow_misleads_mimicry(arm):
    thrower, placer, mirrored = mujoco_arm_teachers(arm, seed=0, thrower_movements=40)
    assert "place" in placer.spaces and "place" not in thrower.spaces and len(placer) >= 10
    seen = mirrored_elbow(arm)(placer.policies[0])
    changed = np.flatnonzero(seen != placer.policies[0])
    assert set(changed) <= set(range(arm.basis, 2 * arm.basis)) and len(changed)
    repeated = arm.execute_batch(arm.policy_space.clip(mirrored.perceived))
    assert sum("place" in out for out in repeated) <= len(repeated) // 2


def test_any_mjcf_model_with_servos_and_a_named_outcome_is_an_environment():
    env = MujocoEnvironment(PENDULUM, {"tip": TIP}, basis=3, duration=0.5, settle=0.5, threads=1)
    assert env.policy_space.dim == 3 and isinstance(env, sgim.Environment)
    np.testing.assert_allclose(env.execute(np.zeros(3))["tip"], [0.0, 0.5], atol=1e-6)
    swung = env.execute(np.ones(3))["tip"]                  # target 1.5 rad about +y: the tip swings to -x
    assert swung[0] < -0.45
    learner = sgim.SGIMACTS(env, [], sgim.Config(strategies=["autonomous"]), seed=0).run(30)
    assert learner.movements == 30


def test_a_release_switches_its_equality_off_at_the_time_theta_says():
    xml = PENDULUM.replace("</worldbody>", '<body name="bob" pos="0 0 0.5"><freejoint/><geom type="sphere" size="0.03" '
                                 'mass="0.1"/></body></worldbody><equality><weld name="hold" body1="pole" '
                                 'body2="bob"/></equality>')
    falls = Outcome(sgim.OutcomeSpace([-1, -1], [1, 1]), lambda t: [t.releases["hold"], t.qpos[-1, 3]])
    env = MujocoEnvironment(xml, {"falls": falls}, basis=2, duration=0.5, settle=0.2,
                            extras=[Release("hold", 0.1, 0.5)], threads=1)
    held, dropped = env.execute(np.array([0.0, 0.0, 1.0])), env.execute(np.array([0.0, 0.0, -1.0]))
    assert held["falls"][0] == pytest.approx(0.5) and dropped["falls"][0] == pytest.approx(0.1)
    assert dropped["falls"][1] < held["falls"][1] - 0.1      # released earlier, it fell further


@pytest.mark.parametrize(("model", "message"), [
    ("<mujoco><worldbody><body></mujoco>", "MJCF string does not load"),
    ("/nonexistent/robot.xml", "no such file"),
    ("<mujoco><worldbody><body><joint/><geom size='0.1'/></body></worldbody></mujoco>", "no actuators"),
])
def test_a_bad_mjcf_model_raises_one_clear_error(model, message):
    with pytest.raises(MujocoModelError, match=message) as caught:
        MujocoEnvironment(model, {"tip": TIP})
    assert "\n" not in str(caught.value)


@pytest.mark.parametrize(("extract", "message"), [
    (lambda t: t.sensor("no such sensor"), "outcome 'tip': its function raised"),
    (lambda t: [1.0, 2.0, 3.0], "outcome 'tip': its function returned .* expected None or 2 numbers"),
])
def test_a_bad_outcome_function_raises_one_clear_error_at_construction(extract, message):
    with pytest.raises(OutcomeFunctionError, match=message) as caught:
        MujocoEnvironment(PENDULUM, {"tip": Outcome(TIP.space, extract)}, duration=0.2, settle=0.0, threads=1)
    assert "\n" not in str(caught.value)


def test_the_environment_reports_the_mujoco_version(arm):
    import mujoco

    assert arm.versions() == {"mujoco": mujoco.__version__}


def test_render_writes_an_animated_gif_an_mp4_and_a_png_strip_of_the_movement(arm, tmp_path):
    import av
    from PIL import Image

    from sgim.envs.mujoco.render import render_movement

    done = render_movement(arm, arm.example("place"), gif=tmp_path / "m.gif", strip=tmp_path / "m.png",
                           mp4=tmp_path / "m.mp4", fps=2, width=64, height=48, strip_frames=3)
    assert done["frames"] == 5 and "place" in done["outcomes"]
    with Image.open(tmp_path / "m.gif") as gif:
        assert gif.n_frames > 1 and gif.size == (64, 48)        # Pillow merges identical consecutive frames
    with Image.open(tmp_path / "m.png") as strip:
        assert strip.size == (3 * 64, 48) and np.asarray(strip.convert("L")).std() > 5     # not blank
    with av.open(str(tmp_path / "m.mp4")) as video:
        decoded = [frame.to_ndarray(format="rgb24") for frame in video.decode(video=0)]
    assert len(decoded) == 5 and decoded[0].shape == (48, 64, 3) and decoded[-1].std() > 5


def _ball_seen(images):
    """Per frame, whether any pixel has the ball's red (arm.xml: rgba 0.85 0.2 0.15)."""
    return [bool(np.any((i[..., 0] > 150) & (i[..., 1] < 90) & (i[..., 2] < 90))) for i in images]


def test_the_follow_camera_keeps_a_thrown_ball_in_view_where_a_fixed_camera_loses_it(arm):
    from sgim.envs.mujoco.render import frames

    followed, _ = frames(arm, arm.example("throw"), fps=10, width=320, height=240)       # MujocoArm follows the ball
    fixed, _ = frames(arm, arm.example("throw"), fps=10, width=320, height=240, camera="near")
    assert all(_ball_seen(followed)) and not all(_ball_seen(fixed))
    with pytest.raises(ValueError, match="no body of that name"):
        frames(arm, arm.example("throw"), follow="kite")


def test_sgim_render_rejects_a_bad_policy_with_one_line_and_exit_code_2(tmp_path):
    from typer.testing import CliRunner

    from sgim.cli import app

    done = CliRunner().invoke(app, ["render", "--theta", "0.5,2", "--gif", str(tmp_path / "m.gif")])
    assert done.exit_code == 2 and "expected 13 finite numbers in [-1, 1]" in done.output
    assert not (tmp_path / "m.gif").exists()


def test_the_mujoco_version_is_in_the_manifest_and_every_record(tmp_path):
    import json

    import mujoco
    import pyarrow.parquet as pq

    from sgim.experiment import sweep
    from sgim.experiment.spec import Experiment

    experiment = Experiment(conditions=("sagg-riac",), seeds=(0,), movements=20, eval_every=10,
                            environment={"factory": "mujoco_arm", "params": {
                                "threads": 1, "benchmark_movements": 10, "reach_step": 0.5, "throw_step": [2, 1]}},
                            teachers={"factory": "none", "seed": 0, "params": {}})
    sweep(experiment, tmp_path, jobs=1, show_progress=False)
    assert json.loads((tmp_path / "manifest.json").read_text())["versions"] == {"mujoco": mujoco.__version__}
    for path in (tmp_path / "runs").rglob("*.parquet"):
        identity = json.loads(pq.read_schema(path).metadata[b"sgim"])
        assert identity["versions"] == {"mujoco": mujoco.__version__}


def test_a_forked_worker_runs_movements_after_the_parent_used_its_thread_pool(arm):
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    theta = arm.example("throw")
    expected = arm.execute(theta)["throw"]                   # the parent's pool is running
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork")) as pool:
        assert np.array_equal(pool.submit(_throw_of, arm, theta).result(timeout=60), expected)
    assert np.array_equal(arm.execute(theta)["throw"], expected)


def _throw_of(env, theta):
    return env.execute(theta)["throw"]


def test_mujoco_arm_is_named_by_sgim_envs_and_by_experiment_files():
    from sgim.experiment.spec import build_environment

    assert sgim.envs.MujocoArm is MujocoArm
    assert isinstance(build_environment({"factory": "mujoco_arm", "params": {"threads": 1}}), MujocoArm)
