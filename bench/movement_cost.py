"""Cost per movement of the learner on BallArm, per condition, as a ratio to BallArm's own ``execute``, and where
it goes.

Run by hand:  .venv/bin/python bench/movement_cost.py [--movements 8000] [--seeds 3] [--profile]

Everything is CPU time of this one process (``time.process_time``), so the ratios hold on a shared machine
whose speed drifts: BallArm's single ``execute`` is timed between every two evaluations of every run, and
each run's cost is divided by the mean of those timings (interleaved, so a slower minute slows both). For each
condition of the paper it prints the CPU-seconds of an 8000-movement run with its 9 evaluations (the
protocol's "one run"), that per movement, and its ratio to one ``execute`` (and to one movement of a 10⁵
``execute_batch``). A second pass wraps the learner's parts with timers and splits a SGIM-ACTS run into:
selection (strategy level), teacher, inverse model (neighbours and LWLR), optimiser (simplex), environment
(checked execute), memory (store, k-NN queries, competence), interest update (outcome level) and evaluation.
The timers add a little overhead of their own, so the parts sum to slightly more than the plain run.
``--profile`` also prints cProfile's top functions (CPU time).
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
from sgim import strategy as strategy_module
from sgim.environment import CheckedEnvironment
from sgim.experiment import Experiment
from sgim.experiment.spec import paper_conditions
from sgim.outcome import InterestMapping
from sgim.policy import inverse, level
from sgim.policy.memory import Memory


def run_once(env, teachers, experiment, condition, seed, movements, eval_every=1000) -> tuple[float, float]:
    """CPU-seconds of one run as the experiment layer does it (evaluations at 0, 1000, ..., movements), and the
    mean CPU-seconds of one ``execute`` timed between every two of its evaluations."""
    names = [t.name for t in teachers]
    spent, executes = 0.0, []
    start = time.process_time()
    learner = sgim.SGIMACTS(env, teachers, experiment.config(experiment.strategies(condition, names)),
                            seed=experiment.seed_sequence(condition, seed))
    sgim.evaluate(learner, env)
    while learner.movements < movements:
        learner.run(min(eval_every, movements - learner.movements))
        sgim.evaluate(learner, env)
        spent += time.process_time() - start
        executes.append(execute_cost(env, 2000))
        start = time.process_time()
    return spent + time.process_time() - start, float(np.mean(executes))


def execute_cost(env, n: int = 20_000) -> float:
    """CPU-seconds of one BallArm ``execute``, over n random movements."""
    thetas = env.policy_space.sample(np.random.default_rng(0), n)
    start = time.process_time()
    for theta in thetas:
        env.execute(theta)
    return (time.process_time() - start) / n


def batch_cost(env, n: int = 100_000) -> float:
    """CPU-seconds per movement of one ``execute_batch`` of n movements."""
    thetas = env.policy_space.sample(np.random.default_rng(0), n)
    start = time.process_time()
    env.execute_batch(thetas)
    return (time.process_time() - start) / n


TIMED = [
    ("selection", strategy_module, "select_goal_and_strategy"),
    ("teacher", sgim.Teacher, "demonstrate"),
    ("inverse model", inverse, "neighbours"),
    ("inverse model", inverse, "from_neighbours"),
    ("optimiser", level.LocalSearch, "ask"),
    ("optimiser", level.LocalSearch, "tell"),
    ("environment", CheckedEnvironment, "execute"),
    ("environment", CheckedEnvironment, "execute_batch"),
    ("memory", Memory, "add"),
    ("memory", Memory, "nearest"),
    ("memory", Memory, "nearest_distance"),
    ("memory", level.Competence, "__init__"),
    ("memory", level.Competence, "add"),
    ("interest update", InterestMapping, "update"),
    ("evaluation", sgim, "evaluate"),
]
# names the policy level imported from sgim.policy.inverse: rebound to the timed versions
REBOUND = [(level, "neighbours"), (level, "from_neighbours"), (level, "infer")]


@contextmanager
def timers():
    """Wrap the parts listed in TIMED; yield the dict of accumulated CPU-seconds (outermost calls only)."""
    spent: dict[str, float] = defaultdict(float)
    active: list[str] = []
    saved = []
    for label, owner, name in TIMED:
        original = getattr(owner, name, None)
        if original is None:                  # a part an earlier version of sgim does not have (``--src``)
            continue
        saved.append((owner, name, original))

        def timed(*args, _original=original, _label=label, **kwargs):
            if active:                        # nested inside another timed part: counted there
                return _original(*args, **kwargs)
            active.append(_label)
            start = time.process_time()
            try:
                return _original(*args, **kwargs)
            finally:
                spent[_label] += time.process_time() - start
                active.pop()

        setattr(owner, name, timed)
    for module, name in REBOUND:
        saved.append((module, name, getattr(module, name)))
        setattr(module, name, getattr(inverse, name))
    try:
        yield spent
    finally:
        for owner, name, original in reversed(saved):
            setattr(owner, name, original)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--movements", type=int, default=8000)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--conditions", default=None, help="comma-separated (default: the nine of the paper)")
    parser.add_argument("--profile", action="store_true")
    args = parser.parse_args()
    env = sgim.envs.BallArm()
    teachers = sgim.teachers.paper_teachers(env, seed=0)
    experiment = Experiment()
    sgim.evaluate(sgim.SGIMACTS(env, teachers), env)        # warm the benchmark cache
    batch = batch_cost(env)
    print(f"BallArm alone: execute {execute_cost(env) * 1e6:.2f} µs, execute_batch (10⁵) {batch * 1e6:.2f} µs per "
          f"movement (CPU)\n")
    print("÷ execute: each run's CPU per movement over the mean of the execute timings interleaved with it; "
          "median over seeds\n")
    print("| condition | CPU-s per run (9 evaluations) | µs per movement | ÷ execute | ÷ execute_batch |")
    print("|---|---|---|---|---|")
    names = [t.name for t in teachers]
    conditions = args.conditions.split(",") if args.conditions else paper_conditions(names)
    for condition in conditions:
        runs, singles = zip(*(run_once(env, teachers, experiment, condition, s, args.movements)
                              for s in range(args.seeds)), strict=True)
        per = np.median(runs) / args.movements
        ratio = np.median(np.array(runs) / np.array(singles)) / args.movements
        print(f"| {condition} | {np.median(runs):.3f} | {per * 1e6:.1f} | {ratio:.1f} | {per / batch:.0f} |",
              flush=True)
    with timers() as spent:
        total, _ = run_once(env, teachers, experiment, "sgim-acts", 0, args.movements)
    print(f"\nSGIM-ACTS, seed 0, {args.movements} movements with evaluations, timed parts ({total:.3f} CPU-s in "
          f"all):\n")
    print("| part | CPU ms | µs per movement | share |\n|---|---|---|---|")
    for label, seconds in sorted(spent.items(), key=lambda kv: -kv[1]):
        print(f"| {label} | {seconds * 1e3:.1f} | {seconds / args.movements * 1e6:.2f} | {seconds / total:.1%} |")
    rest = total - sum(spent.values())
    print(f"| other (the loops) | {rest * 1e3:.1f} | {rest / args.movements * 1e6:.2f} | {rest / total:.1%} |")
    if args.profile:
        profiler = cProfile.Profile(time.process_time)
        profiler.enable()
        run_once(env, teachers, experiment, "sgim-acts", 0, args.movements)
        profiler.disable()
        pstats.Stats(profiler).sort_stats("tottime").print_stats(20)


if __name__ == "__main__":
    main()
