"""``sgim teach``: one learner, scripted teachers and people, a web page to teach it from.

Any ``sgim run`` TOML works; an optional ``[human]`` table names the people and their settings::

    [human]
    names = ["human"]      # one HumanTeacher per name, next to the scripted teachers
    kappa = 4.0            # their cost κ (scripted teachers: learner.kappa_mimic / kappa_emulate)
    timeout = 120.0        # seconds a request waits before it is withdrawn
    budget = 50            # optional: the most demonstrations each gives (default: no limit)
    spacing = 100          # optional: movements between two requests to one person (default 0)
    spacing_seconds = 30   # optional: seconds between two requests to one person (default 0)

The run is one (condition, seed) of the experiment: SGIM-ACTS (``sgim-acts``) by default. Its output
directory holds ``episodes.parquet`` and ``evaluations.parquet`` (as a sweep's records), one
``demonstrations/<name>.parquet`` per person, and the checkpoint: a stopped run (Ctrl-C) resumes with the
demonstrations given so far when the same command is run again. The run holds the directory's lock (as a
sweep does) from its start to the end of ``run``: a second ``sgim teach`` on the same ``--out`` is refused.
A person's name names their log file, so it is a plain name (letters, digits, ``_ . + -``), never a path.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import re
import signal
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..experiment import checkpoint
from ..experiment.lifecycle import output_lock
from ..experiment.records import write_record
from ..experiment.runner import evaluation_row, output_directory
from ..experiment.spec import Experiment, SpecError, environment_and_teachers, load_toml
from ..experiment.tomlfile import read_toml
from ..learner import SGIMACTS
from ..teacher import check_teacher_name
from ..teachers.human import DEFAULT_KAPPA, DEFAULT_TIMEOUT, HumanTeacher, RequestDesk, read_log
from .live import LiveView, snapshot
from .server import Room, RoomServer, check_drawable

PUBLISH_EVERY = 0.25    # seconds between two snapshots of the live view while the learner runs alone
CHECKPOINT_EVERY = 100  # movements between two checkpoints (and after every request to a person)
NAME = re.compile(r"\w[\w.+-]{0,63}")       # a person's name: it names demonstrations/<name>.parquet


@dataclass(frozen=True)
class Humans:
    """The people of a teaching run, and their settings."""

    names: tuple[str, ...] = ("human",)
    kappa: float = DEFAULT_KAPPA
    timeout: float = DEFAULT_TIMEOUT
    budget: int | None = None
    spacing: int = 0
    spacing_seconds: float = 0.0


def load(config: Path | None) -> tuple[Experiment, Path, Humans]:
    """The experiment, output directory and people of ``sgim teach [CONFIG]``."""
    if config is None:
        return Experiment(conditions=("sgim-acts",), seeds=(0,), movements=2000, eval_every=100), \
            Path("results/teach"), Humans()
    experiment, out = load_toml(config)
    table = read_toml(config).get("human", {})
    names = table.get("names", list(Humans.names))
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise SpecError(f"human.names = {names!r} is invalid: expected a non-empty list of names")
    check_names(names)
    humans = Humans(tuple(names), table.get("kappa", DEFAULT_KAPPA), table.get("timeout", DEFAULT_TIMEOUT),
                    table.get("budget"), table.get("spacing", 0), table.get("spacing_seconds", 0.0))
    return experiment, out, humans


def check_names(names: list[str] | tuple[str, ...]) -> None:
    """``SpecError`` for a person's name that is not a plain name (a path, a ':', a control character)."""
    for name in names:
        try:
            check_teacher_name(name)            # a teacher's name first (no ':', no spaces)
        except ValueError as exc:
            raise SpecError(f"human: {exc}") from None
        if not NAME.fullmatch(name):
            raise SpecError(f"human.names: {name!r} is invalid: expected a name of at most 64 letters, digits, "
                            f"'_', '.', '+' or '-' (it names the file demonstrations/<name>.parquet)")


class Teaching:
    """One learner taught by scripted teachers and people; ``run`` learns, ``stop`` ends it cleanly."""

    def __init__(self, experiment: Experiment, out: Path, humans: Humans, condition: str = "sgim-acts", seed: int = 0,
                 force: bool = False):
        self.out = Path(out)
        check_names(humans.names)
        env, scripted = environment_and_teachers(experiment, seed)
        try:
            check_drawable(env)
        except TypeError as exc:
            raise SpecError(str(exc)) from None
        self.desk = RequestDesk()
        try:
            self.humans = [HumanTeacher(name, env, self.desk, humans.kappa, humans.timeout, humans.budget,
                                        humans.spacing, humans.spacing_seconds) for name in humans.names]
        except ValueError as exc:
            raise SpecError(f"human: {exc}") from None
        clash = sorted({h.name for h in self.humans} & {t.name for t in scripted})
        if clash or len(set(humans.names)) != len(humans.names):
            raise SpecError(f"human.names = {list(humans.names)} is invalid: expected distinct names, none of the "
                            f"scripted teachers' ({[t.name for t in scripted]})")
        teachers = [*scripted, *self.humans]
        entry = [c for c in experiment.conditions if (c if isinstance(c, str) else c.get("name")) == condition]
        try:                                            # keep a condition table (its strategies, its learner fields)
            self.experiment = dataclasses.replace(experiment, conditions=tuple(entry) or (condition,), seeds=(seed,))
        except SpecError as exc:
            raise SpecError(f"--condition/--seed: {exc}") from None
        self.condition, self.seed = condition, seed
        config = self.experiment.condition_config(condition, [t.name for t in teachers])
        blob = json.dumps({"run": self.experiment.run_hash(condition), "humans": dataclasses.asdict(humans)},
                          sort_keys=True)
        self.run_hash = hashlib.sha256(blob.encode()).hexdigest()[:16]
        self.env = env
        self.stem = self.out / "checkpoint"
        output_directory(self.out)
        self._lock = contextlib.ExitStack()
        self._lock.enter_context(output_lock(self.out, "teaching run"))
        try:
            learner = self._start(experiment, env, teachers, config, condition, seed, force)
        except BaseException:
            self.close()
            raise
        self.learner = learner
        self.live = LiveView()
        self.stopping = False
        self._published = 0.0
        self.publish("running", force=True)

    def _start(self, experiment: Experiment, env: Any, teachers: list, config: Any, condition: str, seed: int,
               force: bool) -> SGIMACTS:
        """The learner: resumed from the checkpoint, or new."""
        learner, self.evaluations = checkpoint.resume(self.stem, self.run_hash, env, teachers, config)
        self.resumed = learner is not None
        self.dropped = 0
        if learner is None:
            if (self.out / "demonstrations").exists() and not force:
                raise SpecError(f"{self.out} holds another teaching run (its checkpoint does not match this one): "
                                f"use --force to discard it, or choose another --out")
            learner = SGIMACTS(env, teachers, config, seed=self.experiment.seed_sequence(condition, seed),
                               condition=condition, seed_label=seed)
            self.evaluations = [evaluation_row(learner, env)]
        else:
            self._restore_logs(learner)
        return learner

    def close(self) -> None:
        """Release the output directory (``run`` does, once everything is saved)."""
        self._lock.close()

    def _restore_logs(self, learner: SGIMACTS) -> None:
        """Give each person back the requests the checkpoint knows (later ones belong to unsaved episodes)."""
        asked = learner.history["teacher"].value_counts().to_dict()
        for human in self.humans:
            path = self.log_path(human.name)
            human.log = read_log(path)[0] if path.exists() else []
            self.dropped += len(human.truncate(int(asked.get(human.name, 0))))

    def log_path(self, name: str) -> Path:
        """Where a person's demonstrations are recorded (always inside ``out/demonstrations``)."""
        folder = self.out / "demonstrations"
        path = folder / f"{name}.parquet"
        if path.parent != folder or not NAME.fullmatch(name):
            raise SpecError(f"human.names: {name!r} is not a plain name")
        return path

    def publish(self, status: str, force: bool = False) -> None:
        """Refresh the live view (at most every ``PUBLISH_EVERY`` s unless ``force``)."""
        now = time.monotonic()
        if force or now - self._published >= PUBLISH_EVERY:
            self._published = now
            self.live.publish(snapshot(self.learner, self.evaluations, self.experiment.movements, status))

    def stop(self) -> None:
        """End after the current episode: a pending request is withdrawn, the state saved (any thread)."""
        self.stopping = True
        self.desk.stop()

    def run(self) -> str:
        """Learn until the budget is spent or ``stop``; save everything; return 'finished' or 'stopped'."""
        try:
            return self._run()
        finally:
            self.close()

    def _run(self) -> str:
        learner, budget = self.learner, self.experiment.movements
        points = set(self.experiment.evaluation_points())
        names = {h.name for h in self.humans}
        saved = learner.movements
        while learner.movements < budget and not self.stopping:
            learner.run(min(learner.config.nb_actions, budget - learner.movements))
            asked = learner.records.column("teacher")[-1] in names
            if learner.movements in points:
                self.evaluations.append(evaluation_row(learner, self.env))
            if asked:
                self.save_logs()
            if asked or learner.movements - saved >= CHECKPOINT_EVERY:
                saved = learner.movements
                checkpoint.save(self.stem, self.run_hash, learner, self.evaluations)
            self.publish("running", force=asked)
        status = "finished" if learner.movements >= budget else "stopped"
        checkpoint.save(self.stem, self.run_hash, learner, self.evaluations)
        self.save_logs()
        self.save_records()
        self.publish(status, force=True)
        return status

    def save_logs(self) -> None:
        """Write every person's demonstration log."""
        for human in self.humans:
            human.save(self.log_path(human.name))

    def save_records(self) -> None:
        """Write the episodes and evaluations so far, as a sweep writes a run's."""
        import pandas as pd

        identity = {"condition": self.condition, "seed": self.seed, "run_hash": self.run_hash}
        write_record(self.out / "episodes.parquet", self.learner.history, identity)
        write_record(self.out / "evaluations.parquet", pd.DataFrame(self.evaluations), identity)


def serve(teaching: Teaching, host: str = "127.0.0.1", port: int = 0, announce: Any = print,
          linger: bool = False) -> str:
    """Serve the room while the learner runs in this thread; Ctrl-C stops cleanly (a second one at once).

    With ``linger``, a run that finished keeps its page open (the live view of the end) until Ctrl-C.
    """
    room = Room(teaching.env, teaching.desk, teaching.live)
    try:
        server = RoomServer(room, host, port)
    except OSError as exc:
        teaching.close()
        raise SpecError(f"cannot listen on {host}:{port} ({exc.strerror or exc})") from None
    thread = threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.2}, daemon=True)
    thread.start()
    announce(f"open {server.url}")
    previous = terminate = None

    def interrupt(signum: int, frame: Any) -> None:
        announce("stopping after this episode (Ctrl-C again to quit at once)")
        signal.signal(signal.SIGINT, previous)
        teaching.stop()

    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGINT, interrupt)
        terminate = signal.signal(signal.SIGTERM, interrupt)        # SIGTERM: as Ctrl-C, everything saved
    try:
        status = teaching.run()
        if linger and status == "finished" and previous is not None:
            closed = threading.Event()
            signal.signal(signal.SIGINT, lambda signum, frame: closed.set())
            signal.signal(signal.SIGTERM, lambda signum, frame: closed.set())
            announce(f"finished at {teaching.learner.movements} movements; the page stays open until Ctrl-C")
            while not closed.wait(0.5):
                pass
        return status
    finally:
        teaching.close()
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
            signal.signal(signal.SIGTERM, terminate)
        server.shutdown()
        server.server_close()
