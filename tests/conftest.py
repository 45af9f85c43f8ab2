"""Shared fixtures: the paper's environment and teachers are built once per test session.

Floating-point results depend on which kernels OpenBLAS and numpy choose for the CPU (an AVX-512 Xeon and an AVX2
EPYC differ in the last bits, and a learner's run amplifies them), so the tests pin the x86-64 AVX2 kernels before
numpy is imported: the fingerprints of ``tests/golden.json`` then hold on any x86-64 machine with AVX2.
"""

import os
import sys

os.environ.setdefault("OPENBLAS_CORETYPE", "Haswell")
os.environ.setdefault("NPY_DISABLE_CPU_FEATURES", "X86_V4 AVX512_ICL AVX512_SPR")
NUMPY_BEFORE_CONFTEST = "numpy" in sys.modules      # then the pins above came too late (tests/test_golden.py)

import matplotlib  # noqa: E402
import pytest  # noqa: E402
from hypothesis import settings  # noqa: E402

import sgim  # noqa: E402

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
