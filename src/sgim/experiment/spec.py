"""What an experiment is: environment, teachers, conditions, seeds, budget and learner configuration.

An ``Experiment`` is plain data (JSON/TOML-able), so it can travel to worker processes or a cluster, be
written to the manifest, and be compared with the one that produced existing records. A TOML file for
``sgim run`` has four tables, every key optional except where noted::

    [experiment]
    out = "results/mine"          # default: results/<file name>
    seeds = 10                     # or a list of seed numbers
    root_seed = 0                  # every run's seed derives from this np.random.SeedSequence
    movements = 8000
    eval_every = 1000
    conditions = ["random", "sagg-riac", "sgim-acts"]      # paper names, or {name = "...", strategies = [...]}
                                   # with an optional learner = {...} of that condition's own Config fields

    [environment]
    factory = "ballarm"            # a built-in name, or an import path "mypkg.envs:MyArm"
    params = { arm_length = 1.0 }
    movement_timeout = 30.0        # optional: seconds one movement may take before the run fails (default: none)

    [teachers]
    factory = "paper"              # "paper", "none", or "mypkg.teachers:make" called as make(env, seed=..., **params)
    seed = 0                       # or "per-run": each run's teachers from the run's own seed

    [learner]                      # any sgim.Config field but strategies (conditions set those)
    nb_actions = 10
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import json
import os
import sys
import zlib
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from ..checks import InvalidNumber, number
from ..config import Config, ConfigError
from ..strategy import default_strategies, parse_strategy
from ..version import __version__
from .errors import SpecError
from .records import slug
from .tomlfile import read_toml

ENVIRONMENTS = {"ballarm": "sgim.envs:BallArm", "planar_arm": "sgim.envs:PlanarArm",
                "armtoolstoys": "sgim.envs:ArmToolsToys", "mujoco_arm": "sgim.envs.mujoco.arm:MujocoArm"}
TEACHER_FACTORIES = {"paper": "sgim.teachers:paper_teachers", "planar_arm": "sgim.teachers:planar_teachers",
                     "armtoolstoys": "sgim.teachers.armtoolstoys:armtoolstoys_teachers",
                     "mujoco_arm": "sgim.teachers.mujoco_arm:mujoco_arm_teachers"}
PAPER_TEACHERS = ("thrower", "placer", "placer_miscorresponding")
PER_RUN = "per-run"  # teachers.seed: build each run's teachers from the run's own seed
# Sizes are checked before anything is allocated: a sweep is a list of runs, a run keeps every movement in
# memory and evaluates at every point; beyond these a typo (seeds = 1000000000) would exhaust the machine.
MAX_RUNS = 100_000                  # conditions × seeds in one sweep
MAX_MOVEMENTS = 100_000_000         # movements of one run
MAX_EVALUATIONS = 100_000           # evaluation points of one run
MAX_SEED = 2**63 - 1                # seeds are int64 in the records


def paper_conditions(teachers: tuple[str, ...] | list[str] = PAPER_TEACHERS) -> list[str]:
    """The nine conditions of SPEC §5 (for other teachers, the same pattern)."""
    names = ["random", "sagg-riac"]
    for teacher in teachers:
        names += [f"mimic:{teacher}", f"emulate:{teacher}"]
    return [*names, "sgim-acts"]


def condition_strategies(name: str, teacher_names: list[str]) -> list[str]:
    """Strategy list of a named condition: 'random', 'sagg-riac', 'sgim-acts', 'mimic:<t>', 'emulate:<t>'."""
    if name == "random":
        return ["random"]
    if name == "sagg-riac":
        return ["autonomous"]
    if name == "sgim-acts":
        return default_strategies(teacher_names)
    try:
        strategy = parse_strategy(name)
    except ValueError:
        raise SpecError(f"unknown condition {name!r}: use 'random', 'sagg-riac', 'sgim-acts', 'mimic:<teacher>', "
                        f"'emulate:<teacher>', or a table {{name = ..., strategies = [...]}}") from None
    return [strategy.name]


@dataclass(frozen=True)
class Experiment:
    """Everything that determines a sweep's records (``out``, ``jobs`` and the executor do not)."""

    conditions: tuple[Any, ...] = tuple(paper_conditions())
    seeds: tuple[int, ...] = tuple(range(20))
    root_seed: int = 0
    movements: int = 8000
    eval_every: int = 1000
    environment: dict[str, Any] = field(default_factory=lambda: {"factory": "ballarm", "params": {}})
    teachers: dict[str, Any] = field(default_factory=lambda: {"factory": "paper", "seed": 0, "params": {}})
    learner: dict[str, Any] = field(default_factory=dict)

    @property
    def movement_timeout(self) -> float | None:
        """``environment.movement_timeout``: seconds one movement may take (None: no limit)."""
        return self.environment.get("movement_timeout") if isinstance(self.environment, dict) else None

    def __post_init__(self) -> None:
        _int("experiment.movements", self.movements, 1, MAX_MOVEMENTS, "every movement is kept in memory")
        _positive_int("experiment.eval_every", self.eval_every)
        points = -(-self.movements // self.eval_every) + 1
        if points > MAX_EVALUATIONS:
            raise SpecError(f"experiment.eval_every = {self.eval_every} is invalid: {points:,} evaluations of "
                            f"{self.movements:,} movements; expected at most {MAX_EVALUATIONS:,} (a larger eval_every)")
        _int("experiment.root_seed", self.root_seed, 0)
        check_seed_count("experiment.seeds", len(self.seeds))
        seeds = tuple(self.seeds)
        if not seeds:
            raise SpecError("experiment.seeds = [] is invalid: expected at least one seed")
        for s in seeds:
            _int("experiment.seeds", s, 0, MAX_SEED, "seeds are int64 in the records")
        if len(set(seeds)) != len(seeds):
            raise SpecError(f"experiment.seeds = {list(seeds)} is invalid: expected distinct seeds")
        object.__setattr__(self, "seeds", seeds)
        object.__setattr__(self, "conditions", tuple(_condition(c) for c in self.conditions))
        names = [c if isinstance(c, str) else c["name"] for c in self.conditions]
        if not names:
            raise SpecError("experiment.conditions = [] is invalid: expected at least one condition")
        if len(names) * len(seeds) > MAX_RUNS:
            raise SpecError(f"{len(names)} conditions × {len(seeds):,} seeds = {len(names) * len(seeds):,} runs is "
                            f"too many: expected at most {MAX_RUNS:,} runs in one sweep")
        if len(set(names)) != len(names):
            raise SpecError(f"experiment.conditions = {names} is invalid: expected distinct condition names")
        for key, value in (("environment", self.environment), ("teachers", self.teachers)):
            if not isinstance(value, dict) or not isinstance(value.get("factory"), str):
                raise SpecError(f"{key}.factory is missing: expected a built-in name or an import path 'pkg.mod:name'")
            params = value.get("params", {})
            if not isinstance(params, dict):
                raise SpecError(f"{key}.params = {params!r} is invalid: expected a table")
        if self.movement_timeout is not None:
            try:
                number(self.movement_timeout, "environment.movement_timeout", low=0.001, high=1e6)
            except InvalidNumber as exc:
                raise SpecError(f"{exc} (seconds one movement may take)") from None
        check_folders(names)
        seed = self.teachers.get("seed", 0)
        if seed != PER_RUN:
            _int("teachers.seed", seed, 0)
        if "strategies" in self.learner:
            raise SpecError("learner.strategies is not allowed: each condition sets its strategies")
        nb_actions = self.config().nb_actions
        for entry in self.conditions:                    # a condition may set its own nb_actions
            own = entry.get("learner", {}) if isinstance(entry, dict) else {}
            nb = own.get("nb_actions", nb_actions) if isinstance(own, dict) else nb_actions
            where = f"{entry['name']!r}'s learner.nb_actions" if nb is not nb_actions else "learner.nb_actions"
            if isinstance(nb, int) and not isinstance(nb, bool) and nb > 0 and self.eval_every % nb:
                raise SpecError(f"experiment.eval_every = {self.eval_every} is invalid: expected a multiple of "
                                f"{where} ({nb}), so that evaluating never shortens an episode")

    def evaluation_points(self) -> list[int]:
        """Movements at which every run is evaluated: 0, eval_every, 2·eval_every, …, and the budget."""
        points = list(range(0, self.movements, self.eval_every))
        return [*points, self.movements]

    @property
    def condition_names(self) -> list[str]:
        """The conditions' names, in order."""
        return [c if isinstance(c, str) else c["name"] for c in self.conditions]

    def config(self, strategies: list[str] | None = None) -> Config:
        """The learner ``Config`` (validated), with a condition's strategies."""
        values = dict(self.learner)
        if strategies is not None:
            values["strategies"] = strategies
        try:
            return Config.from_dict(values)
        except ConfigError as exc:
            raise SpecError(f"learner.{exc}") from None

    def condition_config(self, condition: str, teacher_names: list[str]) -> Config:
        """The ``Config`` of one condition: the learner table, the condition's own ``learner`` fields, its
        strategies (checked against the teachers)."""
        entry = self.conditions[self.condition_names.index(condition)]
        own = entry.get("learner", {}) if isinstance(entry, dict) else {}
        values = {**self.learner, **own, "strategies": self.strategies(condition, teacher_names)}
        try:
            return Config.from_dict(values)
        except ConfigError as exc:
            raise SpecError(f"experiment.conditions: {condition!r}: learner.{exc}") from None

    def strategies(self, condition: str, teacher_names: list[str]) -> list[str]:
        """The strategy list of one condition, checked against the teachers."""
        entry = self.conditions[self.condition_names.index(condition)]
        names = condition_strategies(entry, teacher_names) if isinstance(entry, str) else list(entry["strategies"])
        for name in names:
            strategy = parse_strategy(name)
            if strategy.social and strategy.teacher not in teacher_names:
                raise SpecError(f"experiment.conditions: condition {condition!r} uses unknown teacher "
                                f"{strategy.teacher!r}; the teachers are {sorted(teacher_names) or 'none'}")
        return names

    def to_dict(self) -> dict[str, Any]:
        """Plain values (for the manifest, TOML and workers)."""
        out = dataclasses.asdict(self)
        out["conditions"] = [c if isinstance(c, str) else dict(c) for c in self.conditions]
        out["seeds"] = list(self.seeds)
        return out

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> Experiment:
        """The inverse of ``to_dict``."""
        values = dict(values)
        values["conditions"] = tuple(values.get("conditions", paper_conditions()))
        values["seeds"] = tuple(values.get("seeds", range(20)))
        return cls(**values)

    def run_settings(self) -> dict[str, Any]:
        """What every run's records depend on besides its condition and seed."""
        out = self.to_dict()
        del out["conditions"], out["seeds"]
        out["environment"] = {k: v for k, v in out["environment"].items() if k != "movement_timeout"}
        return out                                  # (a time limit changes no record: it only stops a run)

    def run_hash(self, condition: str) -> str:
        """Hash identifying one condition's runs: settings, strategies, package version and every learner value,
        defaults included (records made before a default changed are never taken for this experiment's)."""
        entry = self.conditions[self.condition_names.index(condition)]
        learner = dataclasses.asdict(self.config())
        blob = json.dumps({"settings": self.run_settings(), "condition": entry, "version": __version__,
                           "learner": learner}, sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def seed_sequence(self, condition: str, seed: int) -> np.random.SeedSequence:
        """The run's seed: child (crc32(condition), seed) of the root SeedSequence, whoever runs it."""
        return np.random.SeedSequence(self.root_seed, spawn_key=(zlib.crc32(condition.encode()), seed))


def check_folders(names: list[str], kept: list[str] = (), out: Any = None) -> None:
    """``SpecError`` when two condition names (``names``, and ``kept``: those whose records are already in
    ``out``) would share a records folder ``runs/<slug>``, ignoring case (as macOS and Windows do)."""
    folders = {slug(name).casefold(): name for name in kept}
    for name in names:
        other = folders.get(slug(name).casefold())
        if other is not None and other != name:
            where = f"with the records of {other!r} in {out}" if other in kept else f"with {other!r}"
            raise SpecError(f"experiment.conditions: {name!r} would share the records folder runs/{slug(name)} "
                            f"{where}: rename it" + (", or choose another --out" if other in kept else ""))
        folders[slug(name).casefold()] = name


def _int(name: str, value: Any, low: int, high: int | None = None, why: str = "") -> None:
    try:
        number(value, name, low=low, integer=True)
    except InvalidNumber as exc:
        raise SpecError(str(exc)) from None
    if high is not None and value > high:
        raise SpecError(f"{name} = {value:,} is invalid: expected at most {high:,} ({why})")


def check_seed_count(name: str, count: int) -> None:
    """``SpecError`` for more seeds than a sweep can hold, before any list of them is built."""
    if count > MAX_RUNS:
        raise SpecError(f"{name}: {count:,} seeds is too many: expected at most {MAX_RUNS:,} (runs in one sweep)")


def _positive_int(name: str, value: Any) -> None:
    _int(name, value, 1)


def _condition(entry: Any) -> Any:
    name = entry if isinstance(entry, str) else entry.get("name") if isinstance(entry, dict) else None
    if isinstance(name, str) and not name.strip():
        raise SpecError(f"experiment.conditions: the name {name!r} is invalid: expected a name that is not blank "
                        f"(it names the condition in the records and the report)")
    if isinstance(entry, str):
        return entry
    if (isinstance(entry, dict) and {"name", "strategies"} <= set(entry) <= {"name", "strategies", "learner"}
            and isinstance(entry["name"], str)):
        strategies = entry["strategies"]
        if not isinstance(strategies, list | tuple) or not strategies:
            raise SpecError(f"experiment.conditions: {entry['name']!r} needs a non-empty list of strategies")
        for name in strategies:
            try:
                parse_strategy(name)
            except ValueError as exc:
                raise SpecError(f"experiment.conditions: {entry['name']!r}: {exc}") from None
        own = entry.get("learner", {})
        if not isinstance(own, dict) or "strategies" in own:
            raise SpecError(f"experiment.conditions: {entry['name']!r}: learner = {own!r} is invalid: expected a "
                            f"table of Config fields other than strategies")
        return {"name": entry["name"], "strategies": list(strategies), **({"learner": dict(own)} if own else {})}
    raise SpecError(f"experiment.conditions: {entry!r} is invalid: expected a condition name or a table "
                    f"{{name = ..., strategies = [...], learner = {{...}} (optional)}}")


# -- building the environment and teachers --------------------------------------------------------------

def load_object(path: str, what: str) -> Any:
    """Import ``"package.module:attribute"``; ``SpecError`` naming the path and the problem."""
    module_name, sep, attribute = path.partition(":")
    if not sep or not module_name or not attribute:
        raise SpecError(f"{what} = {path!r} is invalid: expected a built-in name or an import path 'pkg.mod:name'")
    if not all(part.isidentifier() for part in module_name.split(".")) or not attribute.isidentifier():
        raise SpecError(f"{what} = {path!r} is invalid: expected an import path 'pkg.mod:name' of a module, not a "
                        f"file path (for ./myenv.py: 'myenv:Name', run from its directory)")
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        here = os.getcwd()
        if here in sys.path or exc.name != module_name.partition(".")[0]:
            raise SpecError(f"{what} = {path!r}: cannot import {module_name!r} ({exc}); install the package "
                            f"(pip install -e .) or put its directory on PYTHONPATH") from None
        sys.path.append(here)                  # as `python -m` would: a package in the current directory
        return load_object(path, what)
    except ImportError as exc:
        raise SpecError(f"{what} = {path!r}: cannot import {module_name!r} ({exc})") from None
    except (Exception, SystemExit) as exc:          # the module's own code failed (or called sys.exit)
        raise SpecError(f"{what} = {path!r}: importing {module_name!r} raised {type(exc).__name__}: {exc}") from None
    try:
        return getattr(module, attribute)
    except AttributeError:
        raise SpecError(f"{what} = {path!r}: module {module_name!r} has no {attribute!r}") from None


def _factory(section: str, spec: dict[str, Any], builtins: dict[str, str], names: list[str], kind: str) -> Any:
    """The callable a ``[section]`` table names: a built-in name or an import path."""
    factory = spec["factory"]
    path = builtins.get(factory, factory)
    if ":" not in path:
        raise SpecError(f"{section}.factory = {factory!r} is invalid: expected {', '.join(names)} or an import "
                        f"path 'pkg.mod:{kind}'")
    return load_object(path, f"{section}.factory")


def build_environment(spec: dict[str, Any]) -> Any:
    """The environment of an experiment."""
    make = _factory("environment", spec, ENVIRONMENTS, [f"one of {sorted(ENVIRONMENTS)}"], "Class")
    try:
        return make(**spec.get("params", {}))
    except (TypeError, ValueError) as exc:
        raise SpecError(f"environment.params: {exc}") from None
    except (Exception, SystemExit) as exc:          # sys.exit() in a user's factory must not end sgim silently
        raise SpecError(f"environment.factory = {spec['factory']!r} raised {type(exc).__name__}: {exc}") from None


def build_teachers(spec: dict[str, Any], env: Any) -> list:
    """The teachers of an experiment, built from the environment."""
    if spec["factory"] == "none":
        return []
    make = _factory("teachers", spec, TEACHER_FACTORIES, ["'none'", f"one of {sorted(TEACHER_FACTORIES)}"],
                    "function")
    try:
        return list(make(env, seed=spec.get("seed", 0), **spec.get("params", {})))
    except (TypeError, ValueError) as exc:
        raise SpecError(f"teachers: {exc}") from None
    except (Exception, SystemExit) as exc:
        raise SpecError(f"teachers.factory = {spec['factory']!r} raised {type(exc).__name__}: {exc}") from None


@lru_cache(maxsize=4)
def _built(blob: str) -> tuple[Any, list]:
    spec = json.loads(blob)
    env = build_environment(spec["environment"])
    return env, build_teachers(spec["teachers"], env)


def paper_teachers_spec(seed: str) -> dict[str, Any]:
    """The ``[teachers]`` table of the paper's teachers from a command-line seed: a number or ``"per-run"``."""
    if seed != PER_RUN and not seed.isdigit():
        raise SpecError(f"--teacher-seeds {seed!r} is invalid: expected a seed >= 0 or {PER_RUN!r}")
    return {"factory": "paper", "seed": seed if seed == PER_RUN else int(seed), "params": {}}


def teacher_seed(experiment: Experiment, run_seed: int | None = None) -> int:
    """The seed the teachers are built from: ``teachers.seed``, or with ``"per-run"`` the run's own seed
    (the same for every condition of that seed; 0 when no run is named, e.g. to validate the experiment)."""
    seed = experiment.teachers.get("seed", 0)
    if seed == PER_RUN:
        return run_seed if run_seed is not None else 0
    return seed


def environment_and_teachers(experiment: Experiment, run_seed: int | None = None) -> tuple[Any, list]:
    """Build (once per process and teacher seed) the environment and teachers of an experiment (of one run's
    seed when the teachers are built per run)."""
    teachers = {**experiment.teachers, "seed": teacher_seed(experiment, run_seed)}
    blob = json.dumps({"environment": experiment.environment, "teachers": teachers}, sort_keys=True)
    return _built(blob)


def check(experiment: Experiment) -> tuple[Any, list]:
    """Build everything a sweep needs and validate the environment, its benchmark and every condition against
    the teachers, before any run."""
    from ..environment import validate_environment
    from ..evaluation import benchmark_goals

    env, teachers = environment_and_teachers(experiment)
    validate_environment(env)
    try:
        benchmark_goals(env)
    except (TypeError, ValueError) as exc:
        raise SpecError(f"environment.factory = {experiment.environment['factory']!r}: {exc}") from None
    names = [t.name for t in teachers]
    for condition in experiment.condition_names:
        experiment.condition_config(condition, names)
    return env, teachers


# -- TOML -------------------------------------------------------------------------------------------------

SECTIONS = {
    "experiment": {"out", "seeds", "root_seed", "movements", "eval_every", "conditions"},
    "environment": {"factory", "params", "movement_timeout"},
    "teachers": {"factory", "seed", "params"},
    "learner": {f.name for f in dataclasses.fields(Config)} - {"strategies"},
    # the people of `sgim teach` (sgim.web.teach); others ignore it
    "human": {"names", "kappa", "timeout", "budget", "spacing", "spacing_seconds"},
}


def load_toml(path: str | Path) -> tuple[Experiment, Path]:
    """Parse and validate a ``sgim run`` file: the experiment and its output directory."""
    path = Path(path)
    data = read_toml(path)
    for section, values in data.items():
        if section not in SECTIONS:
            raise SpecError(f"{section}: unknown table; valid tables are {', '.join(SECTIONS)}")
        if not isinstance(values, dict):
            raise SpecError(f"{section} = {values!r} is invalid: expected a table")
        for key in values:
            if key not in SECTIONS[section]:
                raise SpecError(f"{section}.{key}: unknown key; valid keys are {', '.join(sorted(SECTIONS[section]))}")
    exp = dict(data.get("experiment", {}))
    out = exp.pop("out", str(Path("results") / path.stem))
    if not isinstance(out, str) or not out or "\0" in out:
        raise SpecError(f"experiment.out = {out!r} is invalid: expected a directory path")
    out = Path(out)
    seeds = exp.pop("seeds", 20)
    if isinstance(seeds, int) and not isinstance(seeds, bool):
        _positive_int("experiment.seeds", seeds)
        check_seed_count("experiment.seeds", seeds)
        seeds = list(range(seeds))
    elif not isinstance(seeds, list):
        raise SpecError(f"experiment.seeds = {seeds!r} is invalid: expected a number of seeds or a list of seeds")
    environment = {"factory": "ballarm", "params": {}, **data.get("environment", {})}
    teachers = {"factory": "paper", "seed": 0, "params": {}, **data.get("teachers", {})}
    if teachers["seed"] != PER_RUN:
        _int("teachers.seed", teachers["seed"], 0)
    conditions = exp.pop("conditions", None)
    if conditions is None:
        conditions = paper_conditions() if teachers["factory"] == "paper" else ["sagg-riac", "sgim-acts"]
    elif not isinstance(conditions, list):
        raise SpecError(f"experiment.conditions = {conditions!r} is invalid: expected a list")
    experiment = Experiment(conditions=tuple(conditions), seeds=tuple(seeds), environment=environment,
                            teachers=teachers, learner=dict(data.get("learner", {})), **exp)
    return experiment, out
