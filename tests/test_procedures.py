"""Sequences and procedures in the learner (SGIM-PB): what a sequence's outcome is, how L⁻¹ answers over sequences,
how a procedure is executed, that a procedural teacher's decomposition is used as given, the budget in primitives,
the records, checkpoints, and the errors of strategies the learner cannot run."""

import hashlib

import numpy as np
import pytest

import sgim
from sgim.config import ConfigError
from sgim.environment import CheckedEnvironment, ContractError, UnsafePolicyError
from sgim.envs import PenJoysticks
from sgim.envs import pen_joysticks_world as world
from sgim.policy.memory import Memory
from sgim.policy.sequences import SequenceLevel, SequenceMemory
from sgim.teacher import NoDemonstration, Procedure, check_demonstration, check_procedure
from sgim.teachers import pen_joysticks_teachers


@pytest.fixture(scope="module")
def env():
    return PenJoysticks()


@pytest.fixture(scope="module")
def teachers(env):
    return pen_joysticks_teachers(env)


class Recording:
    """PenJoysticks, remembering every sequence the learner sends."""

    def __init__(self, env):
        self.env, self.sent = env, []
        self.policy_space, self.outcome_spaces, self.max_length = env.policy_space, env.outcome_spaces, env.max_length

    def execute(self, theta):
        return self.env.execute(theta)

    def execute_sequence(self, thetas):
        self.sent.append(np.array(thetas))
        return self.env.execute_sequence(thetas)

    def benchmark(self):
        return self.env.benchmark()


class Fixed:
    """A procedural teacher who always gives the same decomposition."""

    name = "fixed"

    def __init__(self, procedure):
        self.procedure = procedure

    def decompose(self, space, goal, rng):
        return self.procedure


def fingerprint(learner) -> str:
    digest = hashlib.sha256()
    for column in learner.history.columns:
        digest.update(learner.history[column].astype(str).str.cat(sep="|").encode())
    digest.update(learner.memory.thetas.view().tobytes())
    return digest.hexdigest()


def test_a_stored_sequence_produced_what_its_primitives_give_one_after_another_from_each_end_posture(env):
    learner = sgim.SGIMACTS(env, [], sgim.Config(strategies=["random"]), seed=1).run(300)
    memory = learner.memory
    assert isinstance(memory, SequenceMemory) and set(memory.lengths.view().tolist()) == {1, 2, 3, 4}
    stored = {name: dict(zip(index.ids.view().tolist(), index.points.view(), strict=True))
              for name, index in memory.index.items()}
    for movement in range(len(memory)):
        state = env.initial_state()
        for theta in memory.sequence(movement):          # each primitive starts where the previous one ended
            state = env.step(state, theta)
        folded = env.outcomes(state)
        assert {name for name in stored if movement in stored[name]} == set(folded)
        for name, value in folded.items():
            np.testing.assert_array_equal(stored[name][movement], value)
    assert learner.movements == 300 == memory.spent.view()[-1] == memory.lengths.view().sum()


def test_run_spends_exactly_n_primitives_whatever_the_sequences_lengths(env, teachers):
    learner = sgim.SGIMACTS(env, teachers, seed=0)
    learner.run(137)
    assert learner.movements == 137 == int(learner.memory.lengths.view().sum())
    assert learner.history["movements"].iloc[-1] == 137


def test_l_inverse_regresses_among_the_sequences_of_the_length_whose_nearest_solution_costs_least(env):
    memory = SequenceMemory(9, env.outcome_spaces, 4)
    checked = CheckedEnvironment(env)
    level = SequenceLevel(checked, memory, sgim.Config(), np.random.default_rng(0))
    rng = np.random.default_rng(0)
    ones = env.policy_space.sample(rng, 200)
    for theta in ones:
        memory.add(theta[None], env.execute(theta))
    twos = [env.policy_space.sample(rng, 2) for _ in range(200)]
    for sequence in twos:
        memory.add(sequence, env.execute_sequence(sequence))
    goals = env.outcome_spaces["tip"].sample(rng, 40)
    found, known = level.infer("tip", goals)
    assert known.all()
    penalty = sgim.Config().length_penalty
    for goal, sequence in zip(goals, found, strict=True):
        d1 = memory.by_length[1]["tip"].nearest(goal[None], 1)[0][0, 0]
        d2 = memory.by_length[2]["tip"].nearest(goal[None], 1)[0][0, 0]
        assert len(sequence) == (1 if d1 <= d2 * penalty else 2)
        # the answer is L⁻¹ of the memory of that length alone: a convex combination of its stored sequences
        alone = Memory(9 * len(sequence), env.outcome_spaces)
        for stored in (ones[:, None, :] if len(sequence) == 1 else twos):
            alone.add(np.reshape(stored, -1), env.execute_sequence(np.reshape(stored, (-1, 9))))
        expected, _ = sgim.policy.inverse.infer(alone, "tip", goal[None], sgim.Config(), level.boxes[len(sequence)])
        np.testing.assert_allclose(sequence.reshape(-1), expected[0], atol=1e-12)
    assert level.lengths("game", goals, bound=1)[1].sum() == 0     # one primitive never reaches the game: unknown
    _, short = level.lengths("tip", goals, bound=1)
    assert short.all() and (level.lengths("tip", goals, bound=1)[0] == 1).all()


def test_a_procedural_teachers_decomposition_is_executed_as_given_by_concatenating_the_inverse_models_answers(env):
    recording = Recording(env)
    procedure = Procedure("j1", np.array([0.6, 0.8]), "pen", np.array([0.1, 0.3]))
    learner = sgim.SGIMACTS(recording, [Fixed(procedure)], sgim.Config(strategies=["procedure:fixed"]), seed=0)
    rng = np.random.default_rng(3)
    for sequence in [env.policy_space.sample(rng, int(n)) for n in rng.integers(1, 4, size=400)]:
        learner.memory.add(sequence, env.execute_sequence(sequence))    # a memory of sequences of lengths 1–3
    first, known_a = learner.policy.infer("j1", procedure.goal_a[None], bound=3)
    second, known_b = learner.policy.infer("pen", procedure.goal_b[None], bound=4 - len(first[0]))
    assert known_a[0] and known_b[0]
    learner.episode()
    executed = recording.sent[0]
    np.testing.assert_array_equal(executed, np.concatenate([first[0], second[0]])[: learner.config.nb_actions])
    stored = learner.procedures.memory
    assert stored.count("tip") >= 1
    row = stored.procedure("tip", 0)                                            # the first execution, as given
    assert row.pair == ("j1", "pen") and np.array_equal(row.goal_a, procedure.goal_a) and \
        np.array_equal(row.goal_b, procedure.goal_b)
    record = learner.history.iloc[0]
    assert record["strategy"] == "procedure:fixed" and record["request"] == "answered"
    assert sum(len(s) for s in recording.sent) == learner.config.nb_actions == learner.movements


def test_autonomous_procedures_record_the_pair_that_came_nearest_and_store_what_procedures_reached(env):
    learner = sgim.SGIMACTS(env, [], sgim.Config(strategies=["autonomous", "autonomous-procedures"]), seed=2)
    learner.run(2000)
    history = learner.history
    assert learner.condition == "im-pb"
    procedural = history["strategy"] == "autonomous-procedures"
    paired = history["procedure_a"] != ""
    assert paired.any() and not (paired & ~procedural).any()        # only procedural episodes execute procedures
    assert (history.loc[paired, "length"] >= 2).all()
    names = set(env.outcome_spaces)
    assert set(history.loc[paired, "procedure_a"]) <= names and set(history.loc[paired, "procedure_b"]) <= names
    memory = learner.procedures.memory
    assert sum(memory.count(name) for name in names) > 0
    for name in names:                                               # P⁻¹ answers with a stored procedure
        if memory.count(name):
            p = memory.nearest(name, env.outcome_spaces[name].sample(np.random.default_rng(0)))
            assert p.space_a in names and p.goal_a.shape == (env.outcome_spaces[p.space_a].dim,)


def test_a_single_primitive_environment_keeps_the_records_and_memory_it_had():
    env = sgim.envs.BallArm()
    learner = sgim.SGIMACTS(env, sgim.teachers.paper_teachers(env), seed=0).run(200)
    assert type(learner.memory) is Memory and not learner.sequences and learner.procedures is None
    assert "length" not in learner.history.columns and learner.history.columns[-1] == "dropped"
    assert learner.infer("throw", np.array([1.0, 1.0])).shape == (14,)


def test_a_single_primitive_learner_on_a_sequence_environment_executes_one_primitive_at_a_time(env, teachers):
    recording = Recording(env)
    learner = sgim.SGIMACTS(recording, teachers, sgim.Config(max_length=1), seed=0).run(300)
    assert learner.condition == "sgim-acts"               # with max_length 1 the procedural teachers are not asked
    assert {len(s) for s in recording.sent} == {1} and set(learner.history["length"]) <= {0, 1}
    assert (learner.history["procedure_a"] == "").all()


def test_the_same_seed_gives_the_same_run_and_a_restored_checkpoint_continues_it_exactly(env, teachers):
    config = sgim.Config(strategies=["autonomous", "autonomous-procedures", "mimic:j1_user", "procedure:game_expert"])
    whole = sgim.SGIMACTS(env, teachers, config, seed=5).run(600)
    again = sgim.SGIMACTS(env, teachers, config, seed=5).run(600)
    assert fingerprint(whole) == fingerprint(again)
    first = sgim.SGIMACTS(env, teachers, config, seed=5).run(300)
    arrays, meta = first.state()
    resumed = sgim.SGIMACTS(env, teachers, config, seed=5).restore(arrays, meta).run(300)
    assert fingerprint(resumed) == fingerprint(whole)
    for name in env.outcome_spaces:
        np.testing.assert_array_equal(resumed.procedures.memory.index[name].points.view(),
                                      whole.procedures.memory.index[name].points.view())


@pytest.mark.parametrize(("strategies", "config", "message"), [
    (["autonomous-procedures"], {}, "needs sequences of at least 2 primitives"),
    (["autonomous", "procedure:game_expert"], {"max_length": 1}, "needs sequences of at least 2 primitives"),
    (["mimic:game_expert"], {}, "procedure:game_expert: game_expert is a procedural teacher"),
    (["procedure:pen_user"], {}, "mimic:pen_user or emulate:pen_user: pen_user is a teacher who demonstrates"),
    (["autonomous"], {"max_length": 5}, "at most environment PenJoysticks's max_length \\(4\\)"),
])
def test_a_strategy_the_learner_cannot_run_is_one_clear_error(env, teachers, strategies, config, message):
    target = sgim.envs.BallArm() if strategies == ["autonomous-procedures"] else env
    with pytest.raises(ConfigError, match=message):
        sgim.SGIMACTS(target, teachers if target is env else [], sgim.Config(strategies=strategies, **config))


def test_answers_are_checked_procedures_and_sequences_alike(env):
    spaces = env.outcome_spaces
    assert check_procedure("t", None, spaces) == NoDemonstration("declined")
    with pytest.raises(ValueError, match="space_b 'hand' is not an outcome type"):
        check_procedure("t", Procedure("pen", np.zeros(2), "hand", np.zeros(2)), spaces)
    with pytest.raises(ValueError, match="goal_a must be finite numbers of shape \\(2,\\)"):
        check_procedure("t", Procedure("pen", np.array([np.nan, 0.0]), "j1", np.zeros(2)), spaces)
    with pytest.raises(ValueError, match=r"decompose must return a sgim\.Procedure"):
        check_procedure("t", (1, 2), spaces)
    demo = sgim.Demonstration(np.zeros((2, 9)), "tip", np.zeros(2), np.zeros((2, 9)))
    assert check_demonstration("t", demo, env.policy_space, spaces, max_length=4).policy.shape == (2, 9)
    with pytest.raises(ValueError, match="policy must be finite numbers of shape"):
        check_demonstration("t", demo, env.policy_space, spaces, max_length=1)
    too_long = sgim.Demonstration(np.zeros((5, 9)), "tip", np.zeros(2), np.zeros((5, 9)))
    with pytest.raises(ValueError, match="policy must be finite numbers of shape"):
        check_demonstration("t", too_long, env.policy_space, spaces, max_length=4)


def test_a_procedural_teacher_who_declines_leaves_the_episode_to_the_learner(env):
    class Declining:
        name = "declining"

        def decompose(self, space, goal, rng):
            return None

    learner = sgim.SGIMACTS(env, [Declining()], sgim.Config(strategies=["procedure:declining"]), seed=0).run(50)
    assert set(learner.history["request"]) == {"declined"} and learner.movements == 50


class Steps:
    """A sequence environment with only execute_sequence: a point on a line, each primitive adds θ/4."""

    policy_space = sgim.Box([-1.0], [1.0])
    outcome_spaces = {"x": sgim.OutcomeSpace([-1.0], [1.0])}
    max_length = 3

    def execute(self, theta):
        return self.execute_sequence(np.asarray(theta)[None])

    def execute_sequence(self, thetas):
        return {"x": np.array([float(np.sum(thetas)) / 4])}


def test_an_environment_with_execute_sequence_alone_is_looped_and_every_sequence_is_checked():
    learner = sgim.SGIMACTS(Steps(), [], sgim.Config(strategies=["autonomous", "autonomous-procedures"]), seed=0)
    learner.run(1000)
    assert learner.movements == 1000 and learner.memory.lengths.view().max() > 1
    # x = 0.5 needs two primitives at least (each moves the point by a quarter at most)
    assert sgim.evaluate(learner, Steps(), {"x": np.array([[0.5]])})["x"] < 0.01
    checked = CheckedEnvironment(Steps())
    with pytest.raises(UnsafePolicyError, match="outside its policy box"):
        checked.execute_sequences([np.zeros((1, 1)), np.full((2, 1), 2.0)])

    class Broken(Steps):
        execute_sequence = None

    with pytest.raises(ContractError, match="declares max_length = 3 but has no execute_sequence"):
        CheckedEnvironment(Broken())


def test_the_grasp_distance_makes_the_game_rare_for_random_sequences(env):
    """The design needs ``game`` rare without a decomposition (docs/decisions/procedures.md measures 0.2 %)."""
    rng = np.random.default_rng(0)
    sequences = [env.policy_space.sample(rng, int(n)) for n in rng.integers(1, 5, size=20_000)]
    share = np.mean(["game" in out for out in env.execute_sequences(sequences)])
    assert world.GRASP_DISTANCE == 0.02 and 0.0 < share < 0.005
