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
