"""A person emulated in Chromium: reads a request off the page, demonstrates with real mouse events, checks the
preview, tries again, submits (used by ``bench/teach_person.py``).

What the person knows is what the page shows: the goal and the preview's outcome as the page prints them (its
numbers, at the precision it prints them), and where things are on the screen (the page's own drawing, through
``window.sgim.toPage``). Every pointer position is a whole CSS pixel after a hand tremor of ``TREMOR`` px; the
events' time stamps are the browser's own (real event-loop jitter). Up to ``TRIES`` aimed tries per request,
each corrected from the last previews; the best try is redone if it was not the last, and then submitted.

Placing (BallArm): grab the arm's tip and drag it steadily along its circle to the goal angle, letting go at the
end without pausing (what a person does unless told otherwise). A correction adds the angle still missing.

Throwing, on a page without an aiming control: wind the arm back and flick it forward through the release angle
that launches at ``LAUNCH`` (a swing whose size sets how far the ball goes); the size is corrected by secant steps
on the landing distance. On a page with release handles (``window.sgim.aim``): the arrow is the ball's velocity
at release, so the person aims as a ball player would: from about the pivot's height, up at √(2g·rise) to reach
the apex, across fast enough to land at the goal in the time up and down; the arm goes perpendicular to the arrow.
A correction aims farther (higher) by what the preview fell short (low): the aim point moves by the miss.

Practice (placing, and throwing without handles): the first try of a request starts from the settings that served
the nearest goal of the same type before (for placing, the offset between the angle dragged to and the goal).
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

TRIES = 5             # aimed tries per request
TREMOR = 0.5          # px: standard deviation of the hand's position error, before rounding to a whole pixel
LAUNCH = math.pi / 4  # the launch direction a thrower starts from (45°, the classic farthest throw)
NUMBER = re.compile(r"[-−]?\d+(?:\.\d+)?")


def numbers(text: str) -> list[float]:
    """The numbers of a text as the page prints them (a typographic minus is a minus)."""
    return [float(m.replace("−", "-")) for m in NUMBER.findall(text)]


def until(page: Any, script: str, timeout: float, arg: Any = None) -> None:
    """Poll ``script`` on the page until it is true (the page's CSP forbids Playwright's wait_for_function)."""
    end = time.monotonic() + timeout
    while not page.evaluate(script, arg):
        if time.monotonic() > end:
            raise TimeoutError(f"the page never made {script!r} true")
        time.sleep(0.02)


def wrap(angle: float) -> float:
    """An angle in (−π, π]."""
    return angle - 2 * math.pi * math.ceil((angle - math.pi) / (2 * math.pi))


@dataclass
class Try:
    """One aimed try: the control's settings and the outcome the page printed (None: no outcome of that type)."""

    settings: tuple[float, ...]
    outcome: list[float] | None
    error: float


@dataclass
class Demonstration:
    """What the person did for one request."""

    request: str
    space: str
    goal: list[float]
    tries: list[Try]
    submitted: list[float] | None       # the outcome of the submitted movement, as the server computed it
    seconds: float
    declined: bool = False


@dataclass
class Person:
    """The emulated person at one page (``page`` is a Playwright page showing ``sgim teach``)."""

    page: Any
    rng: np.random.Generator
    arm_length: float = 1.0
    pivot: tuple[float, float] = (0.0, 1.0)
    practice: dict[tuple[str, bool], list[tuple[list[float], tuple[float, ...]]]] = field(default_factory=dict)
    aim_point: tuple[float, float] = (0.0, 0.0)    # where the thrower is aiming now (m), to reach the goal

    # -- what the page shows ------------------------------------------------------------------------------

    def pending(self) -> str | None:
        """The id of the request the page shows, if any."""
        return self.page.evaluate("(window.sgim.request() || {}).id || null")

    def read_request(self) -> tuple[str | None, str, list[float]]:
        """The request the page shows: its id, outcome type and goal, read from the page's text (id None: none).

        Read in one evaluation: the request can go (answered elsewhere, withdrawn) between two reads."""
        shown = self.page.evaluate("""() => {
            const r = window.sgim.request(), box = document.getElementById("request");
            const goal = document.getElementById("goal");
            if (!goal) return "no goal box";
            if (!r || box.dataset.request !== r.id) return null;
            return [r.id, box.dataset.space, goal.textContent];
        }""")
        if shown is None:
            return None, "", []
        if shown != "no goal box":                               # a page that prints the goal on its own
            request, space, text = shown
            return request, space, numbers(text)[: self.dim(space)]
        request = self.pending()
        text = self.page.text_content("#request")
        space = re.search(r'"(\w+)" outcome', text).group(1)
        inside = re.search(r"near \(([^)]*)\)", text).group(1)
        return request, space, numbers(inside)

    def dim(self, space: str) -> int:
        return {"place": 1, "throw": 2}[space]

    def read_outcome(self, space: str) -> list[float] | None:
        """The preview's outcome of type ``space`` as the page prints it (None: the movement did not produce it)."""
        box = self.page.query_selector(f"#outcome [data-space='{space}']")
        if box is not None:
            return numbers(box.text_content())[: self.dim(space)]
        text = self.page.text_content("#result") or ""
        for part in text.replace("this movement:", "").split(";"):
            words = part.split()
            if words and words[0] == space:
                return numbers(" ".join(words[1:]))
        return None

    def error(self, space: str, goal: list[float], outcome: list[float] | None) -> float:
        """How far the outcome is from the goal (rad for placing, m for throwing); inf without an outcome."""
        if outcome is None:
            return math.inf
        if space == "place":
            return abs(wrap(goal[0] - outcome[0]))
        return math.hypot(goal[0] - outcome[0], goal[1] - outcome[1])

    # -- the hand -------------------------------------------------------------------------------------------

    def pixel(self, x: float, y: float) -> tuple[float, float]:
        """Where the hand puts the pointer for scene point (x, y): a whole pixel, after the tremor."""
        px, py = self.page.evaluate("([x, y]) => window.sgim.toPage(x, y)", [float(x), float(y)])
        return (round(px + self.rng.normal(0, TREMOR)), round(py + self.rng.normal(0, TREMOR)))

    def stroke(self, points: list[tuple[float, float]], seconds: float) -> None:
        """Press at the first scene point, move through the others over ``seconds``, let go."""
        pixels = [self.pixel(x, y) for x, y in points]
        gap = seconds / max(1, len(pixels) - 1)
        self.page.mouse.move(*pixels[0])
        self.page.mouse.down()
        start = time.perf_counter()
        for i, (x, y) in enumerate(pixels[1:], start=1):
            delay = start + i * gap - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            self.page.mouse.move(x, y)
        self.page.mouse.up()

    def arc(self, angles: np.ndarray) -> list[tuple[float, float]]:
        """Points at the arm's tip for the arm angles ``angles`` (the person holds the arm by its tip)."""
        px, py = self.pivot
        return [(px + self.arm_length * math.cos(a), py + self.arm_length * math.sin(a)) for a in angles]

    def previewed(self, before: Any) -> None:
        """Wait until the page shows the preview of the last stroke."""
        start = time.monotonic()
        while time.monotonic() < start + 15:
            now = self.page.evaluate("window.sgim.preview() && window.sgim.preview().theta")
            fresh = now != before or time.monotonic() > start + 2      # (the same θ twice is possible)
            if now is not None and fresh and not self.page.evaluate("window.sgim.busy ? window.sgim.busy() : false"):
                return
            time.sleep(0.01)
        status = self.page.text_content("#status") or ""
        raise TimeoutError(f"the page showed no preview (busy: {self.page.evaluate('window.sgim.busy()')}, "
                           f"request: {self.pending()}, status: {status[:120]!r})")

    # -- the controls ---------------------------------------------------------------------------------------

    def place(self, target: float) -> None:
        """Drag the arm steadily from rest (φ = 0) to ``target`` and let go at once."""
        n = max(8, int(abs(target) / 0.05))
        self.stroke(self.arc(np.linspace(0.0, target, n)), 0.3 + 0.25 * abs(target))

    def flick(self, swing: float, release: float) -> None:
        """Wind back from rest to ``release − swing`` slowly, then flick forward through ``release``."""
        back = release - swing
        wind = np.linspace(0.0, back, max(6, int(abs(back) / 0.1)))
        throw = np.linspace(back, release, max(6, int(abs(swing) / 0.15)))[1:]
        pixels = self.arc(np.concatenate([wind, throw]))
        n_wind = len(wind)
        self.page.mouse.move(*self.pixel(*pixels[0]))
        self.page.mouse.down()
        for i, point in enumerate(pixels[1:], start=1):
            time.sleep(0.6 / n_wind if i < n_wind else 0.15 / len(throw))
            self.page.mouse.move(*self.pixel(*point))
        self.page.mouse.up()

    def aim(self, side: float, elevation: float, speed: float) -> None:
        """Release handles: the arm at the angle that launches ``elevation`` above the horizontal, forward
        (``side`` 1) or backward (-1), and the arrow at ``speed`` (m/s)."""
        launch = elevation if side > 0 else math.pi - elevation
        handles = self.page.evaluate("window.sgim.aim()")
        release = launch - math.pi / 2                  # the tip moves at 90° to the arm (counter-clockwise)
        px, py = self.pivot
        tip = (px + self.arm_length * math.cos(release), py + self.arm_length * math.sin(release))
        scale = handles["scale"]                        # metres of arrow per m/s, printed on the page
        head = (tip[0] + scale * speed * math.cos(launch), tip[1] + scale * speed * math.sin(launch))
        for i, target in enumerate([tip, head]):
            self.page.evaluate("window.sgim.quiet()")
            before = self.page.evaluate("window.sgim.preview() && window.sgim.preview().theta")
            start, end = self.pixel(*handles["points"][i]), self.pixel(*target)
            self.page.mouse.move(*start)
            self.page.mouse.down()
            for f in (0.33, 0.66, 1.0):
                time.sleep(0.05)
                self.page.mouse.move(start[0] + f * (end[0] - start[0]), start[1] + f * (end[1] - start[1]))
            self.page.mouse.up()
            if i == 0:                       # where the arrow went when the arm turned: look before grabbing it
                self.previewed(before)
                handles = self.page.evaluate("window.sgim.aim()")

    # -- one request ----------------------------------------------------------------------------------------

    def throw_for(self, point: np.ndarray) -> tuple[float, float, float]:
        """The handles' throw for landing at ``point[0]`` with its apex at ``point[1]``, by the rule of thumb of
        a ball thrown from about the pivot's height: up at √(2g·rise), across in the time up and down."""
        g, z0 = 9.81, self.pivot[1]
        x, h = float(point[0]), max(float(point[1]), 0.1)
        self.aim_point = (x, h)
        up = math.sqrt(2 * g * max(h - z0, 0.05))
        flight = up / g + math.sqrt(2 * h / g)
        across = max(abs(x), 0.05) / flight
        return (1.0 if x >= 0 else -1.0, math.atan2(up, across), float(min(math.hypot(up, across), 25.0)))

    def first_settings(self, space: str, goal: list[float], aiming: bool) -> tuple[float, ...]:
        """Where practice says to start: the settings that served the nearest goal of this type."""
        if aiming:                               # which way, how steep (rad above the horizontal), how fast
            return self.throw_for(np.array(goal))
        past = self.practice.get((space, aiming), [])
        nearest = min(past, key=lambda p: float(np.linalg.norm(np.subtract(p[0], goal)))) if past else None
        if space == "place":                  # the offset that served there: a bias of the page is learned
            return (goal[0] + (wrap(nearest[1][0] - nearest[0][0]) if nearest else 0.0),)
        if nearest:
            return nearest[1]
        launch = LAUNCH if goal[0] >= 0 else math.pi - LAUNCH     # forward, or over the shoulder
        return (1.5, launch - math.pi / 2)

    def act(self, space: str, settings: tuple[float, ...], aiming: bool) -> None:
        before = self.page.evaluate("window.sgim.preview() && window.sgim.preview().theta")
        if space == "place":
            self.place(settings[0])
        elif aiming:
            self.aim(*settings)
        else:
            self.flick(*settings)
        self.previewed(before)

    def correct(self, space: str, goal: list[float], tries: list[Try], aiming: bool) -> tuple[float, ...]:
        """The next settings, from the tries so far (the outcome still missing, by secant steps)."""
        last = tries[-1]
        if space == "place":
            return (last.settings[0] + wrap(goal[0] - last.outcome[0]),)
        useful = [t for t in tries if t.outcome is not None]
        if aiming:                                         # "it fell 0.5 m short: aim 0.5 m farther"
            point = np.array(self.aim_point) + np.subtract(goal, last.outcome)
            return self.throw_for(np.clip(point, [-12.0, 0.1], [12.0, 12.0]))     # never aim off the field
        swing, release = last.settings
        if len(useful) >= 2 and abs(useful[-1].outcome[0] - useful[-2].outcome[0]) > 1e-2 \
                and abs(useful[-1].settings[0] - useful[-2].settings[0]) > 1e-3:
            slope = (useful[-1].outcome[0] - useful[-2].outcome[0]) / (useful[-1].settings[0] - useful[-2].settings[0])
            swing = swing + (goal[0] - useful[-1].outcome[0]) / slope
        else:
            swing = swing * (1.5 if last.outcome is None or abs(goal[0]) > abs(last.outcome[0]) else 0.6)
        return (float(np.clip(swing, -4 * math.pi, 4 * math.pi)), release)

    def demonstrate(self) -> Demonstration | None:
        """Answer the request the page shows: up to ``TRIES`` aimed tries, the best one submitted (None: the page
        shows no request)."""
        t0 = time.perf_counter()
        request, space, goal = self.read_request()
        if request is None:
            return None
        aiming = space == "throw" and self.page.evaluate("!!(window.sgim.aim && window.sgim.aim())")
        settings = self.first_settings(space, goal, aiming)
        tries: list[Try] = []
        tolerance = 0.005 if space == "place" else 0.05
        for _ in range(TRIES):
            self.act(space, settings, aiming)
            outcome = self.read_outcome(space)
            tries.append(Try(settings, outcome, self.error(space, goal, outcome)))
            if tries[-1].error < tolerance or self.pending() != request:
                break
            settings = self.correct(space, goal, tries, aiming)
        best = min(tries, key=lambda t: t.error)
        if best is not tries[-1] and self.pending() == request:
            self.act(space, best.settings, aiming)          # redo the best try: the page submits what it shows
        if self.pending() != request:                       # withdrawn meanwhile
            return Demonstration(request, space, goal, tries, None, time.perf_counter() - t0, declined=True)
        submitted = self.page.evaluate("window.sgim.preview().outcomes")
        self.page.click("#submit")
        until(self.page, "(id) => (window.sgim.request() || {}).id !== id", 30, request)
        self.practice.setdefault((space, aiming), []).append((goal, best.settings))
        return Demonstration(request, space, goal, tries, submitted.get(space), time.perf_counter() - t0)
