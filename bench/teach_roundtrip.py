"""How long a demonstration round-trip of ``sgim teach`` takes, over HTTP and in a real browser.

Run by hand:  .venv/bin/python bench/teach_roundtrip.py [--rounds 30] [--browser-rounds 10]

HTTP (no browser): for each request of a BallArm ``mimic:human`` run, POST /api/preview (fit the 25-point
trace, execute θ, animate it) then POST /api/answer, and time until the learner has its demonstration (the
request leaves the desk). Browser (Debian's Chromium via Playwright, when installed): drag the arm on the
canvas, wait for the preview, click Submit, and time from the mouse's release to the page saying
"answered"; and from a request's posting to the page showing it (the page polls every 0.4 s). Prints
medians and 90th percentiles, and the CPU seconds of this process.
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
import threading
import time
import urllib.request
from pathlib import Path

import numpy as np

from sgim.experiment.spec import Experiment
from sgim.web.teach import Humans, Teaching, serve

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]


def start(out: Path, movements: int) -> tuple[Teaching, str, threading.Thread]:
    experiment = Experiment(conditions=("mimic:human",), seeds=(0,), movements=movements, eval_every=100,
                            teachers={"factory": "none", "params": {}})
    teaching = Teaching(experiment, out, Humans(("human",), timeout=60.0), "mimic:human")
    urls: list[str] = []
    thread = threading.Thread(target=serve, args=(teaching,), kwargs={"announce": urls.append}, daemon=True)
    thread.start()
    while not urls:
        time.sleep(0.01)
    return teaching, urls[0].split()[-1], thread


def post(base: str, token: str, path: str, body: dict) -> dict:
    request = urllib.request.Request(base + path, json.dumps(body).encode(),
                                     {"Content-Type": "application/json", "X-Sgim-Token": token})
    with urllib.request.urlopen(request) as response:
        return json.loads(response.read())


def summary(name: str, values: list[float]) -> None:
    ms = np.array(values) * 1000
    print(f"{name:<44} median {np.median(ms):7.1f} ms   p90 {np.percentile(ms, 90):7.1f} ms   (n={len(ms)})")


def http_rounds(rounds: int) -> None:
    teaching, url, thread = start(Path(tempfile.mkdtemp()), 10 * rounds)
    base, token = url.split("/?token=")
    angles = np.linspace(0.0, 1.2, 25)
    trace = {"points": np.stack([2.5 * np.cos(angles), 1 + 2.5 * np.sin(angles)], 1).tolist(),
             "times": np.linspace(0, 1.5, 25).tolist()}
    previews, answers, trips = [], [], []
    for _ in range(rounds):
        request = teaching.desk.wait_for_request(30)
        t0 = time.perf_counter()
        post(base, token, "/api/preview", {"trace": trace, "options": {"rest": True}})
        t1 = time.perf_counter()
        post(base, token, "/api/answer", {"request": request.id, "trace": trace, "options": {"rest": True}})
        t2 = time.perf_counter()
        while teaching.desk.pending() is request:
            time.sleep(0.0005)
        t3 = time.perf_counter()
        previews.append(t1 - t0)
        answers.append(t2 - t1)
        trips.append(t3 - t0)
    teaching.stop()
    thread.join(30)
    summary("HTTP preview (fit + execute + animation)", previews)
    summary("HTTP answer", answers)
    summary("HTTP preview + answer until the learner has it", trips)


def browser_rounds(rounds: int) -> None:
    chromium = shutil.which("chromium")
    if chromium is None:
        print("no Chromium: browser rounds skipped")
        return
    from playwright.sync_api import sync_playwright

    teaching, url, thread = start(Path(tempfile.mkdtemp()), 10 * rounds)
    trips = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=ARGS)
        page = browser.new_page(viewport={"width": 1400, "height": 820})
        page.goto(url)
        shown = []
        for _ in range(rounds):
            page.wait_for_selector("#request.asking")
            request = teaching.desk.wait_for_request(30)
            while page.evaluate("(window.sgim.request() || {}).id") != request.id:
                time.sleep(0.002)
            shown.append(time.time() - request.asked)
            pixels = [page.evaluate("([x, y]) => window.sgim.toPage(x, y)", [2.5 * np.cos(a), 1 + 2.5 * np.sin(a)])
                      for a in np.linspace(0.0, 1.2, 25)]
            page.mouse.move(*pixels[0])
            page.mouse.down()
            for x, y in pixels[1:]:
                page.mouse.move(x, y)
            t0 = time.perf_counter()
            page.mouse.up()
            page.wait_for_selector("#result:has-text('this movement')")
            page.click("#submit")
            page.wait_for_selector("#status:has-text('answered')")
            trips.append(time.perf_counter() - t0)
            page.evaluate("document.getElementById('status').textContent = ''; "
                          "document.getElementById('result').textContent = ''")
        browser.close()
    teaching.stop()
    thread.join(30)
    summary("browser: request posted → shown on the page", shown)
    summary("browser: release → preview → Submit → answered", trips)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=30)
    parser.add_argument("--browser-rounds", type=int, default=10)
    args = parser.parse_args()
    cpu, wall = time.process_time(), time.perf_counter()
    http_rounds(args.rounds)
    browser_rounds(args.browser_rounds)
    print(f"total: {time.perf_counter() - wall:.1f} s wall, {time.process_time() - cpu:.1f} CPU-s in this process "
          f"(Chromium's own CPU not counted)")


if __name__ == "__main__":
    main()
