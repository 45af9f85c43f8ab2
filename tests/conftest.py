"""Shared fixtures: the paper's environment and teachers are built once per test session."""

import os

import matplotlib
import pytest
from hypothesis import settings

import sgim

matplotlib.use("Agg")
settings.register_profile("ci", max_examples=60, deadline=None)
settings.register_profile("dev", max_examples=30, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(scope="session")
def env():
    return sgim.envs.BallArm()


@pytest.fixture(scope="session")
def teachers(env):
    return sgim.teachers.paper_teachers(env, seed=0)


def assert_execute_matches_batch(env, thetas):
    """``execute`` of each θ equals the matching row of ``execute_batch`` to 1e-12."""
    import numpy as np

    for theta, row in zip(thetas, env.execute_batch(np.asarray(thetas)), strict=True):
        single = env.execute(theta)
        assert single.keys() == row.keys()
        for key in single:
            np.testing.assert_allclose(single[key], row[key], atol=1e-12, rtol=0)
