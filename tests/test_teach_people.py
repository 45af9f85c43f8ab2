"""People in ``sgim teach``: presence, several people with their own URLs, the replay of a session (``sgim replay``,
the ``replay`` teacher factory) and resuming a session with another timeout."""

import contextlib
import json
import threading
import time

import numpy as np
import pytest
from typer.testing import CliRunner

import sgim
from sgim.cli import app
from sgim.experiment.replay import replay_session, replay_teachers
from sgim.experiment.spec import Experiment, SpecError, load_toml
from sgim.teachers import HumanTeacher, ReplayTeacher, RequestDesk
from sgim.teachers.human import RequestError
from sgim.web.room import WATCH, HTTPError, Room
from sgim.web.teach import Humans, Teaching, load


def answering(desk, answer, stop, present=None):
    """Play people in a thread: mark ``present()`` (names) seen, answer each request with ``answer(request)``
    (θ, None to decline, "wait" to let it time out)."""
    def loop():
        while not stop.is_set():
            for name in (present() if present else ()):
                desk.seen(name)
            request = desk.wait_for_request(0.02)
            if request is None:
                continue
            reply = answer(request)
            with contextlib.suppress(RequestError):
                if reply is None:
                    desk.decline(request.id)
                elif not isinstance(reply, str):
                    desk.answer(request.id, reply, {"points": [], "times": [], "options": {}})
            while desk.pending() is request and not stop.is_set():
                for name in (present() if present else ()):
                    desk.seen(name)
                stop.wait(0.01)
    thread = threading.Thread(target=loop, daemon=True)
    thread.start()
    return thread


def test_a_person_never_seen_is_not_asked_and_the_learner_explores_meanwhile(env):
    desk = RequestDesk()
    ann = HumanTeacher("ann", env, desk, timeout=5.0, presence=0.5)
    learner = sgim.SGIMACTS(env, [ann], sgim.Config(strategies=("autonomous", "mimic:ann")), seed=0).run(300)
    assert learner.requests.asked("ann") == 0 and desk.history() == []
    assert ann.unavailable == [[0, None]]                                # absent from the first episode on
    alone = sgim.SGIMACTS(env, [HumanTeacher("ann", env, RequestDesk(), presence=0.5)],
                          sgim.Config(strategies=("mimic:ann",)), seed=0).run(50)
    assert set(alone.history.request) == {"not asked"}                  # nobody to ask: it explores alone


def test_a_request_whose_person_leaves_is_withdrawn_at_once(env):
    desk = RequestDesk()
    ann = HumanTeacher("ann", env, desk, timeout=60.0, presence=30.0)
    desk.seen("ann")
    threading.Timer(0.2, lambda: desk.leave("ann")).start()
    started = time.monotonic()
    assert ann.demonstrate("place", np.array([0.5]), None) == sgim.NoDemonstration("timed out")
    assert time.monotonic() - started < 5 and desk.history()[0]["note"] == "absent"


def test_presence_and_rest_between_requests_are_logged_so_the_replay_is_exact(env, teachers, tmp_path):
    desk = RequestDesk()
    ann = HumanTeacher("ann", env, desk, timeout=2.0, spacing_seconds=0.05, presence=0.2)
    here = {"until": time.monotonic() + 0.4}
    stop = threading.Event()
    rng = np.random.default_rng(3)

    def present():                                    # there, then away for a while, then back
        now = time.monotonic()
        if now > here["until"] + 0.6:
            here["until"] = now + 0.4
        return ["ann"] if now < here["until"] else []

    answering(desk, lambda r: rng.uniform(-1, 1, 14), stop, present)
    config = sgim.Config(p1=0.5, p2=0.4, p3=0.1)
    learner = sgim.SGIMACTS(env, [*teachers, ann], config, seed=7)
    started = time.monotonic()
    while learner.movements < 3000 and time.monotonic() - started < 20:
        learner.run(10)
        time.sleep(0.002)                             # long enough for presence and rest to change
    stop.set()
    assert len(ann.unavailable) >= 2 and learner.requests.asked("ann") >= 3
    ann.save(tmp_path / "ann.parquet")
    replay = ReplayTeacher(tmp_path / "ann.parquet", env)
    again = sgim.SGIMACTS(env, [*teachers, replay], config, seed=7).run(learner.movements)
    assert replay.diverged_at is None and again.history.equals(learner.history)


def test_the_room_shows_each_person_their_own_request_and_refuses_anyone_elses(env):
    desk = RequestDesk()
    room = Room(env, desk, lambda: {"status": "x"}, ("ann", "ben"), presence=5.0)
    ben = HumanTeacher("ben", env, desk, timeout=10.0)
    threading.Thread(target=lambda: ben.demonstrate("place", np.array([0.3]), None), daemon=True).start()
    request = desk.wait_for_request(5)
    assert room.state("ann")["request"] is None and room.state("ann")["asking"] == "ben"
    assert room.state("ben")["request"]["id"] == request.id
    assert room.state(WATCH)["request"] is None and room.state(WATCH)["present"] == {"ann": True, "ben": True}
    with pytest.raises(HTTPError, match="is for ben, not for ann"):
        room.decline("ann", {"request": request.id})
    with pytest.raises(HTTPError, match="only watches"):
        room.decline(WATCH, {"request": request.id})
    room.decline("ben", {"request": request.id})
    assert len({room.token_of(n) for n in ("ann", "ben", WATCH)}) == 3 and room.person("guess") is None


def test_several_people_get_presence_by_default_and_one_person_does_not(tmp_path):
    config = tmp_path / "t.toml"
    config.write_text('[teachers]\nfactory = "none"\n[human]\nnames = ["ann", "ben"]\n')
    assert load(config)[2].presence == 30.0
    config.write_text('[teachers]\nfactory = "none"\n[human]\nnames = ["ann"]\n')
    assert load(config)[2].presence is None
    config.write_text('[teachers]\nfactory = "none"\n[human]\nnames = ["ann"]\npresence = -1\n')
    with pytest.raises(SpecError, match=r"human\.presence = -1 is invalid"):
        load(config)


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    """A finished teaching session of two people, played by a script: its output directory."""
    out = tmp_path_factory.mktemp("session")
    experiment = Experiment(conditions=("sgim-acts",), seeds=(0,), movements=400, eval_every=200)
    teaching = Teaching(experiment, out, Humans(("ann", "ben"), timeout=2.0, presence=None), "sgim-acts", 0)
    rng = np.random.default_rng(5)
    stop = threading.Event()
    answering(teaching.desk, lambda r: None if r.teacher == "ben" else rng.uniform(-1, 1, 14), stop)
    assert teaching.run() == "finished"
    stop.set()
    return out, teaching


def test_sgim_replay_reruns_a_session_identically_without_its_people(session, tmp_path):
    out, teaching = session
    asked = teaching.learner.history.teacher
    assert (asked == "ann").sum() > 0 and (asked == "ben").sum() > 0
    done = replay_session(out, out=tmp_path / "again")
    assert done["identical"] is True and done["diverged"] == {"ann": None, "ben": None}
    assert done["movements"] == 400 and (tmp_path / "again" / "episodes.parquet").exists()
    result = CliRunner().invoke(app, ["replay", str(out), "--out", str(tmp_path / "cli")])
    assert result.exit_code == 0 and "identical to the session's episodes" in result.output
    other = replay_session(out, seed=1, out=tmp_path / "other")
    assert other["identical"] is None and other["diverged"]["ann"] is not None    # another run: answered as a script
    missing = CliRunner().invoke(app, ["replay", str(tmp_path)])
    assert missing.exit_code == 2 and "holds no teaching session" in missing.output


def test_the_replay_teacher_factory_puts_logged_people_in_a_sweep(session, tmp_path):
    out, _ = session
    logs = [str(out / "demonstrations" / f"{n}.parquet") for n in ("ann", "ben")]
    config = tmp_path / "sweep.toml"
    config.write_text(f'[experiment]\nseeds = [0, 1]\nmovements = 100\neval_every = 100\nconditions = ["sgim-acts"]\n'
                      f'[teachers]\nfactory = "replay"\nparams = {{ logs = {json.dumps(logs)}, scripted = "paper" }}\n')
    experiment, _ = load_toml(config)
    env = sgim.envs.BallArm()
    teachers = replay_teachers(env, 0, logs, "paper")
    assert [t.name for t in teachers] == ["thrower", "placer", "placer_miscorresponding", "ann", "ben"]
    sgim.experiment.sweep(experiment, tmp_path / "sweep", jobs=1, show_progress=False)
    episodes = sgim.experiment.load_runs(tmp_path / "sweep", "episodes")
    assert {"mimic:ann", "emulate:ben"} & set(episodes.strategy)


def test_a_session_resumes_with_another_timeout_and_says_what_differs_otherwise(tmp_path):
    experiment = Experiment(conditions=("sgim-acts",), seeds=(0,), movements=200, eval_every=100)
    first = Teaching(experiment, tmp_path, Humans(("ann",), timeout=5.0, presence=None))
    stop = threading.Event()
    answering(first.desk, lambda r: (first.stop(), np.zeros(14))[1], stop)
    assert first.run() == "stopped"
    stop.set()
    again = Teaching(experiment, tmp_path, Humans(("ann",), timeout=60.0, presence=None))     # another --timeout
    assert again.resumed and again.humans[0].timeout == 60.0
    again.close()
    with pytest.raises(SpecError, match=r"another teaching run \(its checkpoint does not match this one: human.kappa "
                                        r"differ\)"):
        Teaching(experiment, tmp_path, Humans(("ann",), kappa=9.0, presence=None))
