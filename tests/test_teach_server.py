"""The web room's server against clients that are not the page: numbers no float can hold, connections that stay
silent, trickle or vanish. Each gets a 4xx or a closed socket; the server keeps serving and prints nothing."""

import http.client
import json
import socket
import struct
import threading
import time

import numpy as np
import pytest

import sgim
from sgim.teachers.human import HumanTeacher, RequestDesk
from sgim.web.room import Room
from sgim.web.server import RoomServer


@pytest.fixture
def server():
    """A room (BallArm, one person asked to place at 0.5 rad) on a server that closes a connection silent for
    0.5 s or taking over 1.5 s over one request, and serves 6 connections at once."""
    env = sgim.envs.BallArm()
    desk = RequestDesk()
    human = HumanTeacher("human", env, desk, timeout=120.0)
    room = Room(env, desk, lambda: {"status": "test"}, ("human",))
    served = RoomServer(room, idle=0.5, deadline=1.5, connections=6)
    threading.Thread(target=served.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True).start()
    asking = threading.Thread(target=human.demonstrate, args=("place", np.array([0.5]), None), daemon=True)
    asking.start()
    request = desk.wait_for_request(20)
    yield served, request
    desk.stop()
    served.shutdown()
    served.server_close()
    asking.join(10)


def address(served):
    return served.server_address[0], served.server_address[1]


def token(served):
    return served.urls["human"].split("token=")[1]


def post(served, path, raw: bytes):
    connection = http.client.HTTPConnection(*address(served), timeout=20)
    connection.request("POST", path, body=raw, headers={"Content-Type": "application/json",
                                                       "X-Sgim-Token": token(served)})
    response = connection.getresponse()
    text = response.read().decode()
    connection.close()
    return response.status, text


def state(served):
    connection = http.client.HTTPConnection(*address(served), timeout=20)
    connection.request("GET", "/api/state", headers={"X-Sgim-Token": token(served)})
    response = connection.getresponse()
    body = json.loads(response.read())
    connection.close()
    return response.status, body


def closed(sock: socket.socket, within: float = 20.0) -> bool:
    """Whether the server closes ``sock`` (end of stream or reset) before ``within`` seconds pass."""
    sock.settimeout(within)
    try:
        while sock.recv(4096):
            pass
    except TimeoutError:
        return False
    except OSError:
        pass
    return True


HUGE = "1" + "0" * 399                                            # a 400-digit integer: no float holds it


@pytest.mark.parametrize("path, body, words", [
    ("/api/preview", f'{{"trace": {{"points": [[1, 1], [{HUGE}, 1]], "times": [0, 1]}}}}', "trace.points"),
    ("/api/preview", f'{{"trace": {{"points": [[1, 1], [-{HUGE}, 1]], "times": [0, 1]}}}}', "trace.points"),
    ("/api/preview", f'{{"trace": {{"points": [[1, 1], [2, 1]], "times": [0, {HUGE}]}}}}', "trace.times"),
    ("/api/preview", '{"trace": {"points": [[1, 1], [1e400, 1]], "times": [0, 1]}}', "trace.points"),
    ("/api/preview", '{"trace": {"points": [[1, 1], [2, 1]], "times": [0, -1e400]}}', "trace.times"),
    ("/api/preview", '{"trace": {"points": [[1, 1], [2, 1]], "times": [0, ' + "9" * 5000 + "]}}", "JSON"),
    ("/api/answer", f'{{"request": {HUGE}, "trace": {{"points": [[1, 1], [2, 1]], "times": [0, 1]}}}}', "request"),
    ("/api/decline", f'{{"request": {HUGE}}}', "request"),
])
def test_a_number_no_float_can_hold_gets_a_400_and_changes_nothing(server, path, body, words):
    served, request = server
    status, text = post(served, path, body.encode())
    assert status == 400 and words in json.loads(text)["error"] and "Traceback" not in text
    assert request.status == "pending"
    assert state(served)[1]["request"]["id"] == request.id


def test_silent_and_trickling_connections_are_closed_and_the_page_is_still_served(server):
    served, request = server
    silent = [socket.create_connection(address(served)) for _ in range(4)]
    half = socket.create_connection(address(served))
    half.sendall(b"GET /api/state HTTP/1.1\r\nHost: 127.0.0.1\r\n")           # headers never finished
    assert all(closed(s) for s in [*silent, half])                         # the idle timeout (0.5 s)
    trickle = socket.create_connection(address(served))
    sent = 0
    try:
        for byte in b"GET /api/state HTTP/1.1\r\nX-Padding: " + b"x" * 200:
            trickle.sendall(bytes([byte]))                                # one byte every 0.05 s: never idle
            sent += 1
            time.sleep(0.05)
    except OSError:
        pass
    assert closed(trickle) and sent < 200                                 # the request's deadline (1.5 s)
    for s in [*silent, half, trickle]:
        s.close()
    status, body = state(served)
    assert status == 200 and body["request"]["id"] == request.id


def test_connections_beyond_the_limit_are_closed_at_once_and_the_slots_come_back(server):
    served, _ = server
    held = [socket.create_connection(address(served)) for _ in range(6)]
    time.sleep(0.2)                                                       # every slot taken
    extra = socket.create_connection(address(served))
    assert closed(extra, within=0.4)                                      # before the idle timeout could
    assert served.refused >= 1
    for s in held:
        s.close()
    extra.close()
    status = None
    for _ in range(100):                                                  # the slots are freed as threads end
        try:
            status = state(served)[0]
            break
        except OSError:
            time.sleep(0.05)
    assert status == 200


def test_a_client_that_drops_its_connection_leaves_nothing_on_the_terminal(server, capfd):
    served, request = server
    page = f"GET /?token={token(served)} HTTP/1.1\r\nHost: 127.0.0.1:{served.server_address[1]}\r\n\r\n".encode()
    api = f"GET /api/state HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Sgim-Token: {token(served)}\r\n\r\n".encode()
    body = (f"POST /api/preview HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Sgim-Token: {token(served)}\r\n"
            "Content-Type: application/json\r\nContent-Length: 5000\r\n\r\n{\"trace\"").encode()
    for i in range(60):
        sock = socket.create_connection(address(served))
        sock.sendall([page, api, body][i % 3])
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))   # a reset, not a FIN
        sock.close()
        if i % 6 == 0:
            time.sleep(0.05)
    time.sleep(2.0)                                                       # the threads meet the resets
    assert state(served)[0] == 200 and request.status == "pending"
    out, err = capfd.readouterr()
    assert err == "" and out == ""
