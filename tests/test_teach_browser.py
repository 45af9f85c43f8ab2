"""The web room in a real browser (Debian's Chromium driven by Playwright): a test plays the person.

Under CI (CI=true) these tests must run; elsewhere, without Chromium or Playwright, they skip with a reason.
Simulated drags have irregular timing, so the tests assert positions (angles, hand positions), never speeds.
Set SGIM_SCREENSHOTS=<directory> to keep the pages' screenshots (docs/your-own-teacher.md's comes from here).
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
    return {**browser_context_args, "viewport": {"width": 1400, "height": 820}}


@pytest.fixture
def teach(tmp_path):
    """Start a teaching run served on a free port: ``teach(condition, ...) -> (teaching, url)``."""
    started = []

    def start(condition="mimic:human", timeout=30.0, movements=200, environment="ballarm"):
        teachers = "paper" if condition == "sgim-acts" else "none"
        experiment = Experiment(conditions=(condition,), seeds=(0,), movements=movements, eval_every=100,
                                environment={"factory": environment, "params": {}},
                                teachers={"factory": teachers, "seed": 0, "params": {}})
        teaching = Teaching(experiment, tmp_path / f"run{len(started)}", Humans(("human",), timeout=timeout),
                            condition)
        urls = []
        thread = threading.Thread(target=serve, args=(teaching,), kwargs={"announce": urls.append}, daemon=True)
        thread.start()
        while not urls:
            time.sleep(0.01)
        started.append((teaching, thread))
        return teaching, urls[0].split()[-1]

    yield start
    for teaching, thread in started:
        teaching.stop()
        thread.join(30)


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
        page.screenshot(path=str(Path(directory) / name))


def shown_request(page, seconds_left=0.0, timeout=20.0):
    """The request the page shows, once it shows one with more than ``seconds_left`` seconds to answer.

    Waited for and read in one step in the page: a request can be withdrawn between two separate reads.
    """
    handle = page.wait_for_function(
        "(s) => { const r = window.sgim.request(); return r && r.seconds_left > s ? r : null; }",
        arg=seconds_left, timeout=timeout * 1000)
    return handle.json_value()


def drag(page, points):
    """Press at the first scene point, move through the others, let go (page coordinates from the page)."""
    pixels = [page.evaluate("([x, y]) => window.sgim.toPage(x, y)", [float(x), float(y)]) for x, y in points]
    page.mouse.move(*pixels[0])
    page.mouse.down()
    for x, y in pixels[1:]:
        page.mouse.move(x, y)
    page.mouse.up()
    until(lambda: page.evaluate("window.sgim.preview() !== null"), 10, "the preview")
    return page.evaluate("window.sgim.preview()")


def arm_drag(env, end, radius=2.5, n=25):
    """Pointer positions turning the arm from φ = 0 to ``end`` (the pointer's distance from the pivot is free)."""
    angles = np.linspace(0.0, end, n)
    return np.stack([radius * np.cos(angles), env.H + radius * np.sin(angles)], axis=1)


def test_a_person_drags_previews_and_submits_and_the_learner_stores_it(page, teach):
    teaching, url = teach("sgim-acts", timeout=0.01, movements=3000)
    human = teaching.humans[0]
    page.goto(url)
    until(lambda: teaching.learner.movements >= 600, 60, "600 movements")   # some history for the live view
    human.timeout = 60.0
    request = shown_request(page, seconds_left=30.0, timeout=90.0)          # one asked after the change
    env = teaching.env
    end = request["goal"][0] if request["space"] == "place" else 1.0
    preview = drag(page, arm_drag(env, end))
    page.wait_for_selector("#result:has-text('this movement')")
    theta = np.array(preview["theta"])
    assert abs(env.simulate(theta[None])["phi"][0] - end) < 0.15             # the arm ends where it was dragged
    if request["space"] == "place":
        assert "place" in preview["outcomes"]                               # "end at rest" is on for placing
    screenshot(page, "teach-ballarm.png")
    page.click("#submit")
    page.wait_for_selector("#status:has-text('answered')")
    until(lambda: any(row["id"] == request["id"] for row in human.log), what="the answer to reach the learner")
    row = next(row for row in human.log if row["id"] == request["id"])
    assert row["status"] == "answered" and row["theta"] == preview["theta"]
    assert len(row["trace_x"]) == 25
    history = finish(teaching)
    social = history[(history.teacher == "human") & (history.request == "answered")].iloc[0]
    if social.strategy == "mimic:human":                                    # mimicry executes θ itself first
        assert (teaching.learner.memory.thetas.view() == theta).all(axis=1).any()
    else:                                                                   # emulation takes its outcome as goal
        assert social.goal_0 == row["outcome"][0]


def test_a_request_left_unanswered_is_withdrawn_and_recorded_as_timed_out(page, teach):
    teaching, url = teach(timeout=1.5)
    page.goto(url)
    first = shown_request(page)
    until(lambda: (page.evaluate("window.sgim.request()") or {}).get("id") != first["id"], 10, "the withdrawal")
    log = teaching.humans[0].log
    assert log[0]["id"] == first["id"] and log[0]["status"] == "withdrawn"
    row = finish(teaching).iloc[0]
    assert [row.teacher, row.request] == ["human", "timed out"] and row.strategy.endswith(":human")


def test_declining_on_the_page_is_recorded_with_the_strategy_asked(page, teach):
    teaching, url = teach()
    page.goto(url)
    first = shown_request(page)
    page.click("#decline")
    page.wait_for_selector("#status:has-text('declined')")
    until(lambda: len(teaching.humans[0].log) >= 1)
    assert teaching.humans[0].log[0]["status"] == "declined"
    row = finish(teaching).iloc[0]
    assert [row.teacher, row.request] == ["human", "declined"] and row.strategy.endswith(":human")
    assert first["id"] == teaching.humans[0].log[0]["id"]


def test_a_reload_or_a_second_tab_neither_loses_nor_duplicates_a_request(page, teach):
    teaching, url = teach()
    page.goto(url)
    first = shown_request(page)
    page.reload()
    assert shown_request(page)["id"] == first["id"]
    other = page.context.new_page()
    other.goto(url)
    assert shown_request(other)["id"] == first["id"]
    drag(other, arm_drag(teaching.env, 0.8))
    other.click("#submit")
    other.wait_for_selector("#status:has-text('answered')")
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
    teaching, url = teach()
    response = page.goto(url.replace("token=", "token=x"))
    assert response.status == 403 and "token" in page.content()
    token = url.split("token=")[1]
    bad = page.request.post(url.split("?")[0] + "api/preview", data={"trace": {"points": "everywhere"}},
                            headers={"X-Sgim-Token": token})
    assert bad.status == 400 and "trace" in bad.json()["error"]
    assert teaching.desk.pending() is not None and teaching.desk.pending().status == "pending"


def test_planar_arm_demonstrated_on_the_page_and_replayed_without_the_person(page, teach):
    teaching, url = teach(environment="planar_arm", movements=100)
    page.goto(url)
    request = shown_request(page)
    trail = np.stack([np.linspace(1.0, 0.2, 20), np.linspace(0.0, 0.6, 20)], axis=1)
    preview = drag(page, trail)
    np.testing.assert_allclose(preview["outcomes"]["hand"], [0.2, 0.6], atol=0.02)   # within a pixel or two
    screenshot(page, "teach-planar-arm.png")
    page.click("#submit")
    page.wait_for_selector("#status:has-text('answered')")
    history = finish(teaching)
    np.testing.assert_array_equal(teaching.learner.memory.thetas.view()[0], preview["theta"])
    log = teaching.out / "demonstrations" / "human.parquet"
    assert request["id"] == sgim.teachers.human.read_log(log)[0][0]["id"]
    replay = sgim.teachers.ReplayTeacher(log, teaching.env)
    config = teaching.learner.config
    again = sgim.SGIMACTS(teaching.env, [replay], config, seed=teaching.experiment.seed_sequence("mimic:human", 0),
                          condition="mimic:human", seed_label=0).run(teaching.learner.movements)
    assert again.history.equals(history)
