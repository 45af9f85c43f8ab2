"""What the web room serves: the environment's scene, the people's requests, previews, answers and the live view.

Nothing here speaks HTTP (``server``) and nothing is trusted: every trace is validated field by field before the
environment sees it, and whatever the environment returns for drawing is checked once (``scene_of``).

People: each person has a token, so a URL of their own; whoever holds it is that person. The room marks a person
present while their page polls (``desk.seen``) and absent when it closes (``desk.leave``), shows each person only
their own pending request (and who else is being asked), and refuses an answer from anyone but the person asked.
A watch token shows the live view to someone who teaches nothing.
"""

from __future__ import annotations

import math
import secrets
from collections.abc import Callable
from typing import Any

import numpy as np

from ..checks import number
from ..environment import CheckedEnvironment
from ..teachers.human import RequestDesk, RequestError

MAX_POINTS = 1000
MAX_SPAN = 600.0            # seconds a trace may last
DRAWING = ("sketch", "sketch_scene", "sketch_outcome", "fit_sketch")
OPTIONAL = ("sketch_trail", "sketch_handles")
WATCH = ""                  # the person a watch token stands for: nobody


class HTTPError(Exception):
    """An answer other than 200, with its one-line message."""

    def __init__(self, status: int, message: str):
        self.status, self.message = status, message
        super().__init__(status, message)          # every argument in args: the error survives pickling

    def __str__(self) -> str:
        return self.message


def _polylines(lines: Any) -> list[list[list[float]]]:
    return [[[float(x), float(y)] for x, y in line] for line in lines]


def _box(value: Any, name: str) -> list[float]:
    box = [float(v) for v in value]
    if len(box) != 4 or not all(math.isfinite(v) for v in box) or not (box[0] < box[2] and box[1] < box[3]):
        raise ValueError(f"{name} must be (x0, y0, x1, y1) with x0 < x1 and y0 < y1, got {value!r}")
    return box


def scene_of(env: Any) -> dict[str, Any]:
    """The environment's scene as the page draws it, checked (``TypeError`` naming what is missing or wrong)."""
    missing = [name for name in DRAWING if not callable(getattr(env, name, None))]
    if missing:
        raise TypeError(f"environment {type(env).__name__} cannot be demonstrated on the page: it has no "
                        f"{', '.join(missing)} (see 'Drawing' in docs/your-own-environment.md)")
    try:
        scene = env.sketch_scene()
        view = _box(scene["view"], "view")
        out = {"view": view, "focus": _box(scene.get("focus", view), "focus"), "still": _polylines(scene["still"]),
               "handle": scene.get("handle"), "options": [dict(o) for o in scene.get("options", [])],
               "axes": {k: str(v) for k, v in scene.get("axes", {"x": "x", "y": "y"}).items()},
               "outcomes": {str(k): dict(v) for k, v in scene.get("outcomes", {}).items()},
               "hint": str(scene.get("hint", "")), "aim": None}
        aim = scene.get("aim")
        if aim is not None:
            out["aim"] = {**aim, "points": _polylines([aim["points"]])[0]}
            if aim["option"] not in {o["name"] for o in out["options"]}:
                raise ValueError(f"aim.option {aim['option']!r} is none of the options")
    except (KeyError, TypeError, ValueError) as exc:
        raise TypeError(f"environment {type(env).__name__}: sketch_scene() is invalid ({type(exc).__name__}: "
                        f"{exc}; see 'Drawing' in docs/your-own-environment.md)") from None
    return out


def check_drawable(env: Any) -> None:
    """``TypeError`` unless the environment provides what the page draws with (see docs/your-own-environment.md)."""
    scene_of(env)


class Room:
    """The environment's drawings, the desk of requests, the live view, and who may do what (by token).

    Args:
        env, desk, live: the environment, the requests' desk, and the callable returning the live view.
        people: the people's names, each given a token (``tokens``: token → name, ``WATCH`` for the watch token).
        presence: the seconds within which a person seen counts as present (None: presence is not tracked).
    """

    def __init__(self, env: Any, desk: RequestDesk, live: Callable[[], dict[str, Any]], people: tuple[str, ...] = (),
                 presence: float | None = None):
        self.env, self.desk, self.live = env, desk, live
        self.checked = CheckedEnvironment(env)
        scene = scene_of(env)
        self.options = {o["name"]: o for o in scene["options"]}
        rest = env.sketch(self.checked.policy_space.low + self.checked.policy_space.width / 2)[0]
        self.scene = {**scene, "rest": _polylines(rest), "spaces": list(self.checked.outcome_spaces)}
        self.people, self.presence = tuple(people), presence
        self.tokens = {secrets.token_urlsafe(24): name for name in (*self.people, WATCH)}
        self.hosts: set[str] | None = set()        # the Host headers accepted (None: any), set by RoomServer

    def token_of(self, person: str) -> str:
        """The token of ``person`` (``WATCH``: the watch token)."""
        return next(token for token, name in self.tokens.items() if name == person)

    def person(self, token: str) -> str | None:
        """Whom a token stands for (``WATCH`` for the watch token), None for a wrong one (compared in constant time)."""
        found = None
        for known, name in self.tokens.items():
            if secrets.compare_digest(token.encode(), known.encode()):
                found = name
        return found

    # -- GET --------------------------------------------------------------------------------------------

    def state(self, person: str) -> dict[str, Any]:
        """The live view, who is there, the request history, and the pending request when it is ``person``'s."""
        if person != WATCH:
            self.desk.seen(person)
        request = self.desk.pending()
        pending = None
        if request is not None and request.teacher == person:
            pending = {**request.public(),
                       "drawing": _polylines(self.env.sketch_outcome(request.space, np.array(request.goal))),
                       "options": {n: request.space in o.get("default_for", []) for n, o in self.options.items()}}
        return {**self.live(), "request": pending, "you": person or None, "people": list(self.people),
                "asking": request.teacher if request is not None else None,
                "present": {name: self.desk.present(name, self.presence) if self.presence else None
                            for name in self.people},
                "history": self.desk.history()}

    def leave(self, person: str) -> dict[str, Any]:
        """``person`` closed their page."""
        if person != WATCH:
            self.desk.leave(person)
        return {"left": person}

    # -- POST -------------------------------------------------------------------------------------------

    def _trace(self, body: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, dict[str, bool]]:
        trace = _field(body, "trace", dict)
        _keys(trace, {"points", "times"}, "trace")
        points = _numbers(_field(trace, "points", list, "trace."), "trace.points", (2,))
        times = _numbers(_field(trace, "times", list, "trace."), "trace.times", ())
        if not 2 <= len(points) <= MAX_POINTS:
            raise HTTPError(400, f"trace.points: expected 2 to {MAX_POINTS} points, got {len(points)}")
        if times.shape != (len(points),):
            raise HTTPError(400, f"trace.times: expected one time per point ({len(points)}), got {len(times)}")
        if np.any(np.diff(times) < 0) or times[-1] - times[0] > MAX_SPAN:
            raise HTTPError(400, f"trace.times: expected non-decreasing times spanning at most {MAX_SPAN:g} s")
        x0, y0, x1, y1 = self.scene["view"]
        w, h = x1 - x0, y1 - y0
        if np.any(points[:, 0] < x0 - w) or np.any(points[:, 0] > x1 + w) or np.any(points[:, 1] < y0 - h) \
                or np.any(points[:, 1] > y1 + h):
            raise HTTPError(400, "trace.points: a point lies far outside the scene")
        options = body.get("options", {})
        if not isinstance(options, dict):
            raise HTTPError(400, "options: expected an object of name: true/false")
        for name, value in options.items():
            if name not in self.options or not isinstance(value, bool):
                raise HTTPError(400, f"options.{name}: expected one of {sorted(self.options) or 'none'}, true/false")
        return points, times, options

    def _fit(self, body: dict[str, Any]) -> tuple[np.ndarray, dict[str, Any]]:
        points, times, options = self._trace(body)
        try:
            theta = np.asarray(self.env.fit_sketch(points, times, **options), dtype=float)
        except ValueError as exc:                     # the environment's own word on a trace it cannot fit
            raise HTTPError(422, f"this trace cannot be fitted: {str(exc)[:200]}") from None
        space = self.checked.policy_space
        if theta.shape != (space.dim,) or not np.all(np.isfinite(theta)) or not space.contains(theta):
            raise HTTPError(422, "this trace gives no policy inside the policy box; draw it again")
        trace = {"points": points.tolist(), "times": times.tolist(), "options": options}
        return theta, trace

    def preview(self, person: str, body: dict[str, Any]) -> dict[str, Any]:
        """What the drawn movement really does, computed by the environment's own ``execute``; with ``request``,
        how far its outcome is from that request's goal (in the space's units, and normalised)."""
        _keys(body, {"trace", "options", "request"}, "body")
        goal = None
        if "request" in body:
            asked = self.desk.get(self._request(body))
            goal = (asked.space, np.array(asked.goal)) if asked is not None else None
        theta, trace = self._fit(body)
        outcomes = self.checked.execute(theta)
        out = {"theta": theta.tolist(), "outcomes": {k: v.tolist() for k, v in outcomes.items()},
               "frames": [_polylines(frame) for frame in self.env.sketch(theta)],
               "drawing": {k: _polylines(self.env.sketch_outcome(k, v)) for k, v in outcomes.items()},
               "trail": _polylines(self.env.sketch_trail(theta)) if callable(getattr(self.env, "sketch_trail", None))
               else [], "handles": None, "distance": None}
        aim = self.scene["aim"]
        if aim is not None and trace["options"].get(aim["option"]) and callable(getattr(self.env, "sketch_handles",
                                                                                       None)):
            out["handles"] = _polylines([self.env.sketch_handles(theta)])[0]
        if goal is not None:
            space, value = goal
            target = self.checked.outcome_spaces[space]
            produced = outcomes.get(space)
            out["distance"] = {"space": space, "goal": value.tolist(), "produced": produced is not None} | (
                {"value": float(np.linalg.norm(target.difference(produced, value))),
                 "normalised": float(target.distance(produced, value)),
                 "difference": target.difference(produced, value).tolist()} if produced is not None else {})
        return out

    def _mine(self, person: str, request_id: str) -> None:
        if person == WATCH:
            raise HTTPError(403, "this page only watches: open a person's URL to teach")
        request = self.desk.get(request_id)
        if request is not None and request.teacher != person:
            raise HTTPError(403, f"request {request_id} is for {request.teacher}, not for {person}")

    def answer(self, person: str, body: dict[str, Any]) -> dict[str, Any]:
        """Demonstrate for one's own request; the same answer twice is taken once."""
        _keys(body, {"request", "trace", "options"}, "body")
        request = self._request(body)
        self._mine(person, request)
        theta, trace = self._fit(body)
        if not self.checked.execute(theta):
            raise HTTPError(422, "this movement produces no outcome; draw it again")
        return self._resolve(lambda: self.desk.answer(request, theta, trace), request, "answered")

    def decline(self, person: str, body: dict[str, Any]) -> dict[str, Any]:
        """Decline one's own request (idempotent)."""
        _keys(body, {"request"}, "body")
        request = self._request(body)
        self._mine(person, request)
        return self._resolve(lambda: self.desk.decline(request), request, "declined")

    def _request(self, body: dict[str, Any]) -> str:
        request = _field(body, "request", str)
        if not 0 < len(request) <= 80:
            raise HTTPError(400, "request: expected a request id")
        return request

    def _resolve(self, act: Callable[[], bool], request: str, status: str) -> dict[str, Any]:
        try:
            fresh = act()
        except RequestError as exc:
            raise HTTPError(404 if exc.missing else 409, str(exc)) from None
        return {"request": request, "status": status, "already": not fresh}


def _field(body: dict[str, Any], name: str, kind: type, where: str = "") -> Any:
    value = body.get(name)
    if not isinstance(value, kind) or isinstance(value, bool):
        expected = {str: "a string", dict: "an object", list: "a list"}[kind]
        raise HTTPError(400, f"{where}{name}: expected {expected}")
    return value


def _keys(body: dict[str, Any], allowed: set[str], where: str) -> None:
    unknown = sorted(set(body) - allowed)
    if unknown:
        raise HTTPError(400, f"{where}: unknown field {unknown[0]!r}; expected {', '.join(sorted(allowed))}")


def _numbers(values: list, name: str, inner: tuple[int, ...]) -> np.ndarray:
    """A list of finite numbers (or of fixed-size lists of them) as an array; 400 otherwise."""
    def ok(v: Any) -> bool:
        try:
            number(v, name)
        except ValueError:
            return False
        return True

    if inner:
        good = all(isinstance(v, list) and len(v) == inner[0] and all(ok(x) for x in v) for v in values)
    else:
        good = all(ok(v) for v in values)
    if not good:
        shape = f"[{', '.join(['number'] * inner[0])}] pairs" if inner else "numbers"
        raise HTTPError(400, f"{name}: expected a list of finite {shape}")
    return np.array(values, dtype=float).reshape(-1, *inner)
