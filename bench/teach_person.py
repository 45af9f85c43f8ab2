"""The page of ``sgim teach`` used by an emulated person (``bench/emulated_person.py``): how precisely can one teach?

    nice -n 10 .venv/bin/python bench/teach_person.py aim --out results/bench/aim-after      # the aiming drill
    nice -n 10 .venv/bin/python bench/teach_person.py learn --seeds 0 3 --out results/bench/person   # (in parallel:
    nice -n 10 .venv/bin/python bench/teach_person.py learn --seeds 1 4 --out results/bench/person   #  wall-bound)
    nice -n 10 .venv/bin/python bench/teach_person.py learn --seeds 2 --out results/bench/person
    nice -n 10 .venv/bin/python bench/teach_person.py baselines results/bench/person   # optional: ahead of summary
    nice -n 10 .venv/bin/python bench/teach_person.py summary results/bench/person

The aiming drill before the page was made for teaching: the same ``aim`` command from the commit that added this
script (its page is the one before), ``--out results/bench/aim-before``.

``aim``: fixed goals (``--goals`` placing angles drawn uniformly, as many throwing goals drawn from BallArm's
throwing benchmark, seed 0) are asked one after the other through the real page; the person answers each (up to
5 tries with the preview) and the outcome of what they submitted is compared with the goal: the aiming error,
in radians for placing and metres for throwing (median, 90th percentile), and the seconds per request.

``learn``: SGIM-ACTS on BallArm with the paper's three teachers and the emulated person (``[human]`` defaults:
κ = 4, 120 s timeout), ``--movements`` per seed, evaluated every 1000; per seed the demonstrations given, the
final placing and throwing errors, and the seconds per request. ``summary`` prints them beside SAGG-RIAC and
SGIM-ACTS with the scripted teachers only, run here on the same seeds (the same seed sequences). Chromium's own
CPU time is not in the CPU-seconds printed (this process's only). When the page shows no preview of a movement
within 15 s, the person looks again (the stall is printed and kept in ``person.json`` with what the page held
and a screenshot, ``stall-N.png``); twice on one request, they reload the page.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

import sgim
from emulated_person import Person, until
from sgim.experiment.spec import Experiment, environment_and_teachers
from sgim.teachers.human import HumanTeacher, RequestDesk
from sgim.web.room import Room
from sgim.web.server import RoomServer
from sgim.web.teach import Humans, Teaching, serve

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
VIEWPORT = {"width": 1400, "height": 820}


def browser():
    """A Playwright Chromium (Debian's) and its context manager."""
    from playwright.sync_api import sync_playwright

    chromium = shutil.which("chromium") or "/usr/bin/chromium"
    manager = sync_playwright().start()
    return manager, manager.chromium.launch(executable_path=chromium, args=ARGS)


def drill_goals(env: sgim.envs.BallArm, n: int) -> list[tuple[str, list[float]]]:
    """``n`` placing and ``n`` throwing goals, interleaved (seed 0)."""
    rng = np.random.default_rng(0)
    place = rng.uniform(-np.pi, np.pi, n)
    bench = env.benchmark()["throw"]
    throw = bench[rng.choice(len(bench), n, replace=False)]
    return [pair for i in range(n) for pair in (("place", [float(place[i])]), ("throw", throw[i].tolist()))]


def drill_url(env, desk) -> tuple[RoomServer, str]:
    """The page of a room without a learner (its live view stays empty)."""
    room = Room(env, desk, lambda: {"status": "aiming drill"}, ("person",))
    server = RoomServer(room)
    threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.2}, daemon=True).start()
    return server, server.url


def aim(args: argparse.Namespace) -> None:
    env = sgim.envs.BallArm()
    desk = RequestDesk()
    human = HumanTeacher("person", env, desk, timeout=120.0)
    goals = drill_goals(env, args.goals)
    asking = threading.Thread(target=lambda: [human.demonstrate(s, np.array(g), np.random.default_rng(0))
                                              for s, g in goals], daemon=True)
    server, url = drill_url(env, desk)
    manager, chromium = browser()
    page = chromium.new_page(viewport=VIEWPORT)
    page.goto(url)
    until(page, "window.sgim && window.sgim.ready()", 30)
    asking.start()
    person = Person(page, np.random.default_rng(args.seed))
    done = []
    cpu = time.process_time()
    while len(done) < len(goals):
        until(page, "window.sgim.request() !== null", 60)
        if (demonstration := person.demonstrate()) is None:
            continue
        done.append(demonstration)
        print(f"{len(done):3d} {done[-1].space:5s} goal {np.round(done[-1].goal, 2).tolist()} submitted "
              f"{None if done[-1].submitted is None else np.round(done[-1].submitted, 2).tolist()} after "
              f"{len(done[-1].tries)} tries, {done[-1].seconds:.1f} s", flush=True)
    asking.join(30)
    chromium.close()
    manager.stop()
    server.shutdown()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "aim.json").write_text(json.dumps([dataclasses.asdict(d) for d in done], indent=1))
    report_aim(done)
    print(f"CPU: {time.process_time() - cpu:.1f} s in this process (machine shared; Chromium not counted)")


def aiming_errors(done) -> dict[str, np.ndarray]:
    """Per outcome type, the submitted outcomes' errors (rad / m) for the goals asked."""
    from emulated_person import wrap

    out: dict[str, list[float]] = {"place": [], "throw": []}
    for d in done:
        d = d if isinstance(d, dict) else dataclasses.asdict(d)
        if d["submitted"] is None:
            out[d["space"]].append(np.inf)
        elif d["space"] == "place":
            out["place"].append(abs(wrap(d["goal"][0] - d["submitted"][0])))
        else:
            out["throw"].append(float(np.hypot(*np.subtract(d["goal"], d["submitted"]))))
    return {k: np.array(v) for k, v in out.items()}


def report_aim(done) -> None:
    errors = aiming_errors(done)
    for space, unit in (("place", "rad"), ("throw", "m")):
        e = errors[space]
        if len(e):
            print(f"{space}: aiming error median {np.median(e):.3f} {unit}, p90 {np.percentile(e, 90):.3f} {unit} "
                  f"(n = {len(e)})")
    seconds = [d.seconds if not isinstance(d, dict) else d["seconds"] for d in done]
    tries = [len(d.tries) if not isinstance(d, dict) else len(d["tries"]) for d in done]
    print(f"per request: median {np.median(seconds):.1f} s, {np.mean(tries):.1f} tries on average")


def learn(args: argparse.Namespace) -> None:
    out = Path(args.out)
    for seed in args.seeds:
        experiment = Experiment(conditions=("sgim-acts",), seeds=(seed,), movements=args.movements, eval_every=1000)
        folder = out / f"seed-{seed}"
        if (folder / "person.json").exists():
            print(f"seed {seed}: done already ({folder})")
            continue
        shutil.rmtree(folder, ignore_errors=True)
        teaching = Teaching(experiment, folder, Humans(("person",)), "sgim-acts", seed)
        urls: list[str] = []
        cpu, wall = time.process_time(), time.perf_counter()
        thread = threading.Thread(target=serve, args=(teaching,), kwargs={"announce": urls.append}, daemon=True)
        thread.start()
        while not urls:
            time.sleep(0.01)
        manager, chromium = browser()
        page = chromium.new_page(viewport=VIEWPORT)
        page.goto(urls[0].split()[-1])
        person = Person(page, np.random.default_rng(seed))
        done, stalls, stalled_on = [], [], []
        while thread.is_alive():
            try:
                until(page, "window.sgim.request() !== null", 2)
            except TimeoutError:                     # no request for two seconds: the learner is exploring
                continue
            try:
                demonstration = person.demonstrate()
            except TimeoutError as exc:              # the page showed no preview: look again, as a person would
                stalls.append(str(exc) + " " + stalled(page, folder / f"stall-{len(stalls)}.png"))
                print(f"seed {seed}: {stalls[-1]} (the person looks again)", flush=True)
                stalled_on.append(person.pending())
                if len(stalled_on) >= 2 and stalled_on[-1] == stalled_on[-2]:
                    page.reload()                    # twice on one request: the person reloads the page
                    until(page, "window.sgim && window.sgim.ready()", 30)
                continue
            if demonstration is not None:
                done.append(demonstration)
        thread.join()
        chromium.close()
        manager.stop()
        final = teaching.evaluations[-1]
        result = {"seed": seed, "movements": teaching.learner.movements, "final": final,
                  "requests": teaching.learner.requests.counts.get("person"),
                  "demonstrations": [dataclasses.asdict(d) for d in done], "stalls": stalls,
                  "wall_seconds": time.perf_counter() - wall, "cpu_seconds": time.process_time() - cpu}
        (folder / "person.json").write_text(json.dumps(result, indent=1, default=float))
        print(f"seed {seed}: {result['requests']}; final throw {final['throw']:.4f} place {final['place']:.4f}; "
              f"{result['wall_seconds']:.0f} s wall, {result['cpu_seconds']:.0f} CPU-s", flush=True)
        report_aim(done)


def stalled(page, screenshot: Path) -> str:
    """What the page held when it showed no preview (kept with the run: the aiming handles, the options, the
    view, the canvas on the page), and a screenshot of it."""
    page.screenshot(path=str(screenshot))
    state = page.evaluate("""() => ({aim: window.sgim.aim(), view: window.sgim.view(),
        options: [...document.querySelectorAll('#options input')].map((b) => `${b.name}=${b.checked}`),
        canvas: document.querySelector('canvas').getBoundingClientRect().toJSON()})""")
    return f"[page: {json.dumps(state)}; {screenshot.name}]"


def baselines(seeds: list[int], movements: int, cache: Path | None = None) -> dict[str, dict[int, dict]]:
    """SAGG-RIAC and scripted SGIM-ACTS on the same seeds (the same seed sequences as the taught runs), each run
    kept in ``cache`` (a JSON file) once done."""
    experiment = Experiment(conditions=("sagg-riac", "sgim-acts"), seeds=tuple(seeds), movements=movements)
    env, teachers = environment_and_teachers(experiment)
    done = json.loads(cache.read_text()) if cache is not None and cache.exists() else {}
    out: dict[str, dict[int, dict]] = {}
    for condition in experiment.condition_names:
        config = experiment.condition_config(condition, [t.name for t in teachers])
        for seed in seeds:
            key = f"{condition}/{seed}/{movements}"
            if key not in done:
                cpu = time.process_time()
                learner = sgim.SGIMACTS(env, teachers, config, seed=experiment.seed_sequence(condition, seed))
                learner.run(movements)
                done[key] = {**sgim.evaluate(learner, env), "cpu_seconds": time.process_time() - cpu}
                print(f"{key}: throw {done[key]['throw']:.4f} place {done[key]['place']:.4f}, "
                      f"{done[key]['cpu_seconds']:.0f} CPU-s", flush=True)
                if cache is not None:
                    cache.write_text(json.dumps(done, indent=1, default=float))
            out.setdefault(condition, {})[seed] = done[key]
    return out


def summary(args: argparse.Namespace) -> None:
    results = [json.loads(p.read_text()) for p in sorted(Path(args.directory).glob("seed-*/person.json"))]
    if not results:
        raise SystemExit(f"no seed-*/person.json under {args.directory}")
    seeds = [r["seed"] for r in results]
    movements = results[0]["movements"]
    cpu = time.process_time()
    base = baselines(seeds, movements, Path(args.directory) / "baselines.json")
    print(f"BallArm, {movements} movements, seeds {seeds} (baselines: {time.process_time() - cpu:.0f} CPU-s)\n")
    print("| seed | person asked | answered | declined | timed out | s per request | SGIM-ACTS + person throw / place "
          "| SGIM-ACTS scripted throw / place | SAGG-RIAC throw / place |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in results:
        c, f = r["requests"], r["final"]
        s = [d["seconds"] for d in r["demonstrations"]]
        sa, sg = base["sagg-riac"][r["seed"]], base["sgim-acts"][r["seed"]]
        print(f"| {r['seed']} | {sum(c.values())} | {c['answered']} | {c['declined']} | {c['timed out']} | "
              f"{np.median(s) if s else float('nan'):.1f} | {f['throw']:.4f} / {f['place']:.4f} | "
              f"{sg['throw']:.4f} / {sg['place']:.4f} | {sa['throw']:.4f} / {sa['place']:.4f} |")
    for name, pick in (("SGIM-ACTS + person", lambda r: r["final"]), ("SGIM-ACTS scripted",
                       lambda r: base["sgim-acts"][r["seed"]]), ("SAGG-RIAC", lambda r: base["sagg-riac"][r["seed"]])):
        throw = [pick(r)["throw"] for r in results]
        place = [pick(r)["place"] for r in results]
        print(f"{name}: throw {np.mean(throw):.4f} ± {np.std(throw):.4f}, place {np.mean(place):.4f} ± "
              f"{np.std(place):.4f} (mean ± std over seeds)")
    report_aim([d for r in results for d in r["demonstrations"]])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    drill = commands.add_parser("aim", help="the aiming drill: fixed goals, no learner")
    drill.add_argument("--goals", type=int, default=20, help="placing goals, and as many throwing goals")
    drill.add_argument("--seed", type=int, default=0, help="the person's hand tremor")
    drill.add_argument("--out", default=tempfile.mkdtemp())
    runs = commands.add_parser("learn", help="SGIM-ACTS taught by the emulated person")
    runs.add_argument("--seeds", type=int, nargs="+", default=[0])
    runs.add_argument("--movements", type=int, default=8000)
    runs.add_argument("--out", default="results/bench/person")
    table = commands.add_parser("summary", help="the learn runs beside SAGG-RIAC and scripted SGIM-ACTS")
    table.add_argument("directory")
    base = commands.add_parser("baselines", help="only SAGG-RIAC and scripted SGIM-ACTS (kept for summary)")
    base.add_argument("directory")
    base.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    base.add_argument("--movements", type=int, default=8000)
    args = parser.parse_args()
    if args.command == "baselines":
        baselines(args.seeds, args.movements, Path(args.directory) / "baselines.json")
        return
    {"aim": aim, "learn": learn, "summary": summary}[args.command](args)


if __name__ == "__main__":
    main()
