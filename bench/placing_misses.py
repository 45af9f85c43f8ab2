"""Benchmark placing goals whose L⁻¹ does not place, per seed: the search behind issue 26's item 9.

Run by hand:  nice -n 10 .venv/bin/python bench/placing_misses.py 40 530 [--condition mimic:placer]
              .venv/bin/python bench/placing_misses.py --dump 501:7000:59 425:6000:63


For each seed of [first, last) it runs the condition as ``sgim reproduce`` does (the same run seeds, the
default configuration, teachers from seed 0) and prints, at 6000, 7000 and 8000 movements, the mean placing
error and the indices of the benchmark goals whose policy does not place; ``MISS`` marks a seed with any.

``--dump SEED:MOVEMENTS:GOAL ...`` writes tests/placing_misses.json instead: for each case, the 40 placing
movements nearest benchmark goal GOAL in the memory of that run at MOVEMENTS (tests/test_inverse_density.py asks
the inverse model for the goal on that memory). The file in the repository was written by the code before the
engine's policy families (commit 23710eb's ``src`` first on ``PYTHONPATH``), whose runs missed there.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import sgim
from sgim.experiment import Experiment

POINTS = (6000, 7000, 8000)
NEAREST = 40            # the placing movements kept per case: 4k, what one neighbour query of L⁻¹ reads
FIXTURE = Path(__file__).parents[1] / "tests" / "placing_misses.json"


def dump(cases: list[str], env, teachers, condition: str) -> None:
    """Write ``FIXTURE``: per case, the placing movements of the run's memory nearest the goal."""
    names, goals, space = [t.name for t in teachers], env.benchmark()["place"], env.outcome_spaces["place"]
    out = []
    for case in cases:
        seed, movements, goal = (int(part) for part in case.split(":"))
        experiment = Experiment(seeds=(seed,))
        learner = sgim.SGIMACTS(env, teachers, experiment.config(experiment.strategies(condition, names)),
                                seed=experiment.seed_sequence(condition, seed)).run(movements)
        index = learner.memory.index["place"]
        points, ids = index.points.view(), index.ids.view()
        keep = np.sort(np.argsort(space.distance(goals[goal], points), kind="stable")[:NEAREST])
        out.append({"seed": seed, "movements": movements, "goal_index": goal, "goal": goals[goal].tolist(),
                    "thetas": learner.memory.thetas.view()[ids[keep]].tolist(), "place": points[keep, 0].tolist()})
    about = (f"The {NEAREST} placing movements nearest a benchmark placing goal in the memory of a {condition} run "
             "(default configuration, teachers from seed 0) at the point where the inverse model before the "
             "engine's policy families answered that goal with a policy that does not place (issue 26, item 9); "
             "made by bench/placing_misses.py --dump.")
    FIXTURE.write_text(json.dumps({"about": about, "cases": out}, indent=1) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("first", type=int, nargs="?")
    parser.add_argument("last", type=int, nargs="?")
    parser.add_argument("--condition", default="mimic:placer")
    parser.add_argument("--dump", nargs="+", metavar="SEED:MOVEMENTS:GOAL")
    args = parser.parse_args()
    env = sgim.envs.BallArm()
    teachers = sgim.teachers.paper_teachers(env, seed=0)
    if args.dump:
        dump(args.dump, env, teachers, args.condition)
        return
    if args.first is None or args.last is None:
        parser.error("give FIRST and LAST seeds, or --dump")
    names = [t.name for t in teachers]
    goals = env.benchmark()["place"]
    space = env.outcome_spaces["place"]
    experiment = Experiment(seeds=tuple(range(args.first, args.last)))
    config = experiment.config(experiment.strategies(args.condition, names))
    for seed in experiment.seeds:
        learner = sgim.SGIMACTS(env, teachers, config, seed=experiment.seed_sequence(args.condition, seed))
        row = []
        for movements in POINTS:
            learner.run(movements - learner.movements)
            policies, _ = learner.policy.infer("place", goals)
            outs = env.execute_batch(policies)
            missed = [i for i, out in enumerate(outs) if "place" not in out]
            error = np.mean([space.distance(g, o["place"]) if "place" in o else 1.0 for g, o in zip(goals, outs,
                                                                                                   strict=True)])
            row.append((movements, round(float(error), 5), missed))
        print(seed, row, "MISS" if any(missed for *_, missed in row) else "", flush=True)


if __name__ == "__main__":
    main()
