"""The published IMGEP as a policy level (``policy_level = "imgep"``): databases, decisions, module choice, records."""

import numpy as np
import pytest

import sgim
from sgim.envs import ArmToolsToys
from sgim.imgep import ModuleDatabases
from sgim.policy.memory import Memory
from sgim.space_choice import SpaceChoice


@pytest.fixture(scope="module")
def tools():
    return ArmToolsToys()


def imgep(strategies=("autonomous",), **values) -> sgim.Config:
    return sgim.Config(strategies=list(strategies), policy_level="imgep", inverse_model="nn", **values)


def run(env, config, movements, seed=0):
    return sgim.SGIMACTS(env, [], config, seed=seed).run(movements)


@pytest.fixture(scope="module")
def active(tools):
    """Active model babbling, 3000 movements."""
    return run(tools, imgep(space_choice="proportional"), 3000)


class Trajectories:
    """θ ∈ [-1, 1]^8, 4 blocks of 2 weights; 'hand' (x, y) × 4 samples is θ, 'box' moves at sample 2 when θ₀ > 0.5."""

    policy_space = sgim.Box(-np.ones(8), np.ones(8))
    outcome_spaces = {"hand": sgim.OutcomeSpace(-np.ones(8), np.ones(8)),
                      "box": sgim.OutcomeSpace(-np.ones(8), np.ones(8))}
    trajectory_samples = 4

    def execute(self, theta):
        box = np.zeros(8)
        if theta[0] > 0.5:
            box[4::2] = theta[0] - 0.5
        return {"hand": np.array(theta, dtype=float), "box": box}

    def benchmark(self):
        return {"hand": np.zeros((1, 8)), "box": np.zeros((1, 8))}


def test_a_modules_database_holds_exactly_the_movements_that_moved_its_object(active):
    databases = active.imgep.databases
    memory = active.memory
    for name in ("hand", "stick1", "stick2", "magnet1", "cat", "static1"):
        points = memory.index[name].points.view()
        moved = np.any(points[:, :2 if name != "hand" else 3] != points[:, -(2 if name != "hand" else 3):], axis=1)
        kept = databases.index[name]
        np.testing.assert_array_equal(kept.ids.view(), memory.index[name].ids.view()[moved])
        np.testing.assert_array_equal(kept.points(), points[moved])
    assert len(databases.index["static1"]) == 0 and len(databases.index["cat"]) == len(memory)
    assert 0 < len(databases.index["stick1"]) + len(databases.index["stick2"]) < len(memory)


@pytest.mark.parametrize(("first_move", "start"), [(1, 0), (2, 2), (4, 4), (None, 0)])
def test_the_noise_starts_at_the_block_where_the_stored_object_first_moved(first_move, start):
    space = sgim.OutcomeSpace(-np.ones(10), np.ones(10))
    databases = ModuleDatabases(Memory(20, {"toy": space}), {"toy": space}, 5, threshold=0.01)
    x = np.zeros(5)
    x[1:] += 0.005                                    # below the threshold: not a movement
    if first_move is not None:
        x[first_move:] += 0.3
    outcome = np.stack([x, np.full(5, 0.7)], axis=1).reshape(-1)      # sample-major (x, y) × 5
    assert databases.noise_start("toy", outcome) == start


def test_an_exploration_copies_the_weights_before_the_move_and_perturbs_the_rest():
    env = Trajectories()
    learner = sgim.SGIMACTS(env, [], sgim.Config(strategies=["autonomous"], policy_level="imgep",
                                                 space_choice="random", imgep_bootstrap=0), seed=0)
    stored = np.array([0.9, 0.2, 0.1, -0.3, 0.4, 0.0, -0.5, 0.6])    # the box moves at sample 2 (block 2)
    learner.imgep._move(stored)
    perturbed = np.array([learner.imgep._perturbed("box", 0, env.execute(stored)["box"]) for _ in range(200)])
    np.testing.assert_array_equal(perturbed[:, :4], np.broadcast_to(stored[:4], (200, 4)))
    spread = (perturbed[:, 4:] - stored[4:]).std(axis=0)
    assert np.all((spread > 0.04) & (spread < 0.06))  # σ = 0.05 of the half-width (1)
    everything = sgim.SGIMACTS(env, [], learner.config.replace(imgep_noise_on="all"), seed=0)
    everything.imgep._move(stored)
    assert not np.any(everything.imgep._perturbed("box", 0, env.execute(stored)["box"]) == stored)
    assert everything.imgep.databases.index["box"].ids.view().tolist() == [0]   # it moved the box: stored


def per_goal_or_one(per_goal):
    return per_goal or 1


def test_decisions_spend_the_published_movements(tools):
    cases = {("random", "proportional"): None, ("autonomous", "proportional"): 5, ("autonomous", "random"): 4,
             ("autonomous", "flat"): 1}
    for (strategy, rule), per_goal in cases.items():
        learner = run(tools, imgep([strategy], space_choice=rule), 600)
        history = learner.history
        spent = np.diff(np.concatenate([[0], history["movements"]]))
        assert learner.movements == 600 and 600 - per_goal_or_one(per_goal) < history["movements"].iloc[-1] <= 600
        assert np.all(spent[:10] == 1) and np.all(history["strategy"].iloc[:10] == "random")      # bootstrap
        random = history["strategy"] == "random"
        assert np.all(spent[random.to_numpy()] == 1) and (history.loc[random, "outcome_space"] == "").all()
        if per_goal is None:
            assert random.all()
            continue
        later = history.iloc[10:]
        share, spread = (later["strategy"] == "random").mean(), 3 * np.sqrt(0.1 * 0.9 / len(later))
        assert abs(share - 0.1) < spread                                                # 10 % random decisions
        assert np.all(spent[~random.to_numpy()] == per_goal)      # (a decision cut by the budget is not recorded yet)


def test_the_exploitation_executes_the_nearest_theta_and_alone_updates_the_interest(active):
    history = active.history
    goals = history[history["strategy"] == "autonomous"]
    level = active.strategy_level
    for name, count in goals["outcome_space"].value_counts().items():
        assert level.goals[name].n == count               # one progress per goal: its exploitation's
    thetas = active.memory.thetas.view()
    for _, row in goals[goals["gamma1"] < 1].tail(30).iterrows():       # (an empty database: a random θ)
        last = int(row["movements"]) - 1                  # the exploitation is the decision's last movement
        explored = thetas[last - 4: last]
        before = thetas[:last - 4]
        assert any(np.array_equal(thetas[last], t) for t in np.concatenate([before, explored]))
    assert goals["progress"].notna().all() and np.isfinite(goals["gamma2"]).all()
    assert (goals["gamma2"] <= goals["gamma1"]).all()


def test_random_model_babbling_has_no_exploitation_and_records_no_progress(tools):
    history = run(tools, imgep(space_choice="random"), 400).history
    assert history["progress"].isna().all()
    assert history.loc[history.strategy == "autonomous", "gamma1"].between(0, 1).all()


def test_proportional_choice_draws_in_proportion_to_interest_with_a_uniform_share():
    spaces = {name: sgim.OutcomeSpace([-1], [1]) for name in "abc"}
    level = SpaceChoice(spaces, sgim.Config(space_choice="proportional", space_epsilon=0.2))
    level.average.update({"a": 0.0, "b": -1.0, "c": 3.0})            # interest |EMA|: 0, 1, 3
    rng = np.random.default_rng(0)
    drawn = [level.choose(rng).space for _ in range(20000)]
    shares = {name: drawn.count(name) / len(drawn) for name in "abc"}
    expected = {"a": 0.2 / 3, "b": 0.2 / 3 + 0.8 / 4, "c": 0.2 / 3 + 0.8 * 3 / 4}
    for name in "abc":
        assert shares[name] == pytest.approx(expected[name], abs=0.012)
    level.average.update(dict.fromkeys("abc", 0.0))
    drawn = [level.choose(rng).space for _ in range(3000)]
    assert all(0.3 < drawn.count(name) / 3000 < 0.37 for name in "abc")   # every interest 0: uniform


def test_progress_compares_with_the_nearest_of_the_last_window_goals():
    spaces = {"a": sgim.OutcomeSpace([-1], [1])}
    level = SpaceChoice(spaces, sgim.Config(space_choice="proportional", space_progress_window=2))
    level.update("a", np.array([0.0]), np.array([0.9]))     # the nearest goal, but out of the window below
    level.update("a", np.array([0.8]), np.array([0.8]))
    level.update("a", np.array([-0.8]), np.array([-0.8]))
    assert level.update("a", np.array([0.1]), np.array([0.1])) == pytest.approx((0.7 - 0.0) / 1)


def test_a_decision_cut_by_the_budget_goes_on_so_runs_split_anywhere_are_identical(tools):
    config = imgep(space_choice="proportional")
    whole = run(tools, config, 700, seed=4)
    split = sgim.SGIMACTS(tools, [], config, seed=4)
    for n in (13, 101, 3, 583):
        split.run(n)
    assert split.history.equals(whole.history)
    np.testing.assert_array_equal(split.memory.thetas.view(), whole.memory.thetas.view())


def test_a_checkpoint_in_the_middle_of_a_decision_resumes_exactly(tools):
    config = imgep(space_choice="proportional")
    first = run(tools, config, 503, seed=2)
    assert first.imgep.pending is not None                # 503 stops inside a decision
    arrays, meta = first.state()
    resumed = sgim.SGIMACTS(tools, [], config, seed=99).restore(arrays, meta)
    resumed.run(400)
    first.run(400)
    assert resumed.history.equals(first.history)
    for name in ("hand", "stick2", "cat"):
        np.testing.assert_array_equal(resumed.imgep.databases.index[name].ids.view(),
                                      first.imgep.databases.index[name].ids.view())


def test_the_same_seed_gives_the_same_records_and_another_seed_others(tools):
    config = imgep(space_choice="random")
    a, b, c = run(tools, config, 300, seed=1), run(tools, config, 300, seed=1), run(tools, config, 300, seed=2)
    assert a.history.equals(b.history) and not a.history.equals(c.history)


def test_imgep_refuses_what_it_does_not_know_in_one_line(env):
    with pytest.raises(sgim.ConfigError, match="no teachers"):
        sgim.Config(strategies=["autonomous", "mimic:placer"], policy_level="imgep", space_choice="random")
    with pytest.raises(sgim.ConfigError, match="'interest' is SGIM-ACTS's"):
        sgim.Config(strategies=["autonomous"], policy_level="imgep")
    with pytest.raises(sgim.ConfigError, match="policy_level"):
        sgim.Config(policy_level="explauto")
    with pytest.raises(ValueError, match="trajectory_samples"):
        sgim.SGIMACTS(env, [], sgim.Config(strategies=["autonomous"], policy_level="imgep", space_choice="random"))
    learner = sgim.SGIMACTS(env, [], sgim.Config(strategies=["autonomous"], policy_level="imgep",
                                                 space_choice="proportional", imgep_noise_on="all"), seed=0)
    learner.run(300)                                     # BallArm: every produced outcome is in the database
    assert len(learner.imgep.databases.index["throw"]) == 300
    assert sgim.evaluate(learner)["mean"] < 1


def test_the_scan_finds_the_exact_nearest_and_reads_only_the_dimensions_that_vary():
    from sgim.imgep.nearest import NearestIndex

    rng = np.random.default_rng(3)
    points = np.tile(rng.uniform(-1, 1, 12), (400, 1))
    points[:, :3] += rng.normal(0, 0.3, (400, 3))                    # three dimensions vary from the start
    points[250:, 7] += 0.5                                            # one more from point 250 on
    points[300:310] = points[290]                                     # exact copies
    index = NearestIndex(12)
    goals = np.concatenate([rng.uniform(-3, 3, (200, 12)), points[[5, 290, 399]]])
    for n, (point, movement) in enumerate(zip(points, range(1000, 1400), strict=True), start=1):
        index.add(point, movement)
        if n in (1, 100, 249, 260, 400):
            for goal in goals:
                exact = np.linalg.norm(points[:n] - goal, axis=1)
                distance, row = index.nearest(goal)
                assert row == int(np.argmin(exact)) and distance == pytest.approx(exact.min(), rel=1e-12)
    assert index.varying.tolist() == [True] * 3 + [False] * 4 + [True] + [False] * 4
    np.testing.assert_array_equal(index.points(), points)
    assert index.nearest(points[305])[1] == 290                      # the earliest of the copies
    together = [index.nearest_among(goal, rows) for goal, rows in zip(goals, index.candidates(goals), strict=True)]
    assert together == [index.nearest(goal) for goal in goals]      # a block of goals: the same answers


def test_flat_goal_babbling_in_blocks_gives_what_one_decision_at_a_time_gives(tools, monkeypatch):
    import sgim.imgep.decision as decision

    config = imgep(space_choice="flat")
    blocks = run(tools, config, 900, seed=5)
    monkeypatch.setattr(decision, "FLAT_BLOCK", 1)
    one = run(tools, config, 900, seed=5)
    assert blocks.history.equals(one.history)
    np.testing.assert_array_equal(blocks.memory.thetas.view(), one.memory.thetas.view())


def test_noise_from_the_move_explores_the_sticks_far_more_than_noise_on_all_of_theta(tools):
    """The reference's direction on short runs (the issue's table at 10⁵ movements: random model babbling 3608 /
    3882 stick cells with SSPM, 391 / 365 with the noise on all of θ). Measured at 5000 movements on seeds 0–3:
    SSPM 157–554 stick cells (both sticks), noise on all of θ 35–62; here 4000 movements, two seeds each."""
    def stick_cells(noise: str, seed: int) -> int:
        learner = run(tools, imgep(space_choice="random", imgep_noise_on=noise), 4000, seed=seed)
        shares = sgim.exploration.explored(learner)
        return round((shares["stick1"] + shares["stick2"]) * 10_000)

    moved = [stick_cells("moved", seed) for seed in (0, 1)]
    everywhere = [stick_cells("all", seed) for seed in (0, 1)]
    assert min(moved) > 2 * max(everywhere), (moved, everywhere)
