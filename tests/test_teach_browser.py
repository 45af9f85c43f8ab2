"""The web room in a real browser (Debian's Chromium driven by Playwright): a test plays the person.

Under CI (CI=true) these tests must run; elsewhere, without Chromium or Playwright, they skip with a reason.
Simulated drags have irregular timing, so the tests assert positions (angles, hand positions), never speeds.
Set SGIM_SCREENSHOTS=<directory> to keep the pages' screenshots (docs/figures's teach-*.png come from here).
"""

import os
import shutil
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import sgim
from sgim.experiment.spec import Experiment
from sgim.teachers.human import HumanTeacher, RequestDesk
from sgim.web.room import Room
from sgim.web.server import RoomServer
from sgim.web.teach import Humans, Teaching, serve

CI = os.environ.get("CI") == "true"
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]

if not CI:
    pytest.importorskip("playwright.sync_api", reason="Playwright is not installed (pip install 'sgim[web]')")


@pytest.fixture(scope="session")
def browser_type_launch_args(browser_type_launch_args):
    """Debian's Chromium (Playwright cannot download its own browsers here)."""
    if not os.access(CHROMIUM, os.X_OK):
        if CI:
            pytest.fail(f"CI=true but no Chromium at {CHROMIUM}: .ci/run installs it (apt-get install chromium)")
        pytest.skip("no Chromium installed (apt-get install chromium fonts-liberation)")
    return {**browser_type_launch_args, "executable_path": CHROMIUM, "args": ARGS}


@pytest.fixture(scope="session")
def browser_context_args(browser_context_args):
    return {**browser_context_args, "viewport": {"width": 1400, "height": 860}}


@pytest.fixture
def teach(tmp_path):
    """Start a teaching run served on a free port: ``teach(condition, ...) -> (teaching, urls)``."""
    started = []

    def start(condition="mimic:human", timeout=60.0, movements=200, environment="ballarm", names=("human",),
              presence=None):
        teachers = "paper" if condition == "sgim-acts" else "none"
        experiment = Experiment(conditions=(condition,), seeds=(0,), movements=movements, eval_every=100,
                                environment={"factory": environment, "params": {}},
                                teachers={"factory": teachers, "seed": 0, "params": {}})
        name = condition if isinstance(condition, str) else condition["name"]
        teaching = Teaching(experiment, tmp_path / f"run{len(started)}",
                            Humans(tuple(names), timeout=timeout, presence=presence), name)
        urls = []
        thread = threading.Thread(target=serve, args=(teaching,), kwargs={"announce": urls.append}, daemon=True)
        thread.start()
        until(lambda: len(urls) > len(names), what="the URLs")
        started.append((teaching, thread))
        return teaching, [line.split()[-1] for line in urls]

    yield start
    for teaching, thread in started:
        teaching.stop()
        thread.join(30)


@pytest.fixture
def drill():
    """A room without a learner: ``drill(env, goals) -> (url, human)``; the person is asked each (space, goal) or
    (space, goal, timeout) in turn (the next once the last is answered, declined or withdrawn)."""
    servers = []

    def start(env, goals, timeout=60.0):
        desk = RequestDesk()
        human = HumanTeacher("human", env, desk, timeout=timeout)
        room = Room(env, desk, lambda: {"status": "drill"}, ("human",))
        server = RoomServer(room)
        threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True).start()
        def ask():
            for space, goal, *seconds in goals:
                human.timeout = seconds[0] if seconds else timeout
                human.demonstrate(space, np.array(goal, float), None)

        threading.Thread(target=ask, daemon=True).start()
        servers.append((server, desk))
        return server.urls["human"], human

    yield start
    for server, desk in servers:
        desk.stop()
        server.shutdown()
        server.server_close()


def until(condition, timeout=20.0, what="condition"):
    end = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > end:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.02)


def finish(teaching):
    """Stop the run (as Ctrl-C does) and wait for its records; the learner's history then."""
    teaching.stop()
    until(lambda: (teaching.out / "episodes.parquet").exists(), what="the records")
    return teaching.learner.history


def screenshot(page, name):
    directory = os.environ.get("SGIM_SCREENSHOTS")
    if directory:
        until(lambda: not page.evaluate("window.sgim.animating()"), 15, "the animation's end")
        Path(directory).mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(Path(directory) / name), full_page=True)


def shown_request(page, other_than=None, seconds_left=0.0, timeout=30.0):
    """The request the page shows, once it shows one other than ``other_than`` with more than ``seconds_left``
    seconds to answer.

    Tested and read in one evaluation in the page: a request can be withdrawn between two separate reads. (Polled
    from here: the page's Content-Security-Policy forbids the string evaluation of ``page.wait_for_function``.)
    """
    script = ("([other, s]) => { const r = window.sgim.request(); "
              "return r && r.id !== other && r.seconds_left > s ? r : null; }")
    end = time.monotonic() + timeout
    while (request := page.evaluate(script, [other_than, seconds_left])) is None:
        if time.monotonic() > end:
            raise AssertionError(f"no request other than {other_than} with more than {seconds_left} s left on the page")
        time.sleep(0.02)
    return request


def pixel(page, x, y):
    return page.evaluate("([x, y]) => window.sgim.toPage(x, y)", [float(x), float(y)])


def previewed(page, before=None):
    until(lambda: page.evaluate("window.sgim.preview() && window.sgim.preview().theta") not in (None, before)
          and not page.evaluate("window.sgim.busy()"), 15, "the preview")
    return page.evaluate("window.sgim.preview()")


def drag(page, points):
    """Press at the first scene point, move through the others, let go; the preview the page then shows."""
    pixels = [pixel(page, x, y) for x, y in points]
    page.mouse.move(*pixels[0])
    page.mouse.down()
    for x, y in pixels[1:]:
        page.mouse.move(x, y)
    page.mouse.up()
    return previewed(page)


def move_handle(page, index, to):
    """Drag aiming handle ``index`` to scene point ``to``; the preview the page then shows."""
    before = page.evaluate("window.sgim.preview() && window.sgim.preview().theta")
    start = pixel(page, *page.evaluate("window.sgim.aim()")["points"][index])
    end = pixel(page, *to)
    page.mouse.move(*start)
    page.mouse.down()
    for f in np.linspace(0.2, 1.0, 5):
        page.mouse.move(start[0] + f * (end[0] - start[0]), start[1] + f * (end[1] - start[1]))
    page.mouse.up()
    return previewed(page, before)


def arm_drag(env, end, radius=1.0, n=25):
    """Pointer positions turning the arm from φ = 0 to ``end`` (the pointer's distance from the pivot is free)."""
    angles = np.linspace(0.0, end, n)
    return np.stack([radius * np.cos(angles), env.H + radius * np.sin(angles)], axis=1)


def aim(page, env, launch, speed):
    """Move the handles to release at 90° below ``launch`` with the tip moving at ``speed`` (m/s) along it."""
    from sgim.envs.ballarm_drawing import ARROW

    release = launch - np.pi / 2
    tip = np.array([env.L * np.cos(release), env.H + env.L * np.sin(release)])
    move_handle(page, 0, tip)
    return move_handle(page, 1, tip + ARROW * speed * np.array([np.cos(launch), np.sin(launch)]))


def test_a_person_demonstrates_in_a_live_session_and_the_learner_stores_it(page, teach):
    teaching, (url, _) = teach("sgim-acts", timeout=0.01, movements=3000)
    human = teaching.humans[0]
    page.goto(url)
    until(lambda: teaching.learner.movements >= 600, 60, "600 movements")   # some history for the live view
    human.timeout = 60.0
    request = shown_request(page, seconds_left=30.0, timeout=90.0)          # one asked after the change
    env = teaching.env
    assert page.title().startswith("● request")                            # a new request is signalled
    if request["space"] == "place":
        preview = drag(page, arm_drag(env, request["goal"][0]))
        assert abs(preview["outcomes"]["place"][0] - request["goal"][0]) < 0.01   # placed where it was let go
    else:
        preview = aim(page, env, np.pi / 4, 8.0)
        np.testing.assert_allclose(env.execute(np.array(preview["theta"]))["throw"], preview["outcomes"]["throw"])
    assert "from the goal" in page.text_content("#outcome")
    counts = teaching.learner.requests.counts["human"]
    row = page.eval_on_selector("#counts tr[data-teacher='human']", "r => [...r.cells].map(c => c.textContent)")
    assert row[0] == "human" and int(row[1]) >= int(row[4]) > 0 and row[6] == "you"      # asked ≥ timed out > 0
    assert int(row[4]) <= counts["timed out"]
    screenshot(page, "teach-ballarm.png")
    page.click("#submit")
    until(lambda: any(r["id"] == request["id"] for r in human.log), what="the answer to reach the learner")
    log = next(r for r in human.log if r["id"] == request["id"])
    assert log["status"] == "answered" and log["theta"] == preview["theta"]
    page.wait_for_selector("#status:has-text('was taken')")
    history = finish(teaching)
    social = history[(history.teacher == "human") & (history.request == "answered")].iloc[0]
    if social.strategy == "mimic:human":                                    # mimicry executes θ itself first
        assert (teaching.learner.memory.thetas.view() == np.array(preview["theta"])).all(axis=1).any()
    else:                                                                   # emulation takes its outcome as goal
        assert social.goal_0 == log["outcome"][0]


def test_the_scene_zooms_on_the_arm_and_the_goal_and_gives_outcomes_in_units(page, drill):
    env = sgim.envs.BallArm()
    url, _ = drill(env, [("place", [0.8]), ("throw", [9.0, 3.0])])
    page.goto(url)
    shown_request(page)
    assert page.evaluate("window.sgim.state().you") == "human"
    assert "angle 0.800 rad (45.8°)" in page.text_content("#goal")
    one_metre = np.subtract(pixel(page, 1, 1), pixel(page, 0, 1))[0]
    assert one_metre > 120                                                  # the whole scene would give ~35 px
    preview = drag(page, arm_drag(env, 0.8, n=30))
    error = abs(preview["outcomes"]["place"][0] - 0.8)
    assert error < 0.5 / one_metre * 3 and preview["distance"]["value"] == pytest.approx(error)
    assert f"{error:.3f} rad" in page.text_content("#outcome [data-space='place']")
    page.click("#submit")
    request = shown_request(page, other_than="human-0")
    assert request["space"] == "throw"
    box = page.evaluate("window.sgim.view()")
    assert box[0] <= 0 <= 9 <= box[2] and box[1] <= 3 <= box[3]             # the arm and the goal, both in view
    preview = aim(page, env, np.pi / 3, 9.0)
    theta = np.array(preview["theta"])
    landing = env.execute(theta)["throw"]
    np.testing.assert_allclose(preview["outcomes"]["throw"], landing)
    assert preview["distance"]["value"] == pytest.approx(np.hypot(*(landing - [9.0, 3.0])))
    phi, velocity = env._release(theta)                                     # the release the handles set
    assert velocity == pytest.approx(9.0 / env.L, rel=0.05) and abs(phi - (np.pi / 3 - np.pi / 2)) < 0.05
    screenshot(page, "teach-throw.png")
    page.click("#zoom-in")
    smaller = page.evaluate("window.sgim.view()")
    assert smaller[2] - smaller[0] < 0.7 * (box[2] - box[0])
    page.click("#zoom-fit")
    assert page.evaluate("window.sgim.view()")[2] >= 9


def test_a_timeout_is_announced_and_a_decline_clears_the_request_at_once(page, drill):
    env = sgim.envs.BallArm()
    url, human = drill(env, [("place", [0.5], 1.5), ("place", [1.0]), ("throw", [5.0, 2.0])])   # 60 s, then
    page.goto(url)
    first = shown_request(page)
    page.wait_for_selector("#status:has-text('timed out')", timeout=15000)
    assert human.log[0]["id"] == first["id"] and human.log[0]["status"] == "withdrawn"
    second = shown_request(page, other_than=first["id"])
    page.click("#decline")
    until(lambda: (page.evaluate("window.sgim.request()") or {}).get("id") != second["id"], 0.35,
          "the declined request to go")                                     # before the next poll
    page.wait_for_selector("#status:has-text('declined')")
    until(lambda: len(human.log) >= 2)
    assert human.log[1]["id"] == second["id"] and human.log[1]["status"] == "declined"
    until(lambda: "declined" in page.text_content("#history"), 15, "the decline in the history")   # next poll
    assert "timed out" in page.text_content("#history")


def test_the_next_request_shown_before_the_answer_returns_stays_with_what_the_person_began(page, drill):
    """The answer's response can come back after a poll that already shows the learner's next request (a slow
    server): the page must keep that request, and the movement begun for it, instead of clearing them."""
    env = sgim.envs.BallArm()
    url, human = drill(env, [("place", [0.5]), ("place", [1.0])])
    page.goto(url)
    first = shown_request(page)
    drag(page, arm_drag(env, 0.5))
    page.evaluate("""() => {                      // the answer's response is held 2 s; the page's ids are logged
        const fetched = window.fetch;
        window.fetch = async (url, init) => {
            const response = await fetched(url, init);
            if (String(url).includes("/api/answer")) await new Promise((done) => setTimeout(done, 2000));
            return response;
        };
        window.shownIds = [];
        setInterval(() => window.shownIds.push((window.sgim.request() || {}).id || null), 10);
    }""")
    page.click("#submit")
    second = shown_request(page, other_than=first["id"])                  # shown while the answer is held
    begun = drag(page, arm_drag(env, 1.0))["theta"]
    page.wait_for_selector("#status:has-text('demonstration sent')", timeout=10000)
    time.sleep(0.2)
    ids = page.evaluate("window.shownIds")
    assert None not in ids[ids.index(second["id"]):], "the next request left the page when the answer returned"
    assert page.evaluate("window.sgim.request().id") == second["id"]
    assert page.evaluate("window.sgim.preview() && window.sgim.preview().theta") == begun
    assert human.log[0]["id"] == first["id"] and human.log[0]["status"] == "answered"


def test_a_reload_or_a_second_tab_neither_loses_nor_duplicates_a_request(page, teach):
    teaching, (url, _) = teach()
    page.goto(url)
    first = shown_request(page)
    page.reload()
    assert shown_request(page)["id"] == first["id"]
    other = page.context.new_page()
    other.goto(url)
    assert shown_request(other)["id"] == first["id"]
    if first["space"] == "place":
        drag(other, arm_drag(teaching.env, 0.8))
    else:
        aim(other, teaching.env, 1.0, 6.0)
    other.click("#submit")
    other.wait_for_selector("#status:has-text('was taken')")
    again = page.evaluate("""async ([id, trace]) => {
        const r = await fetch('/api/answer', {method: 'POST', headers: {'Content-Type': 'application/json',
            'X-Sgim-Token': new URLSearchParams(location.search).get('token')},
            body: JSON.stringify({request: id, trace, options: {rest: false}})});
        return [r.status, await r.json()];
    }""", [first["id"], {"points": [[2.5, 1.0], [2.0, 2.5]], "times": [0, 0.5]}])
    assert again[0] == 409 and "no longer" in again[1]["error"]              # the first answer stands
    until(lambda: len(teaching.humans[0].log) >= 1)
    assert [row["status"] for row in teaching.humans[0].log if row["id"] == first["id"]] == ["answered"]
    other.close()


def test_a_wrong_token_gets_403_and_a_bad_body_400(page, teach):
    teaching, (url, _) = teach()
    response = page.goto(url.replace("token=", "token=x"))
    assert response.status == 403 and "token" in page.content()
    token = url.split("token=")[1]
    bad = page.request.post(url.split("?")[0] + "api/preview", data={"trace": {"points": "everywhere"}},
                            headers={"X-Sgim-Token": token})
    assert bad.status == 400 and "trace" in bad.json()["error"]
    assert teaching.desk.pending() is not None and teaching.desk.pending().status == "pending"


def test_planar_arm_demonstrated_on_the_page_and_replayed_without_the_person(page, teach):
    teaching, (url, _) = teach(environment="planar_arm", movements=100)
    page.goto(url)
    request = shown_request(page)
    trail = np.stack([np.linspace(1.0, 0.2, 20), np.linspace(0.0, 0.6, 20)], axis=1)
    preview = drag(page, trail)
    np.testing.assert_allclose(preview["outcomes"]["hand"], [0.2, 0.6], atol=0.01)   # within a pixel or two
    assert " m" in page.text_content("#outcome")
    screenshot(page, "teach-planar-arm.png")
    page.click("#submit")
    page.wait_for_selector("#status:has-text('was taken')")
    history = finish(teaching)
    np.testing.assert_array_equal(teaching.learner.memory.thetas.view()[0], preview["theta"])
    log = teaching.out / "demonstrations" / "human.parquet"
    assert request["id"] == sgim.teachers.human.read_log(log)[0][0]["id"]
    replay = sgim.teachers.ReplayTeacher(log, teaching.env)
    config = teaching.learner.config
    again = sgim.SGIMACTS(teaching.env, [replay], config, seed=teaching.experiment.seed_sequence("mimic:human", 0),
                          condition="mimic:human", seed_label=0).run(teaching.learner.movements)
    assert again.history.equals(history)


def test_mujoco_arm_demonstrated_by_dragging_the_hand_onto_the_shelf(page, drill):
    if not CI:
        pytest.importorskip("sgim.envs.mujoco", reason="MuJoCo is not installed (pip install 'sgim[mujoco]')")
    from sgim.envs.mujoco.arm import MujocoArm

    env = MujocoArm(threads=1)
    url, human = drill(env, [("place", [-0.5])])
    page.goto(url)
    shown_request(page)
    assert page.is_checked("input[name='set_down']")                        # the option placing requests want
    assert "x on the shelf −0.50 m" in page.text_content("#goal")
    start = env.palm(env.q0)[0]
    path = np.stack([np.linspace(start[0], -0.5, 25), np.linspace(start[1], 1.05, 25)], axis=1)
    path[:, 1] += 0.25 * np.sin(np.linspace(0, np.pi, 25))                 # over the shelf's front edge
    preview = drag(page, path)
    theta = np.array(preview["theta"])
    assert preview["outcomes"] == {k: v.tolist() for k, v in env.execute(theta).items()}   # the real MuJoCo
    assert abs(preview["outcomes"]["place"][0] + 0.5) < 0.02
    screenshot(page, "teach-mujoco-arm.png")
    page.click("#submit")
    until(lambda: len(human.log) == 1)
    assert human.log[0]["status"] == "answered" and human.log[0]["outcome_space"] == "place"


def test_armtoolstoys_demonstrated_by_dragging_the_hand_through_a_sticks_handle(page, drill):
    from sgim.envs.armtoolstoys_world import STICK_HANDLES

    env = sgim.envs.ArmToolsToys()
    handle = STICK_HANDLES[0] + [0.04, 0.03]                         # the drag passes near, not on, the handle
    path = np.concatenate([np.linspace([0.0, 1.0], handle, 15), np.linspace(handle, [-0.3, 0.7], 15)])
    goal = env.execute(env.fit_sketch(path, np.linspace(0, 2, 30), grasp=True))["stick1"]
    url, human = drill(env, [("stick1", goal.tolist())])
    page.goto(url)
    shown_request(page)
    assert page.is_checked("input[name='grasp']")                       # the option a stick's request wants
    preview = drag(page, path)
    theta = np.array(preview["theta"])
    assert preview["outcomes"] == {k: v.tolist() for k, v in env.execute(theta).items()}   # the world's own
    rest = env.execute(np.zeros(env.policy_space.dim))["stick1"]
    assert not np.allclose(preview["outcomes"]["stick1"], rest)          # the stick was picked up and moved
    np.testing.assert_allclose(np.reshape(preview["outcomes"]["hand"], (5, 3))[-1, :2], [-0.3, 0.7], atol=0.05)
    page.click("#submit")
    until(lambda: len(human.log) == 1)
    assert human.log[0]["status"] == "answered" and human.log[0]["outcome_space"] == "stick1"


def test_two_people_are_asked_only_while_their_page_is_open_and_answer_only_their_own(page, teach):
    people = {"name": "people", "strategies": ["autonomous", "mimic:ann", "mimic:ben"]}
    teaching, (ann_url, ben_url, _) = teach(people, timeout=40.0, movements=20000, names=("ann", "ben"),
                                            presence=1.0)
    page.goto(ann_url)
    first = shown_request(page)
    assert first["teacher"] == "ann" and teaching.desk.history()[-1]["teacher"] == "ann"
    assert all(r["teacher"] == "ann" for r in teaching.desk.history())     # ben's page is not open: never asked
    page.click("#decline")
    ben = page.context.new_page()
    ben.goto(ben_url)
    page.close()                                                           # ann leaves: only ben is there
    request = shown_request(ben, seconds_left=25.0, timeout=90.0)         # one with time left to answer it
    assert request["teacher"] == "ben"
    ann = ben.context.new_page()
    ann.goto(ann_url)
    until(lambda: ann.evaluate("window.sgim.ready()"))
    assert ann.evaluate("window.sgim.request()") is None                   # ben's request is not on ann's page
    refused = ann.evaluate("""async (id) => {
        const r = await fetch('/api/decline', {method: 'POST', headers: {'Content-Type': 'application/json',
            'X-Sgim-Token': new URLSearchParams(location.search).get('token')}, body: JSON.stringify({request: id})});
        return [r.status, (await r.json()).error];
    }""", request["id"])
    assert refused == [403, f"request {request['id']} is for ben, not for ann"]
    assert "ben" in ann.text_content("#ask")                               # ann sees whom the learner asks
    if request["space"] == "place":
        drag(ben, arm_drag(teaching.env, request["goal"][0]))
    else:
        aim(ben, teaching.env, 1.0, 6.0)
    screenshot(ben, "teach-two-people.png")
    ben.click("#submit")
    until(lambda: any(r["status"] == "answered" for r in teaching.humans[1].log))
    history = finish(teaching)
    asked = history[history.teacher.isin(["ann", "ben"]) & (history.request != "not asked")]
    assert set(asked.teacher) == {"ann", "ben"}
    answered = history[history.request == "answered"]
    assert list(answered.teacher) == ["ben"] and list(answered.strategy) == ["mimic:ben"]
