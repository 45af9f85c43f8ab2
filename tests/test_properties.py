"""Invariants of the learner over random configurations and random environments.

Whatever the configuration and the environment (outcome types of several sizes, periodic or not, produced
only sometimes, sometimes NaN), memory never holds a non-finite value, interests stay finite, and mode 2's
probabilities are finite, non-negative and sum to 1.
"""

import warnings

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sgim
from mode_two import probabilities


class RandomEnv:
    """Outcome type i is produced when sin(3 θ·v_i) > -0.5; type 0 is NaN when θ₀ > 0.8."""

    def __init__(self, p, dims, periodic, seed):
        rng = np.random.default_rng(seed)
        self.policy_space = sgim.Box(-np.ones(p), np.ones(p))
        self.outcome_spaces = {f"o{i}": sgim.OutcomeSpace(-np.ones(d), np.ones(d), periodic=per)
                               for i, (d, per) in enumerate(zip(dims, periodic, strict=True))}
        self.maps = [rng.normal(size=(d, p)) for d in dims]
        self.gates = [rng.normal(size=p) for _ in dims]

    def produced(self, theta):
        return [np.sin(3 * theta @ g) > -0.5 for g in self.gates]

    def execute(self, theta):
        out = {}
        for i, (m, on) in enumerate(zip(self.maps, self.produced(theta), strict=True)):
            if on:
                value = np.tanh(m @ theta) * 1.3
                if i == 0 and theta[0] > 0.8:
                    value = value * np.nan
                out[f"o{i}"] = value
        return out


@st.composite
def setups(draw):
    p = draw(st.integers(1, 5))
    n_spaces = draw(st.integers(1, 3))
    dims = draw(st.lists(st.integers(1, 3), min_size=n_spaces, max_size=n_spaces))
    periodic = draw(st.lists(st.booleans(), min_size=n_spaces, max_size=n_spaces))
    env = RandomEnv(p, dims, periodic, draw(st.integers(0, 2**16)))
    rng = np.random.default_rng(draw(st.integers(0, 2**16)))
    demos = [t for t in rng.uniform(-1, 0.8, size=(40, p)) if any(env.produced(t))][:6]
    teachers = [sgim.Teacher("t", np.array(demos), env=env)] if demos else []
    kinds = ["random", "autonomous"] + (["mimic:t", "emulate:t"] if teachers else [])
    strategies = draw(st.lists(st.sampled_from(kinds), min_size=1, max_size=len(kinds), unique=True))
    weights = np.array(draw(st.lists(st.floats(0.01, 1.0), min_size=3, max_size=3)))
    p1, p2 = (weights / weights.sum())[:2]
    config = sgim.Config(
        strategies=strategies, p1=float(p1), p2=float(p2), p3=float(1.0 - p1 - p2),
        nb_actions=draw(st.integers(1, 12)), g_max=draw(st.integers(1, 12)), delta=draw(st.integers(1, 12)),
        n_split_candidates=draw(st.integers(1, 40)), epsilon=draw(st.floats(0, 1)),
        alpha_p=draw(st.sampled_from([1.0, 1000.0, 1e6])), progress=draw(st.sampled_from(["cosh", "tanh"])),
        partition=draw(st.sampled_from(["shared", "per-strategy"])),
        inverse_model=draw(st.sampled_from(["nn", "lwlr"])), k_neighbours=draw(st.integers(1, 8)),
        simplex_step=draw(st.floats(0.01, 2.0)), local_tolerance=draw(st.floats(0, 1)))
    return env, teachers, config, draw(st.integers(1, 160)), draw(st.integers(0, 2**16))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(setups())
def test_memory_interest_and_probabilities_stay_finite(setup):
    env, teachers, config, n, seed = setup
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sgim.NonFiniteOutcomeWarning)
        learner = sgim.SGIMACTS(env, teachers, config, seed=seed).run(n)
    assert len(learner.memory) == n
    thetas = learner.memory.thetas.view()
    assert np.isfinite(thetas).all() and env.policy_space.contains(thetas).all()
    for index in learner.memory.index.values():
        assert np.isfinite(index.points.view()).all()
    interest = learner.mapping.interest
    assert np.isfinite(interest[~np.isnan(interest)]).all()
    pairs, p = probabilities(learner.mapping)
    assert len(pairs) and np.isfinite(p).all() and (p >= 0).all() and abs(p.sum() - 1.0) < 1e-9
    history = learner.history
    assert history["gamma1"].between(0, 1).all() and history["gamma2"].between(0, 1).all()
    assert np.isfinite(history["progress"]).all()
    assert history["movements"].iloc[-1] == n
