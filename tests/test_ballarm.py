"""BallArm's physics pinned by closed forms worked out by hand (L = H = 1, A = 10, T = 0.5, g = 9.81)."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import sgim
from conftest import assert_execute_matches_batch

L, H, A, T, G = 1.0, 1.0, 10.0, 0.5, 9.81


def policy(segments):
    """θ from [(acceleration in rad/s², duration in s), ...]; unused segments last 0 s."""
    theta = np.zeros(14)
    theta[1::2] = -1.0
    for i, (acc, dur) in enumerate(segments):
        theta[2 * i], theta[2 * i + 1] = acc / A, 2 * dur / T - 1
    return theta


def test_single_segment_is_half_a_t_squared(env):
    sim = env.simulate(policy([(6.0, 0.4)])[None])
    assert sim["phi"][0] == pytest.approx(0.5 * 6.0 * 0.4**2, abs=1e-14)
    assert sim["velocity"][0] == pytest.approx(6.0 * 0.4, abs=1e-14)


def test_segments_chain_position_and_velocity(env):
    sim = env.simulate(policy([(4.0, 0.5), (-2.0, 0.25)])[None])
    phi1, v1 = 0.5 * 4 * 0.25, 4 * 0.5
    assert sim["phi"][0] == pytest.approx(phi1 + v1 * 0.25 - 0.5 * 2 * 0.25**2, abs=1e-14)
    assert sim["velocity"][0] == pytest.approx(v1 - 2 * 0.25, abs=1e-14)


def test_release_straight_up_rises_by_v_squared_over_2g_and_lands_below_the_tip(env):
    # -A for t1 then +A for t2 = t1(1 + sqrt 2) ends at phi = 0 with phi_dot = sqrt(2) A t1: the tip
    # (L, H) moves straight up.
    t2 = T
    t1 = t2 / (1 + math.sqrt(2))
    theta = policy([(-A, t1), (A, t2)])
    speed = math.sqrt(2) * A * t1 * L
    out = env.execute(theta)
    assert env.simulate(theta[None])["phi"][0] == pytest.approx(0.0, abs=1e-12)
    assert out["throw"][1] == pytest.approx(H + speed**2 / (2 * G), abs=1e-12)
    assert out["throw"][0] == pytest.approx(L, abs=1e-12)
    assert "place" not in out


def test_a_throw_that_hits_the_wall_lands_at_twenty_minus_x_free(env):
    # three segments of +A: phi = 11.25 rad (below the horizontal, mod 2pi), phi_dot = 15 rad/s, so the
    # tip moves up and towards the wall.
    theta = policy([(A, 0.5), (A, 0.5), (A, 0.5)])
    sim = env.simulate(theta[None])
    phi, v = sim["phi"][0], sim["velocity"][0]
    x0, z0 = L * math.cos(phi), H + L * math.sin(phi)
    vx, vz = -L * v * math.sin(phi), L * v * math.cos(phi)
    x_free = x0 + vx * (vz + math.sqrt(vz**2 + 2 * G * z0)) / G
    assert x_free > 10
    assert env.execute(theta)["throw"][0] == pytest.approx(20 - x_free, abs=1e-12)
    assert sgim.envs.BallArm(wall=1e6).execute(theta)["throw"][0] == pytest.approx(x_free, abs=1e-12)


def test_zero_acceleration_places_at_zero_and_drops_from_the_tip(env):
    theta = np.zeros(14)
    out = env.execute(theta)
    assert out["place"].tolist() == [0.0]
    assert out["throw"].tolist() == [L, H]


def test_placing_needs_speed_below_v_max(env):
    assert "place" in env.execute(policy([(0.009 / 0.5, 0.5)]))
    assert "place" not in env.execute(policy([(0.011 / 0.5, 0.5)]))


def test_place_angle_is_wrapped_into_minus_pi_pi(env):
    # accelerate then decelerate symmetrically: phi = a t^2 with phi_dot = 0
    theta = policy([(10.0, 0.5), (-10.0, 0.5), (10.0, 0.5), (-10.0, 0.5)])
    out = env.execute(theta)
    expected = 2 * 10 * 0.5**2  # each accelerate/decelerate pair advances a t^2 = 2.5 rad: 5 rad in all
    wrapped = expected - 2 * math.pi * math.ceil((expected - math.pi) / (2 * math.pi))
    assert -math.pi < out["place"][0] <= math.pi
    assert out["place"][0] == pytest.approx(wrapped, abs=1e-12)


thetas = arrays(np.float64, 14, elements=st.floats(-1, 1))


@given(thetas)
def test_every_outcome_is_finite_and_inside_its_documented_range(theta):
    env = sgim.envs.BallArm()
    out = env.execute(theta)
    bounds = env.outcome_range()
    for key, value in out.items():
        low, high = bounds[key]
        assert np.all(np.isfinite(value))
        assert np.all(value >= low - 1e-9) and np.all(value <= high + 1e-9)
    assert ("place" in out) == (abs(env.simulate(theta[None])["velocity"][0]) < env.v_max)


@given(st.lists(thetas, min_size=1, max_size=8))
def test_execute_equals_the_matching_row_of_execute_batch(rows):
    assert_execute_matches_batch(sgim.envs.BallArm(), np.array(rows))


@pytest.mark.parametrize("theta, message", [
    (np.zeros(13), r"shape \(14,\)"),
    (np.zeros((2, 14)), r"shape \(14,\)"),
    (np.r_[np.zeros(13), 1.5], "dimension 13 is 1.5"),
    (np.r_[np.nan, np.zeros(13)], "finite"),
])
def test_bad_policies_raise_value_errors_naming_the_problem(env, theta, message):
    with pytest.raises(ValueError, match=message):
        env.execute(theta)


def test_execute_batch_rejects_policies_outside_the_box(env):
    with pytest.raises(ValueError, match="row 1, dimension 3"):
        env.execute_batch(np.array([np.zeros(14), np.r_[0, 0, 0, -2, np.zeros(10)]]))


@pytest.mark.parametrize("kwargs, message", [
    ({"pivot_height": 0.5}, "below the ground"),
    ({"max_duration": 0}, "max_duration"),
    ({"wall": 0.5}, "wall"),
])
def test_bad_constants_are_rejected(kwargs, message):
    with pytest.raises(ValueError, match=message):
        sgim.envs.BallArm(**kwargs)


def test_benchmark_is_fixed_and_covers_the_reachable_grid(env):
    bench = env.benchmark()
    again = sgim.envs.BallArm().benchmark()
    assert set(bench) == {"throw", "place"}
    assert np.array_equal(bench["throw"], again["throw"]) and np.array_equal(bench["place"], again["place"])
    assert bench["throw"].shape == (231, 2)                    # every point of the 21 x 11 grid is reachable
    assert env.outcome_spaces["throw"].contains(bench["throw"]).all()
    angles = bench["place"][:, 0]
    assert len(angles) == 64 and angles.max() == pytest.approx(math.pi) and angles.min() > -math.pi
    np.testing.assert_allclose(np.diff(angles), 2 * math.pi / 64)


def test_benchmark_drops_unreachable_grid_points():
    # a weak arm cannot throw far: the far part of the grid is not reachable and is left out
    weak = sgim.envs.BallArm(max_acceleration=2.0)
    points = weak.benchmark()["throw"]
    assert 0 < len(points) < 231
    reach = weak.simulate(weak.full_duration_policies(np.linspace(-7, 7, 201), np.linspace(0, 1, 181)))
    landed = np.stack([reach["x"], reach["h"]], axis=1)
    for point in points:
        assert np.min(np.max(np.abs(landed - point), axis=1)) <= 0.5 + 0.05


def test_full_duration_policies_release_at_the_requested_speed(env):
    speeds = np.array([-30.0, -3.0, 0.0, 12.5, 34.0])
    thetas = env.full_duration_policies(speeds, np.linspace(0, 1, 7))
    sim = env.simulate(thetas)
    np.testing.assert_allclose(sim["velocity"], np.repeat(speeds, 7), atol=1e-9)
