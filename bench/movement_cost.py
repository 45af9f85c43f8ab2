"""Cost per movement of the learner, per condition, and where it goes.

Run by hand:  .venv/bin/python bench/movement_cost.py [--movements 8000] [--seeds 3] [--profile]

For each condition of the paper it prints the wall clock of an 8000-movement run with its 9 evaluations
(the issue's "one run" figure), the learner's cost per movement, and the ratio to BallArm's own cost per
movement (single ``execute`` and vectorised ``execute_batch``). A second pass wraps the learner's parts
with timers and splits a SGIM-ACTS run into: selection (strategy level), teacher, inverse model,
optimiser (simplex), environment (checked execute), memory (store + competence), interest update
(outcome level), records and evaluation. The timers add a little overhead of their own, so the parts sum
to slightly more than the plain run. ``--profile`` also prints cProfile's top functions.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time
from collections import defaultdict
from contextlib import contextmanager

import numpy as np

import sgim
from sgim import learner as learner_module
from sgim.environment import CheckedEnvironment
from sgim.experiment.spec import condition_strategies, paper_conditions
from sgim.outcome import InterestMapping
from sgim.policy import level
from sgim.policy.memory import Memory


def run_once(env, teachers, strategies, seed, movements, eval_every=1000):
    """One run as the experiment layer does it: evaluations at 0, 1000, ..., movements."""
    learner = sgim.SGIMACTS(env, teachers, sgim.Config(strategies=strategies), seed=seed)
    start = time.perf_counter()
    sgim.evaluate(learner, env)
    learning = 0.0
    while learner.movements < movements:
        t = time.perf_counter()
        learner.run(min(eval_every, movements - learner.movements))
        learning += time.perf_counter() - t
        sgim.evaluate(learner, env)
    return time.perf_counter() - start, learning


def environment_cost(env, n=100_000):
    """Seconds per movement of BallArm alone: a single execute, and execute_batch on n movements."""
    thetas = env.policy_space.sample(np.random.default_rng(0), n)
    start = time.perf_counter()
    for theta in thetas[:20_000]:
        env.execute(theta)
    single = (time.perf_counter() - start) / 20_000
    start = time.perf_counter()
    env.execute_batch(thetas)
    return single, (time.perf_counter() - start) / n


TIMED = [
    ("selection", learner_module, "select_goal_and_strategy"),
    ("teacher", sgim.Teacher, "demonstrate"),
    ("inverse model", level.PolicyLevel, "_inverse"),
    ("optimiser", level.LocalSearch, "ask"),
    ("optimiser", level.LocalSearch, "tell"),
    ("environment", CheckedEnvironment, "execute"),
    ("environment", CheckedEnvironment, "execute_batch"),
    ("memory", Memory, "add"),
    ("memory", level.Competence, "__init__"),
    ("memory", level.Competence, "add"),
    ("interest update", InterestMapping, "update"),
    ("records", learner_module.SGIMACTS, "_record"),
    ("evaluation", sgim, "evaluate"),
]


@contextmanager
def timers():
    """Wrap the parts listed in TIMED; yield the dict of accumulated seconds (outermost calls only)."""
    spent: dict[str, float] = defaultdict(float)
    active: list[str] = []
    saved = []
    for label, owner, name in TIMED:
        original = getattr(owner, name)
        saved.append((owner, name, original))

        def timed(*args, _original=original, _label=label, **kwargs):
            if active:                        # nested inside another timed part: counted there
                return _original(*args, **kwargs)
            active.append(_label)
            start = time.perf_counter()
            try:
                return _original(*args, **kwargs)
            finally:
                spent[_label] += time.perf_counter() - start
                active.pop()

        setattr(owner, name, timed)
    try:
        yield spent
    finally:
        for owner, name, original in saved:
            setattr(owner, name, original)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--movements", type=int, default=8000)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--profile", action="store_true")
    args = parser.parse_args()
    env = sgim.envs.BallArm()
    start = time.perf_counter()
    teachers = sgim.teachers.paper_teachers(env, seed=0)
    print(f"teachers built in {time.perf_counter() - start:.2f} s")
    sgim.evaluate(sgim.SGIMACTS(env, teachers), env)        # warm the benchmark cache
    single, batch = environment_cost(env)
    print(f"BallArm alone: execute {single * 1e6:.2f} µs/movement, execute_batch (10⁵) {batch * 1e6:.2f} µs/movement "
          f"({1 / batch:,.0f} movements/s)\n")
    names = [t.name for t in teachers]
    print(f"{'condition':34s} {'run+evals s':>11s} {'learn µs/mov':>13s} {'÷ execute':>10s} {'÷ batch':>9s}")
    for condition in paper_conditions(names):
        strategies = condition_strategies(condition, names)
        walls, learns = zip(*(run_once(env, teachers, strategies, s, args.movements) for s in range(args.seeds)),
                            strict=True)
        per = np.median(learns) / args.movements
        print(f"{condition:34s} {np.median(walls):11.3f} {per * 1e6:13.1f} {per / single:10.1f} {per / batch:9.0f}")
    strategies = condition_strategies("sgim-acts", names)
    with timers() as spent:
        start = time.perf_counter()
        run_once(env, teachers, strategies, 0, args.movements)
        total = time.perf_counter() - start
    print(f"\nSGIM-ACTS, seed 0, {args.movements} movements with evaluations, timed parts ({total:.3f} s in all):")
    for label, seconds in sorted(spent.items(), key=lambda kv: -kv[1]):
        print(f"  {label:16s} {seconds * 1e3:8.1f} ms  {seconds / args.movements * 1e6:7.2f} µs/movement  "
              f"{seconds / total:6.1%}")
    rest = total - sum(spent.values())
    print(f"  {'other (loop)':16s} {rest * 1e3:8.1f} ms  {rest / args.movements * 1e6:7.2f} µs/movement  "
          f"{rest / total:6.1%}")
    if args.profile:
        profiler = cProfile.Profile()
        profiler.enable()
        run_once(env, teachers, strategies, 0, args.movements)
        profiler.disable()
        pstats.Stats(profiler).sort_stats("tottime").print_stats(15)


if __name__ == "__main__":
    main()
