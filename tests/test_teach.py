"""A person as a teacher, without a browser: declining, costs, the request desk, replay, the drawing fits, and
hostile requests to the web room's server."""

import contextlib
import dataclasses
import http.client
import json
import signal
import subprocess
import sys
import threading
import time
import urllib.request

import numpy as np
import pytest

import sgim
from sgim.experiment.spec import Experiment, SpecError
from sgim.teachers import HumanTeacher, ReplayTeacher, RequestDesk
from sgim.teachers.human import RequestError
from sgim.web.server import MAX_BODY
from sgim.web.teach import Humans, Teaching, serve


class Silent(sgim.Teacher):
    """A scripted teacher that never demonstrates (declines every request)."""

    def demonstrate(self, space, goal, rng):
        return None


def person(desk, answer, stop):
    """Play the person in a thread: ``answer(request)`` returns θ, None (decline) or 'wait' (let it time out)."""
    def loop():
        while not stop.is_set():
            request = desk.wait_for_request(0.1)
            if request is None:
                continue
            reply = answer(request)
            with contextlib.suppress(RequestError):          # stopped or withdrawn meanwhile
                if reply is None:
                    desk.decline(request.id)
                elif not isinstance(reply, str):
                    desk.answer(request.id, reply, {"points": [], "times": [], "options": {}})
            while desk.pending() is request:
                stop.wait(0.01)
    thread = threading.Thread(target=loop, daemon=True)
    thread.start()
    return thread


def test_a_declining_teacher_gives_an_autonomous_episode_recorded_with_the_strategy_asked(env):
    silent = Silent("silent", np.zeros((1, 14)), env=env)
    learner = sgim.SGIMACTS(env, [silent], sgim.Config(strategies=("autonomous", "mimic:silent")), seed=0).run(300)
    history = learner.history
    asked = history[history.teacher == "silent"]
    assert len(asked) > 0
    assert set(asked.strategy) == {"mimic:silent"} and set(asked.request) == {"declined"}
    assert (asked.leaf >= 0).all()                         # its exploration credited to the autonomous strategy
    mimic = learner.mapping.tree("throw", 1)
    assert mimic.progress.n > 0 and np.all(mimic.progress.view()[                     # and the pair asked: zero
        [i for r in learner.mapping.regions if r.children is None for i in r.members[1]]] == 0.0)


def test_a_declined_episode_without_an_autonomous_strategy_credits_the_pair_asked_with_zero(env):
    silent = Silent("silent", np.zeros((1, 14)), env=env)
    learner = sgim.SGIMACTS(env, [silent], sgim.Config(strategies=("mimic:silent",)), seed=0).run(50)
    assert (learner.history.leaf >= 0).all() and (learner.history.request == "declined").all()
    assert all(np.all(tree.progress.view() == 0.0) for tree in learner.mapping.trees.values())
    assert learner.memory.thetas.view().shape[0] == 50      # the movements were still made and remembered


def test_a_teacher_with_its_own_kappa_sets_the_cost_of_its_strategies_only(env, teachers):
    own = sgim.Teacher("dear", teachers[0].policies, env=env, kappa=7.5)
    learner = sgim.SGIMACTS(env, [*teachers, own], seed=0)
    kappa = dict(zip([s.name for s in learner.strategies], learner.mapping.kappa, strict=True))
    assert kappa["mimic:dear"] == kappa["emulate:dear"] == 7.5
    assert kappa["mimic:thrower"] == 2.0 and kappa["autonomous"] == 1.0
    with pytest.raises(ValueError, match="kappa = nan is invalid: expected a positive number"):
        sgim.Teacher("bad", teachers[0].policies, env=env, kappa=float("nan"))


def test_the_desk_takes_one_answer_per_request_and_acknowledges_repeats():
    desk = RequestDesk()
    out = {}
    thread = threading.Thread(target=lambda: out.setdefault("r", desk.ask("ann", "place", np.array([0.5]), 5.0)))
    thread.start()
    request = desk.wait_for_request(5.0)
    trace = {"points": [[1.0, 1.0]], "times": [0.0], "options": {}}
    assert desk.answer(request.id, np.zeros(14), trace) is True
    assert desk.answer(request.id, np.zeros(14), trace) is False           # the same answer again: taken once
    with pytest.raises(RequestError, match="answered"):
        desk.answer(request.id, np.ones(14), trace)                         # another answer: refused
    with pytest.raises(RequestError) as missing:
        desk.decline("nobody-7")
    assert missing.value.missing
    thread.join(5)
    assert out["r"].status == "answered" and out["r"].theta == [0.0] * 14


def test_a_request_not_answered_in_time_is_withdrawn(env):
    human = HumanTeacher("ann", env, RequestDesk(), timeout=0.05)
    assert human.demonstrate("throw", np.array([1.0, 1.0]), np.random.default_rng(0)) == sgim.NoDemonstration(
        "timed out")
    assert human.log[0]["status"] == "withdrawn" and human.log[0]["wait_seconds"] >= 0.05


def test_a_stopped_desk_refuses_new_requests_at_once(env):
    desk = RequestDesk()
    desk.stop()
    human = HumanTeacher("ann", env, desk, timeout=60)
    assert human.demonstrate("throw", np.array([1.0, 1.0]), np.random.default_rng(0)) == sgim.NoDemonstration(
        "stopped")
    assert human.log[0]["status"] == "stopped"


def test_an_answer_outside_the_policy_box_never_reaches_the_environment(env):
    desk = RequestDesk()
    human = HumanTeacher("ann", env, desk, timeout=5)
    stop = threading.Event()
    person(desk, lambda r: np.full(14, 3.0), stop)
    assert human.demonstrate("throw", np.array([1.0, 1.0]), np.random.default_rng(0)) == sgim.NoDemonstration(
        "no outcome")
    stop.set()
    assert human.log[0]["status"] == "no-outcome"


def replayed(env, teachers, path, seed, movements):
    replay = sgim.teachers.ReplayTeacher(path, env)
    config = sgim.Config(p1=0.5, p2=0.4, p3=0.1)
    return replay, sgim.SGIMACTS(env, [*teachers, replay], config, seed=seed).run(movements)


def test_replaying_a_persons_log_gives_the_same_learner_history(env, teachers, tmp_path):
    desk = RequestDesk()
    human = HumanTeacher("ann", env, desk, kappa=5.0, timeout=2.0)
    rng = np.random.default_rng(1)
    replies = iter([None, "wait", *[rng.uniform(-1, 1, 14) for _ in range(200)]])    # decline, let time out, ...
    stop = threading.Event()
    person(desk, lambda request: next(replies), stop)
    config = sgim.Config(p1=0.5, p2=0.4, p3=0.1)          # mode 1 often: the person is asked often
    learner = sgim.SGIMACTS(env, [*teachers, human], config, seed=4).run(600)
    stop.set()
    statuses = [row["status"] for row in human.log]
    assert {"answered", "declined", "withdrawn"} <= set(statuses)
    human.save(tmp_path / "ann.parquet")
    replay, again = replayed(env, teachers, tmp_path / "ann.parquet", seed=4, movements=600)
    assert isinstance(replay, ReplayTeacher) and replay.kappa == 5.0 and replay.diverged_at is None
    assert len(replay) == statuses.count("answered")
    assert again.history.equals(learner.history)
    np.testing.assert_array_equal(again.memory.thetas.view(), learner.memory.thetas.view())
    other, _ = replayed(env, teachers, tmp_path / "ann.parquet", seed=5, movements=600)
    assert other.diverged_at is not None                 # another seed asks other things: answered as a script


def test_a_file_that_is_not_a_demonstration_log_is_refused(env, tmp_path):
    bad = tmp_path / "x.parquet"
    bad.write_bytes(b"not parquet")
    with pytest.raises(ValueError, match="not a readable Parquet"):
        sgim.teachers.ReplayTeacher(bad, env)


def drag(env, angles):
    angles = np.asarray(angles)
    return np.stack([np.cos(angles), env.H + np.sin(angles)], axis=1)


def test_ballarm_fit_follows_the_dragged_angles_and_rest_places_the_ball(env):
    angles = np.linspace(0.0, 1.2, 40)
    times = np.sort(np.random.default_rng(0).uniform(0, 2, 40))          # irregular timing
    times[0] = 0.0
    theta = env.fit_sketch(drag(env, angles), times)
    assert env.policy_space.contains(theta) and np.all(theta[1::2] == 1.0)
    assert abs(env.simulate(theta[None])["phi"][0] - 1.2) < 0.05
    placed = env.fit_sketch(drag(env, angles), times, rest=True)
    out = env.execute(placed)
    assert "place" in out and abs(out["place"][0] - 1.2) < 0.1


def test_ballarm_sketch_ends_where_execute_says_the_ball_lands(env):
    theta = np.random.default_rng(2).uniform(-1, 1, 14)
    frames = env.sketch(theta)
    ball = np.array(frames[-1][1])
    assert abs((ball[:, 0].max() + ball[:, 0].min()) / 2 - env.execute(theta)["throw"][0]) < 1e-9
    arm_end = frames[len(frames) // 4][0][1]
    assert np.hypot(arm_end[0], arm_end[1] - env.H) == pytest.approx(env.L)


def test_planar_arm_fit_ends_the_hand_where_the_drag_ends():
    arm = sgim.envs.PlanarArm()
    trail = np.stack([np.linspace(1.0, -0.3, 30), np.linspace(0.0, 0.6, 30)], axis=1)
    theta = arm.fit_sketch(trail, np.linspace(0, 1, 30))
    assert arm.policy_space.contains(theta)
    np.testing.assert_allclose(arm.execute(theta)["hand"], trail[-1], atol=1e-6)
    np.testing.assert_allclose(arm.sketch(theta)[-1][0][-1], trail[-1], atol=1e-6)


# -- the server, as a hostile client would call it ------------------------------------------------------

@pytest.fixture
def room(tmp_path):
    experiment = Experiment(conditions=("mimic:human",), seeds=(0,), movements=200, eval_every=100,
                            teachers={"factory": "none", "params": {}})
    teaching = Teaching(experiment, tmp_path, Humans(("human",), timeout=30.0), "mimic:human")
    urls = []
    thread = threading.Thread(target=serve, args=(teaching,), kwargs={"announce": urls.append}, daemon=True)
    thread.start()
    request = teaching.desk.wait_for_request(30)
    host, port = urls[0].split("//")[1].split("/")[0].split(":")
    yield teaching, host, int(port), urls[0].split("token=")[1], request
    teaching.stop()
    thread.join(30)


def call(host, port, method, path, body=None, headers=None, raw=None):
    connection = http.client.HTTPConnection(host, port, timeout=10)
    data = raw if raw is not None else (json.dumps(body).encode() if body is not None else None)
    base = {"Content-Type": "application/json"} if data is not None else {}
    connection.request(method, path, body=data, headers={**base, **(headers or {})})
    response = connection.getresponse()
    text = response.read().decode()
    connection.close()
    return response.status, text


TRACE = {"points": [[1.0, 1.0], [0.9, 1.4], [0.5, 1.8]], "times": [0.0, 0.5, 1.0]}


def test_hostile_requests_get_a_4xx_and_a_message_and_change_nothing(room):
    teaching, host, port, token, request = room
    ok = {"X-Sgim-Token": token}
    hostile = [
        ("GET", "/api/state", None, {}, None, 403, "token"),
        ("GET", "/api/state", None, {"X-Sgim-Token": "guess"}, None, 403, "token"),
        ("GET", "/?token=guess", None, {}, None, 403, "token"),
        ("GET", "/api/state", None, {**ok, "Host": "evil.example:80"}, None, 403, "Host"),
        ("POST", "/api/decline", {"request": request.id}, {**ok, "Origin": "http://evil.example"}, None, 403,
         "cross-origin"),
        ("GET", "/api/decline", None, ok, None, 404, "no GET"),
        ("PUT", "/api/answer", {}, ok, None, 405, "not allowed"),
        ("POST", "/api/answer", None, {**ok, "Content-Type": "text/plain"}, b"x", 415, "application/json"),
        ("POST", "/api/preview", None, ok, b"{not json", 400, "not valid JSON"),
        ("POST", "/api/preview", None, ok, b'{"trace": {"points": [[NaN, 1]], "times": [0]}}', 400, "not valid JSON"),
        ("POST", "/api/preview", None, ok, b"[" * 5000 + b"]" * 5000, 400, "not valid JSON"),
        ("POST", "/api/preview", None, ok, b" " * (MAX_BODY + 1), 413, "larger"),
        ("POST", "/api/preview", [1, 2], ok, None, 400, "JSON object"),
        ("POST", "/api/preview", {"trace": TRACE, "code": "__import__('os')"}, ok, None, 400, "unknown field"),
        ("POST", "/api/preview", {"trace": {**TRACE, "points": [[1, 1], [1e300, 1], [2, 2]]}}, ok, None, 400,
         "outside the scene"),
        ("POST", "/api/preview", {"trace": {**TRACE, "points": [[1, 1], [True, 1], [2, 2]]}}, ok, None, 400,
         "finite"),
        ("POST", "/api/preview", {"trace": {**TRACE, "times": [0.0, 1.0, 0.5]}}, ok, None, 400, "non-decreasing"),
        ("POST", "/api/preview", {"trace": {**TRACE, "times": [0.0]}}, ok, None, 400, "one time per point"),
        ("POST", "/api/preview", {"trace": {"points": [[1, 1]] * 1001, "times": [0] * 1001}}, ok, None, 400,
         "2 to 1000"),
        ("POST", "/api/preview", {"trace": TRACE, "options": {"fly": True}}, ok, None, 400, "options.fly"),
        ("POST", "/api/preview", {"trace": TRACE, "options": {"rest": "yes"}}, ok, None, 400, "options.rest"),
        ("POST", "/api/answer", {"request": "human-999", "trace": TRACE}, ok, None, 404, "no request"),
        ("POST", "/api/answer", {"request": 3, "trace": TRACE}, ok, None, 400, "request"),
    ]
    for method, path, body, headers, raw, status, words in hostile:
        got, text = call(host, port, method, path, body, headers, raw)
        assert (got, words in text) == (status, True), (method, path, body, raw and raw[:40], got, text)
        assert "Traceback" not in text
    assert teaching.desk.pending() is request and request.status == "pending"
    got, text = call(host, port, "GET", "/api/state", headers=ok)
    assert got == 200 and json.loads(text)["request"]["id"] == request.id


def test_an_answer_through_the_api_is_what_the_learner_mimics(room):
    teaching, host, port, token, request = room
    ok = {"X-Sgim-Token": token}
    got, text = call(host, port, "POST", "/api/preview", {"trace": TRACE, "options": {"rest": True}}, ok)
    assert got == 200
    preview = json.loads(text)
    assert "place" in preview["outcomes"] and len(preview["frames"]) > 2
    body = {"request": request.id, "trace": TRACE, "options": {"rest": True}}
    assert call(host, port, "POST", "/api/answer", body, ok)[0] == 200
    assert json.loads(call(host, port, "POST", "/api/answer", body, ok)[1])["already"] is True
    assert call(host, port, "POST", "/api/decline", {"request": request.id}, ok)[0] == 409
    teaching.desk.wait_for_request(30)
    first = teaching.learner.memory.thetas.view()[0]
    np.testing.assert_array_equal(first, preview["theta"])
    assert teaching.humans[0].log[0]["outcome"] == preview["outcomes"][teaching.humans[0].log[0]["outcome_space"]]


def test_teaching_resumes_from_its_checkpoint_with_the_demonstrations_given(tmp_path, env, teachers):
    experiment = Experiment(conditions=("sgim-acts",), seeds=(0,), movements=300, eval_every=100)
    humans = Humans(("ann",), timeout=5.0)
    first = Teaching(experiment, tmp_path, humans)
    stop = threading.Event()
    given = []

    def answer(request):
        given.append(np.random.default_rng(len(given)).uniform(-1, 1, 14))
        if len(given) == 3:
            first.stop()                                  # Ctrl-C while the person is answering the third
        return given[-1]
    person(first.desk, answer, stop)
    assert first.run() == "stopped"
    stop.set()
    stopped_at = first.learner.movements
    log = first.humans[0].log
    assert 0 < stopped_at < 300 and len(log) >= 3
    again = Teaching(experiment, tmp_path, humans)
    assert again.resumed and again.learner.movements == stopped_at and again.dropped == 0
    assert [row["id"] for row in again.humans[0].log] == [row["id"] for row in log]
    stop = threading.Event()
    person(again.desk, lambda r: np.zeros(14), stop)
    assert again.run() == "finished"
    stop.set()
    assert again.learner.movements == 300
    assert len(again.humans[0].log) == (again.learner.history.teacher == "ann").sum()
    with pytest.raises(SpecError, match="another teaching run"):
        Teaching(dataclasses.replace(experiment, movements=400), tmp_path, humans)


def test_sgim_teach_stops_cleanly_on_ctrl_c_while_the_person_is_asked(tmp_path):
    config = tmp_path / "teach.toml"
    config.write_text('[experiment]\nmovements = 100\neval_every = 100\n[teachers]\nfactory = "none"\n')
    records = tmp_path / "out"
    process = subprocess.Popen([sys.executable, "-m", "sgim", "teach", str(config), "--out", str(records),
                                "--condition", "mimic:human", "--timeout", "60"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    base, token = process.stdout.readline().split()[-1].split("?token=")
    for _ in range(400):                                       # until the learner has asked the person
        request = urllib.request.Request(base + "api/state", headers={"X-Sgim-Token": token})
        with urllib.request.urlopen(request, timeout=10) as response:
            if json.loads(response.read())["request"]:
                break
        time.sleep(0.05)
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=60)
    assert process.returncode == 0 and "Traceback" not in err, err
    assert "stopped at 10 movements" in out                    # the first request withdrawn, its episode saved
    assert (records / "checkpoint.json").exists() and (records / "episodes.parquet").exists()
    log, _ = sgim.teachers.human.read_log(records / "demonstrations" / "human.parquet")
    assert [row["status"] for row in log] == ["stopped"]


def test_sgim_teach_with_a_bad_file_exits_2_with_one_line(tmp_path):
    from typer.testing import CliRunner

    from sgim.cli import app

    bad = tmp_path / "bad.toml"
    bad.write_text('[human]\nnames = ["two words"]\n')
    result = CliRunner().invoke(app, ["teach", str(bad), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2
    assert "teacher name must be" in result.output and "Traceback" not in result.output
