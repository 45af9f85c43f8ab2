"""Fingerprints of short runs: what a refactoring must leave bit for bit unchanged.

``python tests/golden.py`` prints the fingerprint of every case of ``runners()``; ``tests/test_golden.py`` compares
them with the values recorded in ``tests/golden.json``. A fingerprint hashes a learner's whole history (every
column, every value's bits), its memory (every θ and outcome) and one evaluation. A change that is meant to alter
the learner's behaviour rewrites ``golden.json`` (``python tests/golden.py --write``) and says why in its commit.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import json
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

import sgim

GOLDEN = Path(__file__).with_name("golden.json")
PAPER_CONDITIONS = ["random", "sagg-riac", "mimic:thrower", "emulate:thrower", "mimic:placer", "emulate:placer",
                    "mimic:placer_miscorresponding", "emulate:placer_miscorresponding", "sgim-acts"]


def platform() -> dict[str, str]:
    """What floating-point results depend on: the machine and the OpenBLAS kernels numpy uses."""
    import ctypes
    import glob
    import os
    import platform as python_platform

    core = "unknown"
    for path in glob.glob(os.path.join(os.path.dirname(np.__file__), os.pardir, "numpy.libs", "*openblas*.so*")):
        try:
            get = ctypes.CDLL(path).scipy_openblas_get_corename64_
        except (OSError, AttributeError):
            continue
        get.restype = ctypes.c_char_p
        core = get().decode()
    return {"machine": python_platform.machine(), "blas_core": core}


def fingerprint(learner, env) -> str:
    """SHA-256 (16 hex digits) of the history's values (column by column, in order; names left out, so a renamed
    column keeps its fingerprint), the memory and one evaluation of ``learner``."""
    digest = hashlib.sha256()
    history = learner.history
    for column in history.columns:
        values = history[column].to_numpy()
        digest.update(np.asarray(values, dtype=float).tobytes() if values.dtype.kind in "biuf"
                      else "\x00".join(map(str, values)).encode())
    digest.update(learner.memory.thetas.view().tobytes())
    for name, index in learner.memory.index.items():
        digest.update(name.encode())
        digest.update(index.points.view().tobytes())
        digest.update(index.ids.view().tobytes())
    digest.update(json.dumps(sgim.evaluate(learner, env), sort_keys=True).encode())
    return digest.hexdigest()[:16]


def _run(env, teachers, strategies, movements: int, seed: int = 3, **config) -> str:
    learner = sgim.SGIMACTS(env, teachers, sgim.Config(strategies=strategies, **config), seed=seed)
    learner.run(movements)
    return fingerprint(learner, env)


@functools.cache
def _ballarm():
    env = sgim.envs.BallArm()
    return env, sgim.teachers.paper_teachers(env, seed=0)


@functools.cache
def _planar_arm():
    from sgim.experiment.spec import TEACHER_FACTORIES, load_object

    planar = sgim.envs.PlanarArm()
    return planar, load_object(TEACHER_FACTORIES["planar_arm"], "teachers")(planar, seed=0)


@functools.cache
def _armtoolstoys():
    tools = sgim.envs.ArmToolsToys()
    return tools, sgim.teachers.armtoolstoys_teachers(tools, seed=0)


@functools.cache
def _mujoco_arm():
    from sgim.experiment.spec import TEACHER_FACTORIES, load_object

    arm = sgim.envs.MujocoArm(threads=1, benchmark_movements=50)
    return arm, load_object(TEACHER_FACTORIES["mujoco_arm"], "teachers")(arm, seed=0, thrower_movements=40)


def runners() -> dict[str, Callable[[], str]]:
    """Every case, by name: a function computing its fingerprint. Cases share their environment and teachers
    (built once per process): a fingerprint does not depend on which cases ran before it, or in what order."""
    out: dict[str, Callable[[], str]] = {}
    for condition in PAPER_CONDITIONS:
        strategies = {"random": ["random"], "sagg-riac": ["autonomous"], "sgim-acts": None}.get(condition, [condition])
        out[f"ballarm/{condition}"] = functools.partial(lambda s: _run(*_ballarm(), s, 1500), strategies)
    out["ballarm/sgim-acts-nn-tanh-per-strategy"] = lambda: _run(*_ballarm(), None, 800, inverse_model="nn",
                                                                 progress="tanh", partition="per-strategy")
    out["planar_arm/sgim-acts"] = lambda: _run(*_planar_arm(), None, 1000)
    out["armtoolstoys/sgim-acts"] = lambda: _run(*_armtoolstoys(), None, 400)
    for rule in ("random", "progress", "flat"):
        out[f"armtoolstoys/autonomous-{rule}"] = functools.partial(
            lambda r: _run(_armtoolstoys()[0], [], ["autonomous"], 400, space_choice=r), rule)
    for name, strategies, rule in (("random-motor-babbling", ["random"], "interest"),
                                   ("flat-random-goal-babbling", ["autonomous"], "flat"),
                                   ("random-model-babbling", ["autonomous"], "random"),
                                   ("active-model-babbling", ["autonomous"], "proportional")):
        out[f"armtoolstoys/imgep-{name}"] = functools.partial(
            lambda s, r: _run(_armtoolstoys()[0], [], s, 600, policy_level="imgep", space_choice=r,
                              inverse_model="nn"), strategies, rule)
    if importlib.util.find_spec("mujoco") is not None:
        out["mujoco_arm/sgim-acts"] = lambda: _run(*_mujoco_arm(), None, 100)
    return out


def cases() -> dict[str, str]:
    """Every fingerprint, by case name."""
    return {name: run() for name, run in runners().items()}


if __name__ == "__main__":
    import os

    os.environ.setdefault("OPENBLAS_CORETYPE", "Haswell")          # as tests/conftest.py pins it
    found = {"platform": platform(), "fingerprints": cases()}
    print(json.dumps(found, indent=2, sort_keys=True))
    if "--write" in sys.argv:
        GOLDEN.write_text(json.dumps(found, indent=2, sort_keys=True) + "\n")
