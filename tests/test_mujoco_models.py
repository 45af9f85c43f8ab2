"""MuJoCo models nobody here wrote: motors refused or converted, outcomes read from bodies and contacts without
sensors, benchmarks from explicit goals or a teacher, the default amplitude."""

import importlib.resources
import os

import numpy as np
import pytest

if os.environ.get("CI") != "true":                     # under CI the extra is installed: never skip there
    pytest.importorskip("sgim.envs.mujoco", reason="MuJoCo is not installed (pip install 'sgim[mujoco]')")
    pytest.importorskip("gymnasium", reason="Gymnasium's MJCF assets are not installed (pip install 'sgim[test]')")

import mujoco

import sgim
from sgim.envs.mujoco import (
    MujocoArm,
    MujocoEnvironment,
    MujocoModelError,
    Outcome,
    ServoError,
    actuator_kind,
    grid_goals,
    position_servos,
    teacher_goals,
)


def gymnasium_asset(name: str) -> str:
    """A model shipped in Gymnasium's wheel (motor-driven, no sensors)."""
    return str(importlib.resources.files("gymnasium") / "envs" / "mujoco" / "assets" / name)


FINGERTIP = Outcome(sgim.OutcomeSpace([-0.25, -0.25], [0.25, 0.25]), lambda t: t.body("fingertip")[-1, :2])

# A paddle on a rail and a crate on the ground; no sensors.
PUSH = """
<mujoco>
  <option timestep="0.005"/>
  <worldbody>
    <geom name="ground" type="plane" size="2 2 0.1"/>
    <body name="pusher" pos="0 0 0.05">
      <joint name="rail" type="slide" axis="1 0 0" range="-0.6 0.6"/>
      <geom name="paddle" type="box" size="0.02 0.1 0.04" mass="1"/>
      <site name="front" pos="0.02 0 0"/>
    </body>
    <body name="crate" pos="0.3 0 0.05">
      <freejoint/>
      <geom name="box" type="box" size="0.05 0.05 0.05" mass="0.2"/>
    </body>
  </worldbody>
  <actuator><position joint="rail" kp="200" dampratio="1" ctrlrange="-0.6 0.6"/></actuator>
</mujoco>
"""


def moved(t):
    """How far the crate went along x, when the paddle touched it."""
    return [t.body("crate")[-1, 0] - t.body("crate")[0, 0]] if t.touching("pusher", "crate").any() else None


@pytest.mark.parametrize("asset", ["reacher.xml", "pusher.xml"])
def test_a_motor_driven_model_is_refused_in_one_line_naming_its_motors_and_the_conversion(asset):
    with pytest.raises(MujocoModelError) as caught:
        MujocoEnvironment(gymnasium_asset(asset), {"tip": FINGERTIP})
    message = str(caught.value)
    assert "\n" not in message and "motor: #0, #1" in message and "position_servos(model, kp=...)" in message


@pytest.mark.parametrize(("model", "message"), [
    ("<mujoco><worldbody><body></mujoco>", "MJCF string does not load"),
    ("/nonexistent/robot.xml", "MJCF model '/nonexistent/robot.xml': no such file"),
])
def test_a_model_that_does_not_load_is_one_line_from_both_entry_points(model, message):
    entries = ((lambda m: position_servos(m, kp=10.0), ServoError),
               (lambda m: MujocoEnvironment(m, {"tip": FINGERTIP}), MujocoModelError))
    for entry, error in entries:
        with pytest.raises(error, match=message) as caught:
            entry(model)
        assert "\n" not in str(caught.value)


def test_position_servos_turns_reachers_motors_into_servos_that_hold_the_posture_asked_for():
    with pytest.raises(ServoError, match=r"actuator '#0': its joint 'joint0' has no range; give ctrlrange="):
        position_servos(gymnasium_asset("reacher.xml"), kp=20.0)
    spec = position_servos(gymnasium_asset("reacher.xml"), kp=20.0, ctrlrange={"#0": (-3.0, 3.0)})
    model = spec.compile()
    assert [actuator_kind(model, i) for i in range(model.nu)] == ["position", "position"]
    np.testing.assert_array_equal(model.actuator_forcerange, [[-200, 200], [-200, 200]])   # gear 200 × |ctrl| ≤ 1
    np.testing.assert_array_equal(model.actuator_ctrlrange, [[-3, 3], [-3, 3]])
    env = MujocoEnvironment(spec, {"tip": FINGERTIP}, basis=2, duration=1.0, settle=1.5, threads=1)
    posture = np.array([1.0, -1.2])
    theta = np.repeat((posture - env.q0) / env.amplitude, 2)
    data = mujoco.MjData(model)
    data.qpos[:2] = posture
    mujoco.mj_kinematics(model, data)
    np.testing.assert_allclose(env.execute(theta)["tip"], data.xpos[model.body("fingertip").id][:2], atol=2e-3)


def test_position_servos_takes_force_limits_and_leaves_existing_servos_alone():
    spec = position_servos(gymnasium_asset("pusher.xml"), kp=[10.0] * 7, forcerange=1.5)
    model = spec.compile()
    assert {actuator_kind(model, i) for i in range(model.nu)} == {"position"}
    np.testing.assert_array_equal(model.actuator_forcerange, [[-1.5, 1.5]] * 7)
    again = position_servos(spec, kp=99.0).compile()               # nothing left to convert
    np.testing.assert_array_equal(again.actuator_gainprm[:, 0], model.actuator_gainprm[:, 0])
    with pytest.raises(ServoError, match="kp must be one positive number or one per converted actuator"):
        position_servos(gymnasium_asset("pusher.xml"), kp=[1.0, 2.0])


def test_body_site_and_contact_outcomes_need_no_sensor_in_the_model():
    env = MujocoEnvironment(PUSH, {"moved": Outcome(sgim.OutcomeSpace([0.0], [1.0]), moved)}, basis=2,
                            duration=1.0, settle=0.5, threads=1)
    assert env.model.nsensor == 0
    pushed, held = env.simulate(np.array([[1.0, 1.0], [-1.0, -1.0]]))
    assert pushed.body("crate")[-1, 0] - pushed.body("crate")[0, 0] > 0.2          # target 0.6: shoved 0.3 m on
    assert abs(held.body("crate")[-1, 0] - 0.3) < 1e-3
    np.testing.assert_allclose(pushed.site("front")[:, 0], pushed.body("pusher")[:, 0] + 0.02, atol=1e-9)
    touches = pushed.contacts("paddle", "box")
    assert len(touches) and np.all(touches.force >= 0) and touches.force.max() > 1.0
    assert set(touches.geom1) | set(touches.geom2) == {"paddle", "box"}
    assert 0.0 < touches.time[0] < 1.0                                             # the paddle had to get there
    np.testing.assert_array_equal(pushed.touching("pusher", "crate"), pushed.touching("paddle", "box"))  # by body
    assert not held.touching("pusher").any() and held.touching("crate", "ground")[10:].all()
    assert env.execute(np.array([1.0, 1.0]))["moved"][0] > 0.2 and env.execute(np.array([-1.0, -1.0])) == {}
    with pytest.raises(KeyError, match="no geom or body named 'lid'"):
        pushed.contacts("lid")


def test_contacts_read_from_the_recording_match_the_models_own_contact_sensor():
    arm = MujocoArm(threads=1)
    throw = arm.simulate(arm.example("throw")[None])[0]
    sensor = throw.sensor("ball_floor")[:, 0] > 0
    helper = throw.touching("ball", "floor")
    assert sensor.sum() > 100
    np.testing.assert_array_equal(helper[:-1], sensor[1:])          # MuJoCo computes sensors before it integrates


def test_the_default_amplitude_keeps_random_targets_inside_the_range_from_the_start():
    arm = MujocoArm(threads=1)
    np.testing.assert_allclose(arm.q0 - arm.amplitude, arm.ctrl_low)                 # the start is mid-range
    thetas = arm.policy_space.sample(np.random.default_rng(0), 200)
    raw = arm.q0 + arm.amplitude * np.einsum("sk,njk->nsj", arm._basis, thetas[:, :12].reshape(200, 3, 4))
    assert np.all((raw >= arm.ctrl_low - 1e-12) & (raw <= arm.ctrl_high + 1e-12))    # nothing is clipped
    puck = Outcome(sgim.OutcomeSpace([-1, -1], [1, 1]), lambda t: t.body("object")[-1, :2])
    pusher = MujocoEnvironment(position_servos(gymnasium_asset("pusher.xml"), kp=10.0), {"puck": puck}, basis=2,
                               duration=0.5, settle=0.0, threads=1)
    elbow = pusher.model.actuator_trnid[3, 0]                                        # starts at 0, its range's top
    assert pusher.q0[3] == pusher.model.jnt_range[elbow, 1] == 0.0
    assert pusher.amplitude[3] == pytest.approx(-pusher.model.jnt_range[elbow, 0])   # so: the whole range below it


def test_a_benchmark_is_explicit_goals_or_a_function_of_the_environment_such_as_a_teachers_outcomes():
    space = sgim.OutcomeSpace([0.0], [1.0])
    grid = grid_goals(space, 0.25)
    np.testing.assert_allclose(grid[:, 0], [0, 0.25, 0.5, 0.75, 1.0])
    pushes = np.array([[1.0, 1.0], [0.6, 0.8], [-1.0, -1.0]])
    outcome = Outcome(space, moved, benchmark=lambda env: teacher_goals(sgim.Teacher("pusher", pushes[:2], env=env),
                                                                        "moved"))
    env = MujocoEnvironment(PUSH, {"moved": outcome}, basis=2, duration=1.0, settle=0.5, threads=1)
    shown = [out["moved"][0] for out in env.execute_batch(pushes[:2])]
    np.testing.assert_allclose(np.sort(env.benchmark()["moved"][:, 0]), np.sort(shown))
    cells = teacher_goals(sgim.Teacher("pusher", pushes[:2], env=env), "moved", cells=4)
    assert np.all(np.abs(cells[:, 0] - np.floor(cells[:, 0] * 4) / 4 - 0.125) < 1e-12)   # cell centres
    bad = Outcome(space, moved, benchmark=lambda env: np.zeros((0, 1)))
    with pytest.raises(ValueError, match="its benchmark must be"):
        MujocoEnvironment(PUSH, {"moved": bad}, basis=2, duration=1.0, settle=0.5, threads=1).benchmark()
