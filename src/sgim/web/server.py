"""The web room's HTTP server: one page, a JSON API, and nothing it receives is trusted.

A standard-library ``ThreadingHTTPServer``; the page polls ``/api/state`` (no websockets, no extra
dependency). Every request must carry the room's token (``?token=`` for the page and its assets, the
``X-Sgim-Token`` header for the API), a ``Host`` header naming this server and, when present, an
``Origin`` of this server (DNS rebinding and cross-site requests are refused with 403). GET never changes
anything. POST bodies are JSON objects of at most ``MAX_BODY`` bytes, validated field by field (shape,
finite, in bounds) before anything else looks at them; a bad one gets a 4xx with a one-line message, never
a traceback, and nothing is ever evaluated or unpickled.

No client can hold the server: a connection silent for ``IDLE_SECONDS`` is closed (the socket's timeout),
one whose request takes longer than ``REQUEST_SECONDS`` in all (a slowloris trickling its headers, a body
shorter than its Content-Length) is shut down, and at most ``MAX_CONNECTIONS`` are served at once (more are
closed at once). A client that drops its connection is no error: nothing is printed.

    GET  /                 the page                      GET  /api/state    live view and pending request
    GET  /static/<asset>   its script and style sheet    GET  /api/scene    what the environment draws
    POST /api/preview      {"trace", "options"}: the fitted θ, its outcome and animation (no state change)
    POST /api/answer       {"request", "trace", "options"}: demonstrate (idempotent)
    POST /api/decline      {"request"}: decline (idempotent)
"""

from __future__ import annotations

import contextlib
import json
import secrets
import socket
import sys
import threading
import time
from collections.abc import Callable
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any
from urllib.parse import parse_qs, urlsplit

import numpy as np

from ..checks import number
from ..environment import CheckedEnvironment
from ..teachers.human import RequestDesk, RequestError

MAX_BODY = 64 * 1024        # bytes of a POST body: a trace of MAX_POINTS points fits with room to spare
MAX_POINTS = 1000
MAX_SPAN = 600.0            # seconds a trace may last
IDLE_SECONDS = 10.0         # a connection silent this long is closed (the page polls every second or so)
REQUEST_SECONDS = 30.0      # the longest a connection may take over one request, from waiting for it to answering
MAX_CONNECTIONS = 32        # served at once: the page needs two or three
DRAWING = ("sketch", "sketch_scene", "sketch_outcome", "fit_sketch")
ASSETS = {"app.js": "text/javascript", "app.css": "text/css"}
CSP = ("default-src 'none'; script-src 'self'; style-src 'self'; connect-src 'self'; img-src 'self' data:; "
       "frame-ancestors 'none'; base-uri 'none'; form-action 'none'")


class HTTPError(Exception):
    """An answer other than 200, with its one-line message."""

    def __init__(self, status: int, message: str):
        self.status, self.message = status, message
        super().__init__(status, message)          # every argument in args: the error survives pickling

    def __str__(self) -> str:
        return self.message


def check_drawable(env: Any) -> None:
    """``TypeError`` unless the environment provides what the page draws with (see docs/your-own-environment.md)."""
    missing = [name for name in DRAWING if not callable(getattr(env, name, None))]
    if missing:
        raise TypeError(f"environment {type(env).__name__} cannot be demonstrated on the page: it has no "
                        f"{', '.join(missing)} (see 'Drawing' in docs/your-own-environment.md)")


def _polylines(lines: Any) -> list[list[list[float]]]:
    return [[[float(x), float(y)] for x, y in line] for line in lines]


class Room:
    """What the server serves: the environment's drawings, the desk of requests and the live view."""

    def __init__(self, env: Any, desk: RequestDesk, live: Callable[[], dict[str, Any]], token: str | None = None):
        check_drawable(env)
        self.env, self.desk, self.live = env, desk, live
        self.checked = CheckedEnvironment(env)
        self.token = token or secrets.token_urlsafe(24)
        scene = env.sketch_scene()
        self.options = {o["name"]: o for o in scene.get("options", [])}
        rest = env.sketch(self.checked.policy_space.low + self.checked.policy_space.width / 2)[0]
        self.scene = {"view": [float(v) for v in scene["view"]], "still": _polylines(scene["still"]),
                      "rest": _polylines(rest), "handle": scene.get("handle"), "options": list(self.options.values()),
                      "spaces": list(self.checked.outcome_spaces)}
        self.hosts: set[str] | None = set()        # the Host headers accepted (None: any), set by RoomServer

    # -- GET --------------------------------------------------------------------------------------------

    def state(self) -> dict[str, Any]:
        """The live view, and the pending request with its goal drawn."""
        request = self.desk.pending()
        pending = None
        if request is not None:
            pending = {**request.public(),
                       "drawing": _polylines(self.env.sketch_outcome(request.space, np.array(request.goal))),
                       "options": {n: request.space in o.get("default_for", []) for n, o in self.options.items()}}
        return {**self.live(), "request": pending}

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

    def preview(self, body: dict[str, Any]) -> dict[str, Any]:
        """What the drawn movement really does, computed by the environment's own ``execute``."""
        _keys(body, {"trace", "options"}, "body")
        theta, _ = self._fit(body)
        outcomes = self.checked.execute(theta)
        return {"theta": theta.tolist(), "outcomes": {k: v.tolist() for k, v in outcomes.items()},
                "frames": [_polylines(frame) for frame in self.env.sketch(theta)],
                "drawing": {k: _polylines(self.env.sketch_outcome(k, v)) for k, v in outcomes.items()}}

    def answer(self, body: dict[str, Any]) -> dict[str, Any]:
        """Demonstrate for a request; the same answer twice is taken once."""
        _keys(body, {"request", "trace", "options"}, "body")
        request = self._request(body)
        theta, trace = self._fit(body)
        if not self.checked.execute(theta):
            raise HTTPError(422, "this movement produces no outcome; draw it again")
        return self._resolve(lambda: self.desk.answer(request, theta, trace), request, "answered")

    def decline(self, body: dict[str, Any]) -> dict[str, Any]:
        """Decline a request (idempotent)."""
        _keys(body, {"request"}, "body")
        request = self._request(body)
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


def _reject_constant(name: str) -> None:
    raise ValueError(f"{name} is not a number")


class Handler(BaseHTTPRequestHandler):
    """One HTTP request to the room (``server.room``)."""

    server_version = "sgim"
    sys_version = ""
    protocol_version = "HTTP/1.1"
    timeout = IDLE_SECONDS          # on the socket: every read and write

    def setup(self) -> None:
        """Apply the server's idle timeout (tests lower it) to this connection's socket."""
        self.timeout = self.server.idle
        super().setup()

    def handle_one_request(self) -> None:
        """One request, under the server's deadline (``REQUEST_SECONDS`` from waiting for it to answering)."""
        self.server.watch(self.connection)
        try:
            super().handle_one_request()
        finally:
            self.server.unwatch(self.connection)

    def log_message(self, format: str, *args: Any) -> None:
        """Quiet: the terminal belongs to the person's run."""

    def _send(self, status: int, body: bytes, kind: str, extra: dict[str, str] | None = None) -> None:
        self.send_response(status)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        for key, value in (extra or {}).items():
            self.send_header(key, value)
        self.end_headers()
        try:
            self.wfile.write(body)
        except (ConnectionError, TimeoutError):   # the client left: nothing to answer, nothing to print
            self.close_connection = True

    def _json(self, status: int, value: Any) -> None:
        self._send(status, json.dumps(value, allow_nan=False).encode(), "application/json")

    def _guard(self) -> tuple[str, dict[str, list[str]]]:
        room: Room = self.server.room
        host = self.headers.get("Host", "")
        if room.hosts is not None and host not in room.hosts:
            raise HTTPError(403, f"unexpected Host {host[:80]!r}")
        origin = self.headers.get("Origin")
        if origin is not None and origin != f"http://{host}":
            raise HTTPError(403, f"cross-origin request from {origin[:80]!r} refused")
        url = urlsplit(self.path)
        query = parse_qs(url.query)
        token = self.headers.get("X-Sgim-Token") or (query.get("token") or [""])[0]
        if not secrets.compare_digest(token.encode(), room.token.encode()):
            raise HTTPError(403, "missing or wrong token: open the URL that sgim teach printed")
        return url.path, query

    def _handle(self, method: str) -> None:
        try:
            path, _ = self._guard()
            room: Room = self.server.room
            if method == "GET":
                self._get(room, path)
            elif method == "POST":
                routes = {"/api/preview": room.preview, "/api/answer": room.answer, "/api/decline": room.decline}
                if path not in routes:
                    raise HTTPError(404 if not path.startswith("/api/") else 405, f"no POST {path[:80]}")
                self._json(200, routes[path](self._body()))
            else:
                raise HTTPError(405, f"{method} is not allowed")
        except HTTPError as exc:
            self.close_connection = True              # an unread body must not be parsed as a next request
            self._json(exc.status, {"error": str(exc)})
        except (ConnectionError, TimeoutError):       # the client left or stalled mid-request
            self.close_connection = True
        except Exception as exc:                      # a bug of ours: say so in one line, keep serving
            self.close_connection = True
            print(f"sgim teach: internal error on {method} {self.path[:80]}: {type(exc).__name__}: {exc}",
                  file=sys.stderr)
            self._json(500, {"error": f"internal error ({type(exc).__name__})"})

    def _get(self, room: Room, path: str) -> None:
        if path == "/":
            page = resources.files(__package__).joinpath("static/index.html").read_text()
            self._send(200, page.replace("__TOKEN__", room.token).encode(), "text/html; charset=utf-8",
                       {"Content-Security-Policy": CSP, "Referrer-Policy": "no-referrer"})
        elif path.startswith("/static/") and path[len("/static/"):] in ASSETS:
            name = path[len("/static/"):]
            body = resources.files(__package__).joinpath(f"static/{name}").read_bytes()
            self._send(200, body, f"{ASSETS[name]}; charset=utf-8")
        elif path == "/api/state":
            self._json(200, room.state())
        elif path == "/api/scene":
            self._json(200, room.scene)
        else:
            raise HTTPError(404, f"no GET {path[:80]}")

    def _body(self) -> dict[str, Any]:
        if not self.headers.get("Content-Type", "").split(";")[0].strip() == "application/json":
            raise HTTPError(415, "expected Content-Type: application/json")
        length = self.headers.get("Content-Length")
        if length is None:
            raise HTTPError(411, "Content-Length required")
        if not length.isdigit():
            raise HTTPError(400, "bad Content-Length")
        if int(length) > MAX_BODY:
            self.close_connection = True
            raise HTTPError(413, f"body larger than {MAX_BODY} bytes")
        raw = self.rfile.read(int(length))
        try:
            body = json.loads(raw.decode("utf-8"), parse_constant=_reject_constant)
        except (UnicodeDecodeError, ValueError, RecursionError) as exc:
            raise HTTPError(400, f"body is not valid JSON ({str(exc)[:80]})") from None
        if not isinstance(body, dict):
            raise HTTPError(400, "body: expected a JSON object")
        return body

    def do_GET(self) -> None:
        """GET: the page, its assets, the state and the scene."""
        self._handle("GET")

    def do_POST(self) -> None:
        """POST: preview, answer, decline."""
        self._handle("POST")

    def do_PUT(self) -> None:
        """Refused (405)."""
        self._handle("PUT")

    def do_DELETE(self) -> None:
        """Refused (405)."""
        self._handle("DELETE")


class RoomServer(ThreadingHTTPServer):
    """A threading HTTP server bound to one ``Room``; ``url`` is what the person opens."""

    daemon_threads = True

    def __init__(self, room: Room, host: str = "127.0.0.1", port: int = 0, idle: float = IDLE_SECONDS,
                 deadline: float = REQUEST_SECONDS, connections: int = MAX_CONNECTIONS):
        super().__init__((host, port), Handler)
        self.room, self.idle, self.deadline = room, idle, deadline
        self._slots = threading.BoundedSemaphore(connections)
        self._watched: dict[socket.socket, float] = {}
        self._watching = threading.Lock()
        self.refused = 0                           # connections closed at once: every slot was taken
        bound = self.server_address[1]
        loopback = host in ("127.0.0.1", "localhost")
        names = {host, "127.0.0.1", "localhost"} if loopback else {host}
        # bound to every interface, the server cannot know the name it is reached by: the token still guards it
        room.hosts = None if host in ("0.0.0.0", "::", "") else {f"{name}:{bound}" for name in names}
        self.url = f"http://{'127.0.0.1' if loopback else host}:{bound}/?token={room.token}"

    def process_request(self, request: Any, client_address: Any) -> None:
        """Serve a connection in its own thread if a slot is free; otherwise close it at once."""
        if not self._slots.acquire(blocking=False):
            self.refused += 1
            self.shutdown_request(request)
            return
        try:
            super().process_request(request, client_address)
        except BaseException:
            self._slots.release()
            raise

    def process_request_thread(self, request: Any, client_address: Any) -> None:
        """The connection's thread; its slot is freed when it ends."""
        try:
            super().process_request_thread(request, client_address)
        finally:
            self._slots.release()

    def watch(self, connection: socket.socket) -> None:
        """Start the deadline of a connection's next request."""
        with self._watching:
            self._watched[connection] = time.monotonic() + self.deadline

    def unwatch(self, connection: socket.socket) -> None:
        """A request is answered: no deadline until the next one."""
        with self._watching:
            self._watched.pop(connection, None)

    def service_actions(self) -> None:
        """Between two polls of ``serve_forever``: shut down the connections past their deadline (their
        threads then read the end of the stream and finish)."""
        now = time.monotonic()
        with self._watching:
            late = [c for c, deadline in self._watched.items() if deadline < now]
            for connection in late:
                del self._watched[connection]
        for connection in late:
            with contextlib.suppress(OSError):
                connection.shutdown(socket.SHUT_RDWR)

    def handle_error(self, request: Any, client_address: Any) -> None:
        """A connection's thread failed: silent when the client left, one line otherwise (never a traceback)."""
        error = sys.exc_info()[1]
        if isinstance(error, OSError | ValueError):            # reset, broken pipe, timeout, a garbled stream
            return
        print(f"sgim teach: connection from {client_address[0]}: {type(error).__name__}: {error}", file=sys.stderr)
