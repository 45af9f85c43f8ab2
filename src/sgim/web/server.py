"""The web room's HTTP server: one page, a JSON API, and nothing it receives is trusted.

A standard-library ``ThreadingHTTPServer``; the page polls ``/api/state`` (no websockets, no extra
dependency). Every request must carry a token of the room (``?token=`` for the page and its assets, the
``X-Sgim-Token`` header for the API): each person has their own (their URL), and a watch token shows the live
view only (``room.Room``). A ``Host`` header must name this server and an ``Origin``, when present, be this
server's (DNS rebinding and cross-site requests are refused with 403). GET never changes anything but a person's
presence. POST bodies are JSON objects of at most ``MAX_BODY`` bytes, validated field by field (shape, finite,
in bounds) before anything else looks at them; a bad one gets a 4xx with a one-line message, never a traceback,
and nothing is ever evaluated or unpickled.

No client can hold the server: a connection silent for ``IDLE_SECONDS`` is closed (the socket's timeout),
one whose request takes longer than ``REQUEST_SECONDS`` in all (a slowloris trickling its headers, a body
shorter than its Content-Length) is shut down, and at most ``MAX_CONNECTIONS`` are served at once (more are
closed at once). A client that drops its connection is no error: nothing is printed.

    GET  /                 the page                      GET  /api/state    live view, people, one's request
    GET  /static/<asset>   its scripts and style sheet   GET  /api/scene    what the environment draws
    POST /api/preview      {"trace", "options", "request"?}: the fitted θ, its outcome, animation, distance
    POST /api/answer       {"request", "trace", "options"}: demonstrate for one's own request (idempotent)
    POST /api/decline      {"request"}: decline one's own request (idempotent)
    POST /api/leave        {}: the page is closing (the person is no longer present)
"""

from __future__ import annotations

import contextlib
import json
import socket
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any
from urllib.parse import parse_qs, urlsplit

from .room import MAX_POINTS, WATCH, HTTPError, Room, check_drawable

MAX_BODY = 64 * 1024        # bytes of a POST body: a trace of MAX_POINTS points fits with room to spare
IDLE_SECONDS = 10.0         # a connection silent this long is closed (the page polls every second or so)
REQUEST_SECONDS = 30.0      # the longest a connection may take over one request, from waiting for it to answering
MAX_CONNECTIONS = 32        # served at once: the page needs two or three per person
ASSETS = {"app.js": "text/javascript", "scene.js": "text/javascript", "live.js": "text/javascript",
          "app.css": "text/css"}
CSP = ("default-src 'none'; script-src 'self'; style-src 'self'; connect-src 'self'; img-src 'self' data:; "
       "frame-ancestors 'none'; base-uri 'none'; form-action 'none'")
__all__ = ["MAX_BODY", "MAX_POINTS", "HTTPError", "Room", "RoomServer", "check_drawable"]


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

    def _guard(self) -> tuple[str, str, str]:
        """The path, the person the token stands for (``WATCH``: nobody) and the token; 403 otherwise."""
        room: Room = self.server.room
        host = self.headers.get("Host", "")
        if room.hosts is not None and host not in room.hosts:
            raise HTTPError(403, f"unexpected Host {host[:80]!r}")
        origin = self.headers.get("Origin")
        if origin is not None and origin != f"http://{host}":
            raise HTTPError(403, f"cross-origin request from {origin[:80]!r} refused")
        url = urlsplit(self.path)
        token = self.headers.get("X-Sgim-Token") or (parse_qs(url.query).get("token") or [""])[0]
        person = room.person(token)
        if person is None:
            raise HTTPError(403, "missing or wrong token: open the URL that sgim teach printed")
        return url.path, person, token

    def _handle(self, method: str) -> None:
        try:
            path, person, token = self._guard()
            room: Room = self.server.room
            if method == "GET":
                self._get(room, path, person, token)
            elif method == "POST":
                routes = {"/api/preview": room.preview, "/api/answer": room.answer, "/api/decline": room.decline,
                          "/api/leave": lambda who, body: room.leave(who)}
                if path not in routes:
                    raise HTTPError(404 if not path.startswith("/api/") else 405, f"no POST {path[:80]}")
                self._json(200, routes[path](person, self._body()))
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

    def _get(self, room: Room, path: str, person: str, token: str) -> None:
        if path == "/":
            page = resources.files(__package__).joinpath("static/index.html").read_text()
            self._send(200, page.replace("__TOKEN__", token).encode(), "text/html; charset=utf-8",
                       {"Content-Security-Policy": CSP, "Referrer-Policy": "no-referrer"})
        elif path.startswith("/static/") and path[len("/static/"):] in ASSETS:
            name = path[len("/static/"):]
            body = resources.files(__package__).joinpath(f"static/{name}").read_bytes()
            self._send(200, body, f"{ASSETS[name]}; charset=utf-8")
        elif path == "/api/state":
            self._json(200, room.state(person))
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
        """POST: preview, answer, decline, leave."""
        self._handle("POST")

    def do_PUT(self) -> None:
        """Refused (405)."""
        self._handle("PUT")

    def do_DELETE(self) -> None:
        """Refused (405)."""
        self._handle("DELETE")


class RoomServer(ThreadingHTTPServer):
    """A threading HTTP server bound to one ``Room``; ``urls`` maps each person (and ``WATCH``) to the URL they
    open, ``url`` is the first person's (the watch URL when there is nobody)."""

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
        base = f"http://{'127.0.0.1' if loopback else host}:{bound}/?token="
        self.urls = {name: base + token for token, name in room.tokens.items()}
        self.url = self.urls[room.people[0] if room.people else WATCH]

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
