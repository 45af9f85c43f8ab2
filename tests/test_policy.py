"""Policy level: memory index, inverse models and the ask/tell simplex."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import sgim
from sgim.policy.inverse import infer, lwlr
from sgim.policy.memory import BUFFER, Memory, OutcomeIndex
from sgim.policy.simplex import NelderMead

SPACES = [sgim.OutcomeSpace([-10, 0], [10, 10]), sgim.OutcomeSpace([-math.pi], [math.pi], periodic=True),
          sgim.OutcomeSpace([0, -1], [1, 1], periodic=[True, False])]


@given(st.integers(0, 2), st.integers(1, 3 * BUFFER + 37), st.integers(1, 12), st.integers(0, 2**32 - 1))
def test_index_finds_the_same_neighbours_as_brute_force(which, n, k, seed):
    space = SPACES[which]
    rng = np.random.default_rng(seed)
    index = OutcomeIndex(space)
    points = space.low + space.width * rng.random((n, space.dim)) * 1.2 - 0.1 * space.width
    for i, point in enumerate(points):
        index.add(point, 1000 + i)
    goals = space.sample(rng, 5)
    d, i = index.nearest(goals, k)
    brute = space.distance(points[None, :, :], goals[:, None, :])
    expected = np.sort(brute, axis=1)[:, :k]
    np.testing.assert_allclose(d[:, : min(k, n)], expected, atol=1e-12)
    assert np.all(i[:, : min(k, n)] >= 0)
    if k > n:
        assert np.all(np.isinf(d[:, n:])) and np.all(i[:, n:] == -1)


def test_index_keeps_a_logarithmic_number_of_trees():
    index = OutcomeIndex(SPACES[0])
    rng = np.random.default_rng(0)
    for i in range(BUFFER * 37):
        index.add(rng.random(2), i)
    sizes = [stop - start for start, stop, _ in index.trees()]
    assert sizes == [BUFFER * 32, BUFFER * 4, BUFFER]            # 37 = 100101 in binary
    structure = [(a, b) for a, b, _ in index.trees()]
    index.rebuild()
    assert [(a, b) for a, b, _ in index.trees()] == structure


def test_memory_stores_every_outcome_type_with_its_movement():
    memory = Memory(2, {"a": SPACES[0], "b": SPACES[1]})
    memory.add(np.array([0.1, 0.2]), {"a": np.array([1.0, 1.0])})
    memory.add(np.array([0.3, 0.4]), {"a": np.array([2.0, 2.0]), "b": np.array([0.5])})
    assert len(memory) == 2 and memory.count("a") == 2 and memory.count("b") == 1
    _d, ids, pts = memory.nearest("b", np.array([[0.4]]), 2)
    assert ids[0].tolist() == [1, -1] and pts[0, 0, 0] == 0.5


def test_lwlr_recovers_a_linear_map_exactly():
    space = SPACES[0]
    rng = np.random.default_rng(0)
    outcomes = space.sample(rng, 10)
    a, b = rng.normal(size=(2, 3)), rng.normal(size=3)
    thetas = outcomes @ a + b
    goal = np.array([1.5, 4.0])
    dists = space.distance(outcomes, goal)
    got = lwlr(space, goal[None], dists[None], outcomes[None], thetas[None], ridge=0.0)
    np.testing.assert_allclose(got[0], goal @ a + b, atol=1e-9)


def test_lwlr_regresses_across_the_periodic_seam():
    space = SPACES[1]
    angles = np.array([3.0, 3.1, -3.1, -3.0])                   # both sides of ±pi
    unwrapped = np.array([3.0, 3.1, 2 * math.pi - 3.1, 2 * math.pi - 3.0])
    thetas = np.stack([unwrapped, 2 * unwrapped], axis=1)       # θ linear in the unwrapped angle
    goal = np.array([math.pi])
    got = lwlr(space, goal[None], space.distance(angles[:, None], goal)[None], angles[None, :, None],
               thetas[None], ridge=0.0)
    np.testing.assert_allclose(got[0], [math.pi, 2 * math.pi], atol=1e-9)


def test_nearest_neighbour_inverse_returns_the_stored_policy():
    memory = Memory(3, {"a": SPACES[0]})
    memory.add(np.array([0.1, 0.1, 0.1]), {"a": np.array([0.0, 0.0])})
    memory.add(np.array([0.9, 0.9, 0.9]), {"a": np.array([5.0, 5.0])})
    box = sgim.Box([0, 0, 0], [1, 1, 1])
    policies, known = infer(memory, "a", np.array([[4.0, 4.0], [-1.0, 0.0]]), sgim.Config(inverse_model="nn"), box)
    assert known.all() and policies.tolist() == [[0.9] * 3, [0.1] * 3]


def test_simplex_ask_tell_minimises_a_quadratic_one_evaluation_at_a_time():
    rng = np.random.default_rng(0)
    target = np.array([0.3, -0.2, 0.5])

    def f(x):
        return float(np.sum((x - target) ** 2))

    start = rng.uniform(-1, 1, (4, 3))
    nm = NelderMead(start, [f(x) for x in start], -np.ones(3), np.ones(3))
    for _ in range(300):
        x = nm.ask()
        nm.tell(x, f(x))
    best = int(np.argmin(nm.f))
    assert nm.f[best] < 1e-8 and np.allclose(nm.x[best], target, atol=1e-4)


def test_simplex_candidates_stay_in_the_box():
    nm = NelderMead(np.array([[0.9, 0.9], [1.0, 0.8], [0.8, 1.0]]), [3.0, 2.0, 1.0], np.zeros(2), np.ones(2))
    for _ in range(50):
        x = nm.ask()
        assert np.all(x >= 0) and np.all(x <= 1)
        nm.tell(x, -float(x.sum()))                               # pushes towards the corner


def test_simplex_needs_n_plus_one_vertices():
    with pytest.raises(ValueError, match="n \\+ 1 vertices"):
        NelderMead(np.zeros((3, 3)), np.zeros(3), -np.ones(3), np.ones(3))


def test_a_periodic_outcome_a_hair_below_the_box_is_indexed():
    space = SPACES[1]
    index = OutcomeIndex(space)
    below = np.nextafter(-math.pi, -np.inf)
    for i in range(BUFFER):
        index.add(np.array([below if i == 0 else 0.01 * i]), i)            # the flush puts it in a tree
    d, i = index.nearest(np.array([[math.pi]]), 1)
    assert i[0, 0] == 0 and d[0, 0] < 1e-12


def test_a_batch_of_movements_is_stored_exactly_as_one_at_a_time():
    """``Memory.add_batch`` (mimicry and random episodes) leaves the same points, ids and trees as ``add``."""
    spaces = {"a": sgim.OutcomeSpace([0, 0], [1, 1]), "b": sgim.OutcomeSpace([0], [1])}
    rng = np.random.default_rng(1)
    one, batch = Memory(3, spaces), Memory(3, spaces)
    for size in (7, BUFFER - 3, 10, 2 * BUFFER + 5, 1):
        thetas = rng.random((size, 3))
        outs = [{"a": rng.random(2), **({"b": rng.random(1)} if rng.random() < 0.5 else {})} for _ in thetas]
        ids = [one.add(theta, out) for theta, out in zip(thetas, outs, strict=True)]
        assert batch.add_batch(thetas, outs) == ids
    np.testing.assert_array_equal(one.thetas.view(), batch.thetas.view())
    for name in spaces:
        mine, theirs = one.index[name], batch.index[name]
        np.testing.assert_array_equal(mine.points.view(), theirs.points.view())
        np.testing.assert_array_equal(mine.ids.view(), theirs.ids.view())
        assert [(a, b) for a, b, _ in mine.trees()] == [(a, b) for a, b, _ in theirs.trees()]
