"""A person as a teacher: requests on a desk, answered (or not) from outside the learner.

The learner calls ``HumanTeacher.demonstrate`` like any teacher's. The teacher posts a ``Request`` on a
``RequestDesk`` and waits for it to be answered, up to its ``timeout``. Whoever serves the person (the web
room of ``sgim teach``, a test, a script) reads ``desk.pending()`` and calls ``desk.answer`` or
``desk.decline``; nothing here knows about web servers. A request that is declined, or not answered in
time, or pending when the desk stops, yields no demonstration: the learner then explores autonomously for
that episode (see ``SGIMACTS.episode``).

Every request is logged, answered or not, so the run can be replayed without the person
(``sgim.teachers.ReplayTeacher``): one Parquet row per request, with the goal, the drawn trace, the
fitted θ and the outcome it produced.
"""

from __future__ import annotations

import json
import threading
import time
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from ..checks import number
from ..environment import CheckedEnvironment
from ..storage import atomic_write, read_parquet
from ..teacher import Demonstration, NoDemonstration, check_kappa, check_limits, check_teacher_name

DEFAULT_KAPPA = 4.0      # [unpublished] a person's time costs twice a script's (κ = 2): docs/decisions/person.md
DEFAULT_TIMEOUT = 120.0  # [unpublished] seconds a request waits before it is withdrawn
LOG_FORMAT = 1
#: a logged request's status → why it brought no demonstration (``sgim.NoDemonstration``)
NO_DEMONSTRATION_OF = {"declined": "declined", "withdrawn": "timed out", "stopped": "stopped",
                       "no-outcome": "no outcome"}
LOG_KEY = b"sgim-demonstrations"


class RequestError(ValueError):
    """An answer names a request that does not exist (``missing``) or is no longer pending (``gone``)."""

    def __init__(self, message: str, missing: bool = False):
        self.message, self.missing = message, missing
        super().__init__(message, missing)         # every argument in args: the error survives pickling

    def __str__(self) -> str:
        return self.message


@dataclass
class Request:
    """One request of a human teacher: demonstrate an outcome of type ``space`` near ``goal``."""

    id: str
    number: int
    teacher: str
    space: str
    goal: list[float]
    asked: float
    deadline: float
    status: str = "pending"
    answered: float = 0.0
    theta: list[float] | None = None
    trace: dict[str, Any] = field(default_factory=dict)

    def public(self) -> dict[str, Any]:
        """What a page may show of it (plain JSON values)."""
        return {"id": self.id, "number": self.number, "teacher": self.teacher, "space": self.space,
                "goal": self.goal, "status": self.status, "seconds_left": max(0.0, self.deadline - time.time())}


class RequestDesk:
    """The requests of every human teacher of one learner, safe to use from several threads.

    The learner is sequential, so at most one request is pending at a time. Answering and declining are
    idempotent: the same answer for the same request twice is accepted once and acknowledged twice.
    """

    def __init__(self) -> None:
        self._lock = threading.Condition()
        self._requests: dict[str, Request] = {}
        self._pending: Request | None = None
        self._stopped = False
        self.counts: dict[str, int] = {}

    def ask(self, teacher: str, space: str, goal: np.ndarray, timeout: float) -> Request:
        """Post a request and wait until it is answered, declined, withdrawn (timeout) or the desk stops."""
        with self._lock:
            number = self.counts.get(teacher, 0)
            self.counts[teacher] = number + 1
            now = time.time()
            request = Request(f"{teacher}-{number}", number, teacher, space, [float(v) for v in goal], now,
                              now + timeout)
            self._requests[request.id] = request
            if self._stopped:
                request.status = "stopped"
                return request
            self._pending = request
            self._lock.notify_all()
            end = time.monotonic() + timeout
            while request.status == "pending" and not self._stopped:
                left = end - time.monotonic()
                if left <= 0:
                    request.status = "withdrawn"
                    break
                self._lock.wait(min(left, 0.5))
            if request.status == "pending":
                request.status = "stopped"
            self._pending = None
            self._lock.notify_all()
            return request

    def pending(self) -> Request | None:
        """The request waiting for an answer, if any."""
        with self._lock:
            return self._pending

    def get(self, request_id: str) -> Request | None:
        """A request by id (any status)."""
        with self._lock:
            return self._requests.get(request_id)

    def _resolve(self, request_id: str, status: str, theta: list[float] | None, trace: dict[str, Any]) -> bool:
        with self._lock:
            request = self._requests.get(request_id)
            if request is None:
                raise RequestError(f"no request {request_id!r}", missing=True)
            if request.status == status and request.theta == theta and request.trace == trace:
                return False                                   # the same answer again: already taken
            if request.status != "pending":
                raise RequestError(f"request {request_id} is {request.status}, it can no longer be answered")
            request.status, request.theta, request.trace = status, theta, trace
            request.answered = time.time()
            self._lock.notify_all()
            return True

    def answer(self, request_id: str, theta: np.ndarray, trace: dict[str, Any]) -> bool:
        """Answer with a policy θ (and the trace it was fitted to); False when this exact answer was already taken."""
        return self._resolve(request_id, "answered", [float(v) for v in theta], trace)

    def decline(self, request_id: str) -> bool:
        """Decline a request; False when it was already declined."""
        return self._resolve(request_id, "declined", None, {})

    def stop(self) -> None:
        """Withdraw the pending request and refuse new ones (they return at once, as ``stopped``)."""
        with self._lock:
            self._stopped = True
            self._lock.notify_all()

    def wait_for_request(self, timeout: float) -> Request | None:
        """Block until a request is pending (for scripts and tests that play the person)."""
        end = time.monotonic() + timeout
        with self._lock:
            while self._pending is None and time.monotonic() < end:
                self._lock.wait(min(0.05, max(end - time.monotonic(), 0.0)))
            return self._pending


class HumanTeacher:
    """A teacher whose demonstrations come from a person, through a ``RequestDesk`` (a ``sgim.Demonstrator``).

    Args:
        name: used in strategy names (``"mimic:<name>"``).
        env: the environment (the person's θ is executed once to know its outcome, as a scripted teacher's).
        desk: where requests are posted (shared by the human teachers of one learner).
        kappa: this teacher's cost κ [unpublished, 4: above a scripted teacher's 2].
        timeout: seconds a request waits for an answer before it is withdrawn.
        budget, spacing, spacing_seconds: the most demonstrations this person gives, and the movements and
            seconds the learner lets pass between two requests (default: no limit; see ``sgim.requests``).
    """

    def __init__(self, name: str, env: Any, desk: RequestDesk, kappa: float = DEFAULT_KAPPA,
                 timeout: float = DEFAULT_TIMEOUT, budget: int | None = None, spacing: int = 0,
                 spacing_seconds: float = 0.0):
        self.name = check_teacher_name(name)
        self.kappa = check_kappa(name, kappa)
        self.budget, self.spacing, self.spacing_seconds = check_limits(name, budget, spacing, spacing_seconds)
        self.timeout = number(timeout, f"teacher {name}: timeout", low=0.0, low_open=True,
                              accepted="a positive number of seconds")
        self.desk = desk
        self.env = CheckedEnvironment(env)
        self.outcome_spaces = dict(self.env.outcome_spaces)
        self.log: list[dict[str, Any]] = []

    @property
    def spaces(self) -> list[str]:
        """Every outcome type: a person may demonstrate any."""
        return list(self.outcome_spaces)

    def __len__(self) -> int:
        return sum(row["status"] == "answered" for row in self.log)

    def demonstrate(self, space: str, goal: np.ndarray, rng: np.random.Generator
                    ) -> Demonstration | NoDemonstration:
        """Ask the person; ``NoDemonstration`` saying why when there is none. Draws nothing from ``rng``."""
        request = self.desk.ask(self.name, space, goal, self.timeout)
        demo = None
        if request.status == "answered":
            theta = np.array(request.theta)
            inside = theta.shape == (self.env.policy_space.dim,) and bool(self.env.policy_space.contains(theta))
            outcomes = self.env.execute(theta) if inside else {}       # never send a bad θ to the environment
            kind = space if space in outcomes else next(iter(outcomes), None)
            if kind is not None:
                demo = Demonstration(theta, kind, outcomes[kind], theta)
        row = log_row(request, self.name, demo)
        self.log.append(row)
        return demo if demo is not None else NoDemonstration(NO_DEMONSTRATION_OF[row["status"]])

    def truncate(self, n: int) -> list[dict[str, Any]]:
        """Keep the first ``n`` logged requests (those a checkpoint knows); return the rest."""
        dropped, self.log = self.log[n:], self.log[:n]
        self.desk.counts[self.name] = n
        return dropped

    def save(self, path: str | Path) -> None:
        """Write the log (every request so far) to Parquet, atomically."""
        write_log(Path(path), self.log, {"teacher": self.name, "kappa": self.kappa, "timeout": self.timeout,
                                         "budget": self.budget, "spacing": self.spacing,
                                         "spacing_seconds": self.spacing_seconds})

    def __repr__(self) -> str:
        return f"HumanTeacher({self.name!r}, kappa={self.kappa}, timeout={self.timeout}, {len(self)} demonstrations)"


def log_row(request: Request, teacher: str, demo: Demonstration | None) -> dict[str, Any]:
    """One row of a demonstration log."""
    trace = request.trace or {}
    points = np.asarray(trace.get("points", []), dtype=float).reshape(-1, 2)
    return {
        "teacher": teacher, "request": request.number, "id": request.id,
        "time": datetime.fromtimestamp(request.asked, UTC).isoformat(timespec="milliseconds"),
        "wait_seconds": (request.answered or time.time()) - request.asked,
        "space": request.space, "goal": list(request.goal),
        "status": request.status if demo is not None or request.status != "answered" else "no-outcome",
        "trace_x": points[:, 0].tolist(), "trace_y": points[:, 1].tolist(),
        "trace_t": [float(t) for t in trace.get("times", [])],
        "options": json.dumps(trace.get("options", {}), sort_keys=True),
        "theta": list(request.theta or []),
        "outcome_space": demo.space if demo is not None else "",
        "outcome": demo.outcome.tolist() if demo is not None else [],
    }


LOG_COLUMNS = ("teacher", "request", "id", "time", "wait_seconds", "space", "goal", "status", "trace_x", "trace_y",
               "trace_t", "options", "theta", "outcome_space", "outcome")


def write_log(path: Path, rows: list[dict[str, Any]], meta: dict[str, Any]) -> None:
    """A demonstration log as Parquet (lists of doubles stay exact), with the teacher's settings in metadata."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    doubles = pa.list_(pa.float64())
    schema = pa.schema([("teacher", pa.string()), ("request", pa.int64()), ("id", pa.string()), ("time", pa.string()),
                        ("wait_seconds", pa.float64()), ("space", pa.string()), ("goal", doubles),
                        ("status", pa.string()), ("trace_x", doubles), ("trace_y", doubles), ("trace_t", doubles),
                        ("options", pa.string()), ("theta", doubles), ("outcome_space", pa.string()),
                        ("outcome", doubles)])
    table = pa.Table.from_pylist([{k: row[k] for k in LOG_COLUMNS} for row in rows], schema=schema)
    table = table.replace_schema_metadata({LOG_KEY: json.dumps({**meta, "format": LOG_FORMAT}).encode()})
    atomic_write(path, lambda tmp: pq.write_table(table, tmp))


def read_log(path: str | Path) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """The rows (in request order) and settings of a demonstration log; ``ValueError`` naming a bad file."""
    path = Path(path)
    table = read_parquet(path, ValueError, "no such demonstration log")
    raw = (table.schema.metadata or {}).get(LOG_KEY)
    if raw is None or set(LOG_COLUMNS) - set(table.column_names):
        raise ValueError(f"{path}: a Parquet file, but not an sgim demonstration log")
    meta = json.loads(raw)
    rows = sorted(table.to_pylist(), key=lambda row: row["request"])
    return rows, meta
