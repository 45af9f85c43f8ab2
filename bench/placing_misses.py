"""Benchmark placing goals whose L⁻¹ does not place, per seed: the search behind issue 26's item 9.

Run by hand:  nice -n 10 .venv/bin/python bench/placing_misses.py 40 530 [--condition mimic:placer]

For each seed of [first, last) it runs the condition as ``sgim reproduce`` does (the same run seeds, the
default configuration, teachers from seed 0) and prints, at 6000, 7000 and 8000 movements, the mean placing
error and the indices of the benchmark goals whose policy does not place; ``MISS`` marks a seed with any.
"""

from __future__ import annotations

import argparse

import numpy as np

import sgim
from sgim.experiment import Experiment

POINTS = (6000, 7000, 8000)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("first", type=int)
    parser.add_argument("last", type=int)
    parser.add_argument("--condition", default="mimic:placer")
    args = parser.parse_args()
    env = sgim.envs.BallArm()
    teachers = sgim.teachers.paper_teachers(env, seed=0)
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
            row.append((movements, round(float(error), 4), missed))
        print(seed, row, "MISS" if any(missed for *_, missed in row) else "", flush=True)


if __name__ == "__main__":
    main()
