"""``sgim teach``: one learner, scripted teachers and people, a web page to teach it from.

Any ``sgim run`` TOML works; an optional ``[human]`` table names the people and their settings::

    [human]
    names = ["human"]      # one HumanTeacher per name, next to the scripted teachers
    kappa = 4.0            # their cost κ (scripted teachers: learner.kappa_mimic / kappa_emulate)
    timeout = 120.0        # seconds a request waits before it is withdrawn
    budget = 50            # optional: the most demonstrations each gives (default: no limit)
    spacing = 100          # optional: movements between two requests to one person (default 0)
    spacing_seconds = 30   # optional: seconds between two requests to one person (default 0)
    presence = 30.0        # a person is asked only while their page has polled within this many seconds
                           # (0: always, page open or not; the default with one person; 30 with several)

The run is one (condition, seed) of the experiment: SGIM-ACTS (``sgim-acts``) by default. Its output
directory holds ``episodes.parquet`` and ``evaluations.parquet`` (as a sweep's records), one
``demonstrations/<name>.parquet`` per person, and the checkpoint: a stopped run (Ctrl-C) resumes with the
demonstrations given so far when the same command is run again (with another ``--timeout`` or ``presence``
if wished: only the settings that change what the learner does — the experiment, condition, seed, and each
person's name, κ, budget and spacing — must be the same). The run holds the directory's lock (as a sweep does)
from its start to the end of ``run``: a second ``sgim teach`` on the same ``--out`` is refused. A person's name
names their log file, so it is a plain name (letters, digits, ``_ . + -``), never a path. ``teach.json`` records
the session (experiment, condition, seed, people) so that ``sgim replay`` reruns it without them.

Several people: each name is a teacher of its own (``mimic:<name>``, ``emulate:<name>``), with its own URL. The
learner asks only the people whose page is open (``presence``, on by default with several people), so requests
go to whoever is there; a request for one person is shown only on their page and only they can answer it, and
each log records who answered. One person alone is asked whether their page is open or not (the request waits
for them until its timeout), unless ``presence`` is set.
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
from ..experiment.spec import Experiment, SpecError, environment_and_teachers, load_toml, teacher_names
from ..experiment.tomlfile import read_toml
from ..learner import SGIMACTS
from ..storage import atomic_write
from ..teacher import check_teacher_name
from ..teachers.human import DEFAULT_KAPPA, DEFAULT_TIMEOUT, HumanTeacher, RequestDesk, read_log
from .live import LiveView, snapshot
from .room import WATCH, Room, check_drawable
from .server import RoomServer

PUBLISH_EVERY = 0.25    # seconds between two snapshots of the live view while the learner runs alone
DEFAULT_PRESENCE = 30.0  # [ours] seconds since a page's last poll within which its person counts as present
SESSION = "teach.json"   # what sgim replay needs to rerun the session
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
    presence: float | None = None          # None: always present (``load`` sets 30 s with several people)

    def learner_settings(self) -> dict[str, Any]:
        """The settings that change what the learner does (the run's identity); timeout and presence do not."""
        return {"names": list(self.names), "kappa": self.kappa, "budget": self.budget, "spacing": self.spacing}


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
    presence = table.get("presence", DEFAULT_PRESENCE if len(names) > 1 else 0.0)
    if isinstance(presence, bool) or not isinstance(presence, int | float) or not presence >= 0:
        raise SpecError(f"human.presence = {presence!r} is invalid: expected seconds >= 0 (0: always present)")
    humans = Humans(tuple(names), table.get("kappa", DEFAULT_KAPPA), table.get("timeout", DEFAULT_TIMEOUT),
                    table.get("budget"), table.get("spacing", 0), table.get("spacing_seconds", 0.0),
                    float(presence) or None)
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
                                        humans.spacing, humans.spacing_seconds, humans.presence)
                           for name in humans.names]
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
        config = self.experiment.condition_config(condition, *teacher_names(teachers))
        blob = json.dumps({"run": self.experiment.run_hash(condition), "humans": humans.learner_settings()},
                          sort_keys=True)
        self.run_hash = hashlib.sha256(blob.encode()).hexdigest()[:16]
        self.env, self.settings = env, humans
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
        atomic_write(self.out / SESSION, lambda tmp: Path(tmp).write_text(json.dumps(self.session(), indent=1)))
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
                raise SpecError(f"{self.out} holds another teaching run (its checkpoint does not match this one: "
                                f"{self._difference()}): use --force to discard it, or choose another --out")
            learner = SGIMACTS(env, teachers, config, seed=self.experiment.seed_sequence(condition, seed),
                               condition=condition, seed_label=seed)
            self.evaluations = [evaluation_row(learner, env)]
        else:
            self._restore_logs(learner)
        return learner

    def _difference(self) -> str:
        """What differs from the session recorded in ``out`` (its ``teach.json``), in words."""
        try:
            old = json.loads((self.out / SESSION).read_text())
        except (OSError, ValueError):
            return "its experiment, condition, seed or [human] names, kappa, budget or spacing differ"
        mine = self.session()
        keys = [k for k in ("condition", "seed") if old.get(k) != mine[k]]
        keys += [f"experiment.{k}" for k in mine["experiment"] if old.get("experiment", {}).get(k) != mine[
            "experiment"][k]]
        keys += [f"human.{k}" for k, v in mine["learner_humans"].items() if old.get("learner_humans", {}).get(k) != v]
        return f"{', '.join(keys) or 'the sgim version'} differ"

    def session(self) -> dict[str, Any]:
        """What ``teach.json`` holds: everything ``sgim replay`` needs to rerun this session."""
        return {"experiment": self.experiment.to_dict(), "condition": self.condition, "seed": self.seed,
                "humans": dataclasses.asdict(self.settings), "learner_humans": self.settings.learner_settings(),
                "run_hash": self.run_hash}

    def close(self) -> None:
        """Release the output directory (``run`` does, once everything is saved)."""
        self._lock.close()

    def _restore_logs(self, learner: SGIMACTS) -> None:
        """Give each person back the requests and absences the checkpoint knows (later ones belong to unsaved
        episodes)."""
        asked = learner.history["teacher"].value_counts().to_dict()
        for human in self.humans:
            path = self.log_path(human.name)
            human.log, meta = read_log(path) if path.exists() else ([], {"unavailable": []})
            human.unavailable = [list(span) for span in meta["unavailable"]]
            self.dropped += len(human.truncate(int(asked.get(human.name, 0)), learner.movements))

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
    names = tuple(h.name for h in teaching.humans)
    room = Room(teaching.env, teaching.desk, teaching.live, names, teaching.settings.presence)
    try:
        server = RoomServer(room, host, port)
    except OSError as exc:
        teaching.close()
        raise SpecError(f"cannot listen on {host}:{port} ({exc.strerror or exc})") from None
    thread = threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.2}, daemon=True)
    thread.start()
    for name in names:
        announce(f"open {server.urls[name]}" if len(names) == 1 else f"{name}: open {server.urls[name]}")
    announce(f"watch only: {server.urls[WATCH]}")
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
