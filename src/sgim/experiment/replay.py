"""A teaching session without its people: ``sgim replay`` reruns it from its logs; ``replay`` teachers in a sweep.

``sgim teach`` leaves in its output directory ``teach.json`` (the experiment, condition, seed and people) and one
demonstration log per person. ``replay_session(directory)`` builds the same learner with each person replaced by
a ``sgim.teachers.ReplayTeacher`` of their log — the run's seed is the session's,
``experiment.seed_sequence(condition, seed)`` — runs it as long as the session ran, writes its records and says
whether its episodes are the session's, request for request. With another experiment file (``config``), another
``condition`` or ``seed``, the same people are replayed in that run instead; a replayed person who is asked
something they were not asked answers as a scripted teacher of their demonstrations from then on.

In a ``sgim run`` file, the teacher factory ``replay`` adds logged people to a sweep::

    [teachers]
    factory = "replay"
    params = { logs = ["results/teach/demonstrations/human.parquet"], scripted = "paper" }
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pandas as pd

from ..learner import SGIMACTS
from ..teachers.replay import ReplayTeacher
from .errors import SpecError
from .records import read_record, write_record
from .runner import evaluation_row
from .spec import Experiment, build_teachers, environment_and_teachers, load_toml, teacher_seed

SESSION = "teach.json"


def replay_teachers(env: Any, seed: int = 0, logs: list[str] | tuple[str, ...] = (), scripted: str = "none",
                    scripted_params: dict[str, Any] | None = None) -> list:
    """The scripted teachers of factory ``scripted`` (its ``scripted_params``, the table's seed) and one
    ``ReplayTeacher`` per demonstration log in ``logs`` (the ``replay`` teacher factory)."""
    if isinstance(logs, str) or not all(isinstance(p, str) for p in logs):
        raise ValueError(f"logs = {logs!r} is invalid: expected a list of demonstration log paths")
    if scripted == "replay":
        raise ValueError("scripted = 'replay' is invalid: expected the factory of the scripted teachers")
    base = build_teachers({"factory": scripted, "seed": seed, "params": scripted_params or {}}, env)
    return [*base, *(ReplayTeacher(path, env) for path in logs)]


def read_session(directory: Path) -> dict[str, Any]:
    """The ``teach.json`` of a teaching run's output directory; ``SpecError`` when there is none."""
    path = Path(directory) / SESSION
    try:
        session = json.loads(path.read_text())
    except FileNotFoundError:
        raise SpecError(f"{directory} holds no teaching session ({SESSION} is missing): give the --out of a sgim "
                        f"teach run") from None
    except (OSError, ValueError) as exc:
        raise SpecError(f"{path} is not readable as a teaching session ({exc})") from None
    if not isinstance(session, dict) or not {"experiment", "condition", "seed", "humans"} <= set(session):
        raise SpecError(f"{path} is not a teaching session (it lacks experiment, condition, seed or humans)")
    return session


def _history(path: Path) -> pd.DataFrame | None:
    return read_record(path) if path.exists() else None


def replay_session(directory: str | Path, config: str | Path | None = None, out: str | Path | None = None,
                   condition: str | None = None, seed: int | None = None) -> dict[str, Any]:
    """Rerun a teaching session from its logs (see the module docstring); write ``episodes.parquet`` and
    ``evaluations.parquet`` to ``out`` (default ``<directory>/replay``) and return what happened: ``movements``,
    ``identical`` (whether the episodes are the session's; None when another run was replayed), ``episode``
    (the first that differs), ``diverged`` (per person, the request the replay left the log at), ``final``
    (the last evaluation)."""
    directory = Path(directory)
    session = read_session(directory)
    same = config is None and condition in (None, session["condition"]) and seed in (None, session["seed"])
    experiment = Experiment.from_dict(session["experiment"]) if config is None else load_toml(config)[0]
    condition = condition or session["condition"]
    seed = session["seed"] if seed is None else seed
    names = list(session["humans"]["names"])
    env, scripted = environment_and_teachers(experiment, seed)
    people = []
    for name in names:
        log = directory / "demonstrations" / f"{name}.parquet"
        try:
            people.append(ReplayTeacher(log, env))
        except ValueError as exc:
            raise SpecError(f"{name}'s demonstrations: {exc}") from None
    if condition not in experiment.condition_names:
        experiment = Experiment.from_dict({**experiment.to_dict(), "conditions": [condition]})
    config_ = experiment.condition_config(condition, [t.name for t in [*scripted, *people]])
    learner = SGIMACTS(env, [*scripted, *people], config_, seed=experiment.seed_sequence(condition, seed),
                       condition=condition, seed_label=seed)
    recorded = _history(directory / "episodes.parquet") if same else None
    budget = int(recorded["movements"].iloc[-1]) if recorded is not None and len(recorded) else experiment.movements
    points = sorted({p for p in experiment.evaluation_points() if p <= budget} | {budget})
    evaluations = [evaluation_row(learner, env)]
    for point in points[1:]:
        learner.run(point - learner.movements)
        evaluations.append(evaluation_row(learner, env))
    target = Path(out) if out is not None else directory / "replay"
    target.mkdir(parents=True, exist_ok=True)
    identity = {"condition": condition, "seed": seed, "replay_of": str(directory)}
    history = learner.history
    write_record(target / "episodes.parquet", history, identity)
    write_record(target / "evaluations.parquet", pd.DataFrame(evaluations), identity)
    result = {"movements": learner.movements, "identical": None, "episode": None, "out": str(target),
              "diverged": {p.name: p.diverged_at for p in people}, "final": evaluations[-1],
              "teacher_seed": teacher_seed(experiment, seed)}
    if recorded is not None:
        columns = list(history.columns)
        mine, theirs = history[columns].reset_index(drop=True), recorded[columns].reset_index(drop=True)
        result["identical"] = mine.equals(theirs)
        if not result["identical"]:
            rows = min(len(mine), len(theirs))
            unequal = ~(mine.iloc[:rows].eq(theirs.iloc[:rows]) | (mine.iloc[:rows].isna() & theirs.iloc[:rows].isna()))
            differing = unequal.any(axis=1)
            result["episode"] = int(differing.idxmax()) if differing.any() else rows
    return result
