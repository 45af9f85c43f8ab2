import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import sgim


def test_box_contains_samples_and_clips():
    box = sgim.Box([-1, 0], [1, 2])
    assert box.dim == 2
    assert box.contains([0, 1]) and not box.contains([0, 2.5])
    assert box.contains(np.array([[0, 1], [2, 1]])).tolist() == [True, False]
    draws = box.sample(np.random.default_rng(0), 1000)
    assert draws.shape == (1000, 2) and box.contains(draws).all()
    assert box.clip(np.array([5.0, -5.0])).tolist() == [1.0, 0.0]


def test_box_sampling_is_determined_by_the_generator():
    box = sgim.Box([-1] * 3, [1] * 3)
    a = box.sample(np.random.default_rng(7), 5)
    b = box.sample(np.random.default_rng(7), 5)
    assert np.array_equal(a, b)


@pytest.mark.parametrize("low, high, message", [
    ([0, 0], [1], "dimensions"),
    ([1], [0], "low must be < high"),
    ([], [], "empty"),
    ([np.nan], [1], "finite"),
])
def test_box_rejects_bad_bounds(low, high, message):
    with pytest.raises(ValueError, match=message):
        sgim.Box(low, high)


def test_box_check_names_shape_and_out_of_box_dimension():
    box = sgim.Box([-1] * 3, [1] * 3)
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        box.check(np.zeros(4))
    with pytest.raises(ValueError, match=r"dimension 2 is 1\.5"):
        box.check([0, 0, 1.5])
    with pytest.raises(ValueError, match="row 1, dimension 0"):
        box.check([[0, 0, 0], [-3, 0, 0]])


def test_euclidean_distance_is_normalised_by_the_diagonal_and_clipped():
    space = sgim.OutcomeSpace([-10, 0], [10, 10])
    assert space.diagonal == pytest.approx(math.sqrt(500))
    assert space.distance([0, 0], [10, 5]) == pytest.approx(math.sqrt(125 / 500))
    assert space.distance([0, 0], [100, 0]) == 1.0            # outside the box: clipped


def test_angular_distance_wraps():
    space = sgim.OutcomeSpace([-math.pi], [math.pi], periodic=True)
    assert space.diagonal == pytest.approx(math.pi)
    assert space.distance([3.0], [-3.0]) == pytest.approx((2 * math.pi - 6) / math.pi)
    assert space.distance([0.0], [math.pi]) == pytest.approx(1.0)
    assert space.difference(np.array([-3.0]), np.array([3.0]))[0] == pytest.approx(2 * math.pi - 6)


def test_custom_distance_is_used_and_clipped():
    space = sgim.OutcomeSpace([0], [1], distance=lambda a, b: 3 * np.abs(a - b)[..., 0])
    assert space.distance([0.1], [0.2]) == pytest.approx(0.3)
    assert space.distance([0.0], [1.0]) == 1.0


@given(st.lists(st.floats(-50, 50), min_size=2, max_size=2), st.lists(st.floats(-50, 50), min_size=2, max_size=2))
def test_distance_is_a_symmetric_number_in_unit_interval(a, b):
    for space in (sgim.OutcomeSpace([-10, 0], [10, 10]), sgim.OutcomeSpace([-3, -3], [3, 3], periodic=[True, False])):
        d = space.distance(a, b)
        assert 0.0 <= d <= 1.0
        assert d == pytest.approx(space.distance(b, a))
