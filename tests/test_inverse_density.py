"""The inverse model does not get worse as the memory fills: copies collapse, slopes keep their size,
L⁻¹ stays inside one family of policies (docs/decisions/learner.md, "An inverse model that does not degrade")."""

import json
from pathlib import Path

import numpy as np
import pytest

import sgim
from sgim.experiment import Experiment
from sgim.policy.inverse import (
    FAMILY_CUT,
    equivalent_weights,
    family_weights,
    infer,
    lwlr,
    lwlr_by_reach,
    nonnegative_weights,
)
from sgim.policy.memory import Memory
from sgim.policy.neighbourhood import collapse_duplicates, distinct_nearest

ANGLE = sgim.OutcomeSpace([-np.pi], [np.pi], periodic=True)


def placer_memory(env, teachers, copies: int) -> Memory:
    """The placer's demonstrations, each stored ``copies`` times (as mimicry piles them up)."""
    placer = next(t for t in teachers if t.name == "placer")
    memory = Memory(env.policy_space.dim, env.outcome_spaces)
    for _ in range(copies):
        for theta, out in zip(placer.policies, placer.outcomes, strict=True):
            memory.add(theta, out)
    return memory


def test_collapse_duplicates_keeps_the_first_copy_of_each_outcome_nearest_first():
    outcomes = np.array([[[0.1], [0.1], [0.3], [0.1], [0.2], [0.0]]])
    dists = np.array([[0.01, 0.01, 0.02, 0.01, 0.03, np.inf]])
    ids = np.array([[4, 7, 2, 9, 5, -1]])
    d, i, o, found = collapse_duplicates(dists, ids, outcomes, 3)
    assert i.tolist() == [[4, 2, 5]] and o[0, :, 0].tolist() == [0.1, 0.3, 0.2] and found.tolist() == [3]
    d, i, o, found = collapse_duplicates(dists, ids, outcomes, 5)
    assert i.tolist() == [[4, 2, 5, -1, -1]] and np.isinf(d[0, 3:]).all() and found.tolist() == [3]


def test_distinct_nearest_widens_the_query_past_the_copies(env, teachers):
    memory = placer_memory(env, teachers, copies=60)
    d, ids, outcomes = distinct_nearest(memory, "place", np.array([[0.3], [-2.0]]), 10)
    assert (ids >= 0).all()
    assert all(len(np.unique(row)) == 10 for row in outcomes[..., 0])       # ten different demonstrations
    assert (np.diff(d, axis=1) >= 0).all()


@pytest.mark.parametrize("copies", [1, 40])
def test_piled_up_copies_leave_the_interpolation_between_demonstrations_exact(env, teachers, copies):
    """With 40 copies of each demonstration the 10 nearest outcomes are copies of one or two: the earlier
    model (``fixed``) then returns a demonstration; the adaptive model still places between them."""
    placer = next(t for t in teachers if t.name == "placer")
    angles = np.array([out["place"][0] for out in placer.outcomes])
    goals = ((angles[:-1] + angles[1:]) / 2)[:, None]                      # midway between demonstrations
    memory = placer_memory(env, teachers, copies)
    gaps = {}
    for density in ("adaptive", "fixed"):
        policies, known = infer(memory, "place", goals, sgim.Config(lwlr_density=density), env.policy_space)
        reached = [env.execute(p) for p in policies]
        assert known.all() and all("place" in out for out in reached)      # every answer places
        gaps[density] = np.abs([out["place"][0] for out in reached] - goals[:, 0]).max()
    half_spacing = np.diff(angles).min() / 2
    assert gaps["adaptive"] < 0.02 * half_spacing                          # the ridge's bias only
    if copies > 1:
        assert gaps["fixed"] > 0.5 * half_spacing


def test_ridge_is_relative_to_the_neighbours_spread():
    """A linear map sampled ever more densely: the relative ridge recovers the slope at every density, the
    absolute ridge shrinks it towards the neighbours' mean."""
    slope = 0.5
    goal = np.array([[0.0]])
    for spread in (1e-1, 1e-3):
        outcomes = np.linspace(-spread, 2 * spread, 10)[None, :, None]
        thetas = slope * outcomes
        dists = ANGLE.distance(outcomes[..., 0][..., None], goal[:, None, :])
        relative = lwlr(ANGLE, goal, dists, outcomes, thetas, 1e-3, adaptive=True)[0, 0]
        absolute = lwlr(ANGLE, goal, dists, outcomes, thetas, 1e-3)[0, 0]
        assert abs(relative) < 1e-3 * spread
        if spread < 1e-2:
            assert abs(absolute) > 0.5 * abs(thetas.mean())                # pulled most of the way to the mean


def test_policies_of_another_family_get_no_weight():
    thetas = np.array([[[0.0, 0.0], [0.05, 0.0], [0.0, 0.09], [0.18, 0.0]]])
    weights = family_weights(thetas, 0.1, cut=1.0)
    assert (weights[0, :3] > 0.6).all() and weights[0, 3] == 0.0
    assert (family_weights(thetas, 0.1)[0] > 0).all()                      # the plain Gaussian has no cut


def test_answers_are_convex_combinations_exact_for_a_linear_map():
    """Neighbours mostly on one side of a goal near their edge: the unconstrained fit gives far neighbours
    negative weights (it extrapolates); the non-negative fit drops them and is still exact for a linear map;
    a goal beyond every neighbour gets the nearest one."""
    outcomes = np.array([0.0, 1.0, 2.0, 3.0, 4.0])[None, :, None]
    thetas = np.concatenate([outcomes, 2 * outcomes + 1], axis=2)         # θ linear in the outcome
    design = np.concatenate([np.ones((1, 5, 1)), outcomes], axis=2)
    penalty = np.diag([0.0, 1e-12])
    weights = np.ones((1, 5))
    at_half = design - np.array([0.0, 0.5])                                         # local coordinates of a goal at 0.5
    assert (equivalent_weights(at_half, weights, penalty) < 0).any()
    ell = nonnegative_weights(at_half, weights, penalty)
    assert (ell >= 0).all() and ell.sum() == pytest.approx(1)
    np.testing.assert_allclose(ell[0] @ thetas[0], [0.5, 2.0], atol=1e-9)
    beyond = nonnegative_weights(design + np.array([0.0, 1.0]), weights, penalty)    # a goal at -1
    np.testing.assert_allclose(beyond[0], [1, 0, 0, 0, 0], atol=1e-9)


def placer_and_placing_copies(env, teachers, per_demonstration: int, rng) -> Memory:
    """The placer's demonstrations and, for each, ``per_demonstration`` of mimicry's ε-copies that still place
    (about 4 % of them do, fewer near some demonstrations): the memory mimic:placer builds."""
    placer = next(t for t in teachers if t.name == "placer")
    memory = Memory(env.policy_space.dim, env.outcome_spaces)
    epsilon = sgim.Config().epsilon * env.policy_space.width / 2
    for theta, out in zip(placer.policies, placer.outcomes, strict=True):
        memory.add(theta, out)
        copies = env.policy_space.clip(theta + rng.uniform(-epsilon, epsilon, (300 * per_demonstration, len(theta))))
        placing = [(c, o) for c, o in zip(copies, env.execute_batch(copies), strict=True) if "place" in o]
        assert len(placing) >= per_demonstration
        for copy, out in placing[:per_demonstration]:
            memory.add(copy, out)
    return memory


def test_a_mimicry_copy_is_in_its_demonstrations_family(teachers):
    """An ε-copy sits ε·√(p/3) ≈ 0.108 from its demonstration before clipping (p = 14), about 0.09 after (half
    of the placer's coordinates are at the box's edge): at the default policy width the family cut keeps the
    demonstration in the copy's family; at the earlier width 0.1 it dropped it for about a third."""
    rng = np.random.default_rng(0)
    demonstrations = np.asarray(next(t for t in teachers if t.name == "placer").policies)
    epsilon = sgim.Config().epsilon
    copies = np.clip(demonstrations[:, None] + rng.uniform(-epsilon, epsilon, (len(demonstrations), 50, 14)), -1, 1)
    pairs = np.stack([copies.reshape(-1, 14), np.repeat(demonstrations, 50, axis=0)], axis=1)
    kept = {width: (family_weights(pairs, width, FAMILY_CUT)[:, 1] > 0).mean()
            for width in (sgim.Config().lwlr_policy_width, 0.1)}
    assert kept[sgim.Config().lwlr_policy_width] > 0.99 and kept[0.1] < 0.8


@pytest.mark.parametrize("per_demonstration", [3, 9])
def test_placing_copies_do_not_pull_the_answer_off_the_placers_line(env, teachers, per_demonstration):
    """(The nearest family alone, ``lwlr_families = 1``, as the policy width was chosen with it.) As mimicry's
    placing copies accumulate, the nearest outcome to a goal is often a copy. With the copy's
    demonstration in its family, L⁻¹ still regresses along the placer's line; at the earlier width 0.1 the
    family often dropped it and the goal was answered from copies alone. Over five memories (the placer's
    demonstrations plus 3 or 9 placing copies of each; on 20 such memories the default's mean error was
    0.0005 against 0.0010–0.0011 at 0.1, and 0–3 of the 64 benchmark goals per memory missed by more than a
    tenth of the demonstrations' spacing, against 1–11): the default halves the mean error and misses
    far fewer goals by that much. The rest of its misses are goals whose nearest copies landed far from their
    demonstration's outcome, and the seam goal beyond the last demonstration."""
    goals = np.asarray(env.benchmark()["place"], dtype=float).reshape(-1, 1)
    spacing = 1 / 32                                                       # the demonstrations' normalised spacing
    widths = (sgim.Config().lwlr_policy_width, 0.1)
    errors = ([], [], [])
    models = [sgim.Config(lwlr_policy_width=width, lwlr_families=1) for width in widths] + [sgim.Config()]
    for draw in range(5):
        memory = placer_and_placing_copies(env, teachers, per_demonstration,
                                           np.random.default_rng([per_demonstration, draw]))
        for config, found in zip(models, errors, strict=True):
            policies, _ = infer(memory, "place", goals, config, env.policy_space)
            found.extend(env.outcome_spaces["place"].distance(g, o["place"]) if "place" in o else 1.0
                         for g, o in zip(goals, env.execute_batch(policies), strict=True))
    default, earlier, reaching = (np.array(e) for e in errors)
    assert default.mean() < 0.8 * earlier.mean() and default.mean() <= 0.0008, (default.mean(), earlier.mean())
    assert 3 * (default > spacing / 10).sum() < (earlier > spacing / 10).sum()
    # the family that reaches the goal (the default model) keeps the error as low as the family of the nearest
    assert reaching.mean() <= 0.0008 and (reaching > spacing / 10).sum() <= (default > spacing / 10).sum() + 2


def test_placing_error_does_not_rise_from_3000_to_8000_movements(env, teachers):
    """Three seeds of the two conditions whose placing error used to rise (mimic:placer 0.0068 → 0.0086,
    SGIM-ACTS 0.0028 → 0.0068 on seeds 0–5): the mean placing error at 8000 movements is within the
    protocol's tolerance (1.1 ×) of its value at 3000, and no benchmark goal misses placing."""
    experiment = Experiment(seeds=(0, 1, 2))
    names = [t.name for t in teachers]
    for condition in ("mimic:placer", "sgim-acts"):
        errors = {3000: [], 8000: []}
        for seed in experiment.seeds:
            learner = sgim.SGIMACTS(env, teachers, experiment.config(experiment.strategies(condition, names)),
                                    seed=experiment.seed_sequence(condition, seed))
            for movements in errors:
                learner.run(movements - learner.movements)
                errors[movements].append(sgim.evaluate(learner, env)["place"])
            policies, _ = learner.policy.infer("place", env.benchmark()["place"])
            assert all("place" in out for out in env.execute_batch(policies))
        # within 1.1 × or 0.0001 (the mean over 64 goals of a 0.02 rad miss at one): at this level (SGIM-ACTS
        # and mimic:placer place within 0.0005) one goal's wobble is more than the 10 %
        assert np.mean(errors[8000]) <= 1.1 * np.mean(errors[3000]) + 1e-4, (condition, errors)


@pytest.mark.parametrize("goals", [1, 6])
def test_collapsing_copies_keeps_what_np_unique_keeps(goals):
    """One goal (a set lookup per neighbour) or a batch (every pair compared at once): the first k pairwise
    different outcomes, nearest first, as ``np.unique(..., axis=0, return_index=True)`` finds them."""
    rng = np.random.default_rng(goals)
    for _ in range(200):
        width, dim, k = int(rng.integers(1, 70)), int(rng.integers(1, 4)), int(rng.integers(1, 12))
        outcomes = rng.normal(size=(8, dim))[rng.integers(0, 8, size=(goals, width))]
        ids = np.where(rng.random((goals, width)) < 0.1, -1, rng.integers(0, 100, (goals, width)))
        dists = np.where(ids < 0, np.inf, np.sort(rng.random((goals, width)), axis=1))
        d, i, o, found = collapse_duplicates(dists, ids, outcomes, k)
        for row in range(goals):
            valid = np.flatnonzero(ids[row] >= 0)
            keep = valid[np.sort(np.unique(outcomes[row, valid], axis=0, return_index=True)[1])][:k] \
                if len(valid) else valid
            assert found[row] == len(keep)
            np.testing.assert_array_equal(i[row, :len(keep)], ids[row, keep])
            np.testing.assert_array_equal(d[row, :len(keep)], dists[row, keep])
            np.testing.assert_array_equal(o[row, :len(keep)], outcomes[row, keep])
            assert (i[row, len(keep):] == -1).all()


PLACING_MISSES = json.loads(Path(__file__).with_name("placing_misses.json").read_text())["cases"]


@pytest.mark.parametrize("case", PLACING_MISSES, ids=lambda case: f"seed-{case['seed']}")
def test_no_goal_misses_placing_where_blended_mimicry_copies_leave_the_placing_set(env, teachers, case):
    """Issue 26, item 9. Before the policy families of docs/decisions/engine.md, the inverse model answered
    these goals (mimic:placer seed 501 at 7000 movements, goal 59, 2.749 rad; seed 425 at 6000, goal 63, π) with
    a convex blend of placing ε-copies near the speed limit whose own final speed is above v_max = 0.01 (seed
    501: copies at −0.0047, −0.0085, 0.0057 blended to −0.0106): it did not place. The memory here is the 40
    placing movements nearest the goal in that run's memory (tests/placing_misses.json): the inverse model
    before the families still misses on it (checked with that code), the families model must place, close."""
    memory = {"thetas": np.array(case["thetas"]), "throw_points": np.zeros((0, 2)),
              "throw_ids": np.zeros(0, dtype=np.int64), "place_points": np.array(case["place"])[:, None],
              "place_ids": np.arange(len(case["place"]), dtype=np.int64)}
    experiment = Experiment(seeds=(case["seed"],))
    config = experiment.config(experiment.strategies("mimic:placer", [t.name for t in teachers]))
    learner = sgim.SGIMACTS(env, teachers, config, seed=0)
    learner.memory.restore(memory, {"spaces": ["throw", "place"]})
    goal = np.array(case["goal"])
    policy, _ = learner.policy.infer("place", goal[None, :])
    out = env.execute(policy[0])
    assert "place" in out, case["seed"]
    assert env.outcome_spaces["place"].distance(goal, out["place"]) < 0.002   # a miss scores 1, the mean 0.0004


@pytest.mark.parametrize(("seed", "movements"), [(501, 7000), (425, 6000)])
def test_the_runs_that_missed_placing_now_place_every_goal(env, teachers, seed, movements):
    """The two runs of seeds 40–529 in which a placing goal was missed (item 9): with the families, no benchmark
    goal misses placing at the point where one did."""
    experiment = Experiment(seeds=(seed,))
    names = [t.name for t in teachers]
    learner = sgim.SGIMACTS(env, teachers, experiment.config(experiment.strategies("mimic:placer", names)),
                            seed=experiment.seed_sequence("mimic:placer", seed))
    learner.run(movements)
    policies, _ = learner.policy.infer("place", env.benchmark()["place"])
    missed = [i for i, out in enumerate(env.execute_batch(policies)) if "place" not in out]
    assert missed == []


@pytest.mark.xfail(strict=True, reason="a known limitation (issue 26, item 9): the chosen family's convex blend can "
                                       "leave the thin placing set, and no rule the learner can apply tells those "
                                       "blends apart (docs/decisions/armtoolstoys.md, 'Where item 9 stands')")
def test_no_goal_misses_placing_when_the_best_reaching_family_blends_outside_the_placing_set(env, teachers):
    """mimic:placer seed 477 (found after the families, seeds 470–529): at 7000 movements benchmark goal 29
    (−0.196 rad) is missed with ``lwlr_families`` 2, 3 or 4 and placed with 1 or 5 on the same memory: another
    family reaches the goal better in outcome space, and its blend does not place."""
    experiment = Experiment(seeds=(477,))
    names = [t.name for t in teachers]
    learner = sgim.SGIMACTS(env, teachers, experiment.config(experiment.strategies("mimic:placer", names)),
                            seed=experiment.seed_sequence("mimic:placer", 477))
    learner.run(7000)
    policies, _ = learner.policy.infer("place", env.benchmark()["place"])
    assert [i for i, out in enumerate(env.execute_batch(policies)) if "place" not in out] == []


def test_a_wide_batch_finds_the_first_distinct_outcomes_as_one_goal_does():
    """A batch is collapsed by one sort of all its rows: the same neighbours, row by row, as the one-goal path (a
    set of each outcome's bytes), copies and ±0 included."""
    rng = np.random.default_rng(3)
    for _ in range(80):
        width, dim, k = int(rng.integers(1, 300)), int(rng.integers(1, 4)), int(rng.integers(1, 40))
        pool = np.concatenate([rng.normal(size=(6, dim)), np.zeros((1, dim)), -np.zeros((1, dim))])
        outcomes = pool[rng.integers(0, len(pool), size=(7, width))]
        ids = np.where(rng.random((7, width)) < 0.1, -1, rng.integers(0, 1000, (7, width)))
        dists = np.where(ids < 0, np.inf, np.sort(rng.random((7, width)), axis=1))
        batch = collapse_duplicates(dists, ids, outcomes, k)
        for row in range(7):
            one = collapse_duplicates(dists[row:row + 1], ids[row:row + 1], outcomes[row:row + 1], k)
            for part, whole in zip(one, batch, strict=True):
                np.testing.assert_array_equal(part[0], whole[row])


def test_goals_without_a_stored_outcome_get_the_zero_policy_beside_known_ones(env, teachers):
    """The families' one batch of regressions: goals with no neighbour (ids −1) take no row in it, alone or
    beside goals that have neighbours, and the known goals' answers do not depend on them."""
    memory = placer_memory(env, teachers, copies=2)
    config = sgim.Config()
    known = np.array([[0.3], [-1.0]])
    dists, ids, outcomes = distinct_nearest(memory, "place", known, 30)
    thetas = memory.thetas.view()[np.maximum(ids, 0)]
    space = env.outcome_spaces["place"]
    alone = lwlr_by_reach(space, known, dists, outcomes, thetas, config)
    missing = (np.full((1, 30), np.inf), np.zeros((1, 30, 1)), np.zeros((1, 30, 14)))
    mixed = lwlr_by_reach(space, np.array([[0.3], [2.0], [-1.0]]), np.concatenate([dists[:1], missing[0], dists[1:]]),
                          np.concatenate([outcomes[:1], missing[1], outcomes[1:]]),
                          np.concatenate([thetas[:1], missing[2], thetas[1:]]), config)
    np.testing.assert_array_equal(mixed[[0, 2]], alone)
    assert (mixed[1] == 0).all() and (alone != 0).any()
    none = lwlr_by_reach(space, np.array([[2.0]]), *missing, config)
    assert (none == 0).all()
