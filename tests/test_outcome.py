"""Outcome level: progress, interest, the split rule and mode 2's distribution on constructed cases."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import sgim
from mode_two import probabilities
from sgim.outcome import InterestMapping, progress

LINE = {"line": sgim.OutcomeSpace([0.0], [1.0])}
SQUARE = {"square": sgim.OutcomeSpace([0.0, 0.0], [1.0, 1.0])}


def mapping(spaces=LINE, kappa=(1.0,), **config):
    return InterestMapping(spaces, list(kappa), sgim.Config(**config))


def test_progress_is_zero_without_change_in_both_forms():
    for form in ("cosh", "tanh"):
        for gamma in (0.0, 0.3, 1.0):
            assert progress(gamma, gamma, 10, 1000.0, form) == 0.0


def test_progress_as_printed_is_twice_cosh_minus_one():
    assert progress(0.5, 0.49, 10, 1000.0, "cosh") == pytest.approx(2 * (math.cosh(1.0) - 1))
    assert progress(0.49, 0.5, 10, 1000.0, "cosh") == pytest.approx(2 * (math.cosh(1.0) - 1))  # magnitude


def test_tanh_progress_is_signed_and_bounded():
    assert progress(0.5, 0.49, 10, 1000.0, "tanh") == pytest.approx(2 / (1 + math.exp(-1)) - 1)
    assert progress(0.49, 0.5, 10, 1000.0, "tanh") < 0
    assert -1 <= progress(0.0, 1.0, 1, 1000.0, "tanh") < 0 < progress(1.0, 0.0, 1, 1000.0, "tanh") <= 1


@given(st.floats(0, 1), st.floats(0, 1), st.integers(1, 50), st.sampled_from(["cosh", "tanh"]))
def test_progress_is_finite_for_any_competences(gamma1, gamma2, n, form):
    assert math.isfinite(progress(gamma1, gamma2, n, 1000.0, form))


def test_interest_is_the_mean_of_the_last_delta_progresses_over_kappa():
    m = mapping(kappa=(2.0,), delta=3, g_max=100)
    tree = m.tree("line", 0)
    rng = np.random.default_rng(0)
    for p in (100.0, 1.0, 2.0, 3.0):
        tree.add(np.array([0.5]), 0, 0.1, p, rng)
    assert m.interest[0, 0] == pytest.approx((1 + 2 + 3) / 3 / 2.0)


def test_a_leaf_splits_where_the_interest_differs_not_where_it_is_flat():
    m = mapping(g_max=10, n_split_candidates=200)
    tree = m.tree("line", 0)
    rng = np.random.default_rng(3)
    goals = np.r_[np.linspace(0.02, 0.40, 6), np.linspace(0.60, 0.98, 5)]
    for i, g in enumerate(goals):                          # interleaved in time, high progress below 0.5
        tree.add(np.array([g]), 0, 0.5, 5.0 if g < 0.5 else 0.0, rng)
        assert (tree.root.children is None) == (i < 10)
    assert 0.40 < tree.root.cut_value <= 0.60
    left, right = tree.root.children
    assert left.high[0] == right.low[0] == tree.root.cut_value
    assert m.interest[left.id, 0] == pytest.approx(5.0) and m.interest[right.id, 0] == 0.0
    assert np.isnan(m.interest[tree.root.id, 0])               # a split leaf is no longer a pair


def test_the_split_dimension_is_the_one_along_which_interest_changes():
    m = mapping(spaces=SQUARE, g_max=10, n_split_candidates=200)
    tree = m.tree("square", 0)
    rng = np.random.default_rng(0)
    for i in range(11):
        x, y = (i * 0.37) % 1.0, (i + 0.5) / 11
        tree.add(np.array([x, y]), 0, 0.5, 7.0 if y > 0.5 else 0.0, rng)
    assert tree.root.cut_dim == 1


def test_no_split_when_every_goal_is_the_same():
    m = mapping(g_max=3)
    tree = m.tree("line", 0)
    rng = np.random.default_rng(0)
    for p in range(8):
        tree.add(np.array([0.25]), 0, 0.5, float(p), rng)
    assert tree.root.children is None and len(tree.root.members[0]) == 8


def test_split_children_never_empty_and_partition_the_goals():
    m = mapping(g_max=4)
    tree = m.tree("line", 0)
    rng = np.random.default_rng(1)
    for _ in range(200):
        tree.add(rng.random(1), 0, rng.random(), float(rng.random()), rng)
    leaves = [r for r in m.regions if r.children is None]
    assert sum(r.count() for r in leaves) == 200
    for leaf in leaves:
        pts = tree.goals.view()[leaf.members[0]]
        assert np.all(pts >= leaf.low) and np.all(pts <= leaf.high)


def test_mode_two_probabilities_equal_the_formula_on_a_hand_built_tree():
    m = mapping(kappa=(1.0, 2.0), g_max=100)
    tree = m.tree("line", 0)
    rng = np.random.default_rng(0)
    tree._cut(tree.root, 0, 0.5)                                 # two leaves by hand
    left, right = tree.root.children
    for goal, strategy, p in [(0.2, 0, 4.0), (0.2, 1, 6.0), (0.8, 0, 1.0), (0.8, 1, 0.0)]:
        tree.add(np.array([goal]), strategy, 0.5, p, rng)
    interest = {(left.id, 0): 4.0, (left.id, 1): 3.0, (right.id, 0): 1.0, (right.id, 1): 0.0}
    low = min(interest.values())
    total = sum(v - low for v in interest.values())
    pairs, p = probabilities(m)
    got = {divmod(int(k), 2): float(q) for k, q in zip(pairs, p, strict=True)}
    assert got == pytest.approx({pair: (v - low) / total for pair, v in interest.items()})


def test_mode_two_is_uniform_when_every_interest_is_equal():
    m = mapping(kappa=(1.0, 1.0, 1.0))
    pairs, p = probabilities(m)
    assert len(pairs) == 3 and np.allclose(p, 1 / 3)


def test_mode_two_weights_survive_huge_progress():
    m = mapping(kappa=(1.0, 1.0), g_max=100)
    tree = m.tree("line", 0)
    rng = np.random.default_rng(0)
    tree.add(np.array([0.3]), 0, 0.5, progress(1.0, 0.0, 1, 1000.0), rng)
    tree.add(np.array([0.3]), 1, 0.5, progress(1.0, 0.0, 1, 1000.0), rng)
    _, p = probabilities(m)
    assert np.all(np.isfinite(p)) and p.sum() == pytest.approx(1.0)


def test_per_strategy_partition_keeps_one_tree_per_space_and_strategy():
    m = mapping(kappa=(1.0, 2.0), partition="per-strategy", g_max=3)
    rng = np.random.default_rng(0)
    for i in range(10):
        m.update("line", 0, np.array([i / 10]), 0.5, float(i), rng)
    assert m.tree("line", 0) is not m.tree("line", 1)
    assert m.tree("line", 1).root.children is None             # strategy 1 never split
    assert m.tree("line", 0).root.children is not None


def test_two_level_draws_follow_mode_two_probabilities_across_blocks():
    from sgim.outcome import BLOCK_LEAVES

    m = mapping(kappa=(1.0, 2.0), g_max=3, min_region_width=0.0)
    rng = np.random.default_rng(0)
    while len(m.regions) < 3 * BLOCK_LEAVES:                       # several blocks of leaves
        m.update("line", int(rng.integers(2)), rng.random(1), 0.5, float(rng.exponential()) ** 3, rng)
    pairs, p = probabilities(m)
    assert len({int(k) // (2 * BLOCK_LEAVES) for k in pairs}) >= 2
    draws = 60_000
    counts = {}
    for _ in range(draws):
        region, strategy = m.draw_pair(rng)
        key = region.id * 2 + strategy
        counts[key] = counts.get(key, 0) + 1
    assert set(counts) <= set(pairs.tolist())                   # only live pairs are ever drawn
    expected = dict(zip(pairs.tolist(), p, strict=True))
    top = sorted(expected, key=expected.get)[-20:]              # the likeliest pairs: frequencies match
    for key in top:
        assert abs(counts.get(key, 0) / draws - expected[key]) < 5 * np.sqrt(expected[key] / draws) + 1e-4


def test_two_level_draw_is_uniform_when_every_interest_is_equal():
    from sgim.outcome import BLOCK_LEAVES

    m = mapping(kappa=(1.0, 1.0, 1.0), g_max=3, min_region_width=0.0)
    rng = np.random.default_rng(1)
    while len(m.regions) < BLOCK_LEAVES + 200:                    # two blocks, every progress 0
        m.update("line", int(rng.integers(3)), rng.random(1), 0.5, 0.0, rng)
    pairs, p = probabilities(m)
    assert np.allclose(p, 1 / len(pairs))
    draws = np.array([m.draw_pair(rng)[0].id >= BLOCK_LEAVES for _ in range(20_000)])
    live_second = sum(1 for k in pairs if int(k) // 3 >= BLOCK_LEAVES) / len(pairs)
    assert abs(draws.mean() - live_second) < 0.02                # pairs of the second block: their share
