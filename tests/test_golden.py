"""Short runs of every paper condition and every environment give the fingerprints recorded in golden.json.

A refactoring leaves them bit for bit unchanged; a change of behaviour rewrites golden.json on purpose
(``python tests/golden.py --write``) and says why in its commit.
"""

import importlib.util
import json
import os

import pytest

from golden import GOLDEN, platform, runners

SAVED = json.loads(GOLDEN.read_text())
RECORDED = SAVED["fingerprints"]


@pytest.fixture(scope="module")
def found():
    if platform() != SAVED["platform"]:
        why = (f"fingerprints recorded on {SAVED['platform']}, this process runs on {platform()}: its floating-point "
               f"results differ in the last bits (tests/conftest.py pins OpenBLAS's core where it can)")
        if os.environ.get("CI") == "true":       # CI runs on x86-64 with the pinned core: never skip there
            pytest.fail(why)
        pytest.skip(why)
    return runners()


@pytest.mark.parametrize("case", sorted(RECORDED))
def test_fingerprint_is_unchanged(found, case):
    if case.startswith("mujoco") and os.environ.get("CI") != "true" and importlib.util.find_spec("mujoco") is None:
        pytest.skip("MuJoCo is not installed (pip install 'sgim[mujoco]')")
    assert case in found, f"no runner for recorded case {case}"
    assert found[case]() == RECORDED[case]
