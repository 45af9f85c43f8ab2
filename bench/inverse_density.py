"""Does L⁻¹ get worse with data? Benchmark errors at 3000 and 8000 movements, inverse models side by side.

Run by hand:  .venv/bin/python bench/inverse_density.py [--seeds 6] [--train fixed|adaptive]
              [--conditions sgim-acts,mimic:placer]

Each run learns with ``--train`` as its ``lwlr_density`` (the inverse model also steers goal-directed
exploration), and at 3000 and 8000 movements the same memory is evaluated with every inverse model:
``fixed`` (the earlier LWLR), ``adaptive`` (the default) and ``nn``. Per condition and model it prints the
mean placing and throwing errors, how many seeds' placing error rose, and how many benchmark goals were
missed outright (the inferred policy did not produce the goal's type).
"""

from __future__ import annotations

import argparse

import numpy as np

from sgim.environment import CheckedEnvironment
from sgim.experiment import Experiment
from sgim.experiment.spec import environment_and_teachers
from sgim.learner import SGIMACTS
from sgim.policy.inverse import infer

MODELS = {"fixed": {"lwlr_density": "fixed"}, "adaptive": {"lwlr_density": "adaptive"}, "nn": {"inverse_model": "nn"}}
POINTS = (3000, 8000)


def errors(learner: SGIMACTS, env: CheckedEnvironment, benchmark: dict, config) -> dict[str, tuple[float, int]]:
    """Per outcome type: mean benchmark error with ``config``'s inverse model, and goals whose type was missed."""
    out = {}
    for space, goals in benchmark.items():
        goals = np.asarray(goals, dtype=float).reshape(len(goals), -1)
        policies, known = infer(learner.memory, space, goals, config, learner.env.policy_space)
        error = np.ones(len(goals))
        reached = env.execute_batch(policies[known])
        distance = env.outcome_spaces[space].distance
        error[known] = [distance(g, o[space]) if space in o else 1.0 for g, o in zip(goals[known], reached,
                                                                                      strict=True)]
        out[space] = (float(error.mean()), sum(space not in o for o in reached))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=6)
    parser.add_argument("--train", choices=("fixed", "adaptive"), default="adaptive")
    parser.add_argument("--conditions", default="sgim-acts,mimic:placer")
    args = parser.parse_args()
    experiment = Experiment(seeds=tuple(range(args.seeds)), learner={"lwlr_density": args.train})
    env, teachers = environment_and_teachers(experiment)
    checked, benchmark = CheckedEnvironment(env), env.benchmark()
    names = [t.name for t in teachers]
    print(f"learning with lwlr_density = {args.train}; seeds 0–{args.seeds - 1}")
    for condition in args.conditions.split(","):
        config = experiment.config(experiment.strategies(condition, names))
        rows = {model: {m: [] for m in POINTS} for model in MODELS}
        for seed in experiment.seeds:
            learner = SGIMACTS(env, teachers, config, seed=experiment.seed_sequence(condition, seed))
            for movements in POINTS:
                learner.run(movements - learner.movements)
                for model, change in MODELS.items():
                    rows[model][movements].append(errors(learner, checked, benchmark, config.replace(**change)))
        for model in MODELS:
            place = {m: np.array([r["place"][0] for r in rows[model][m]]) for m in POINTS}
            missed = {m: sum(r["place"][1] + r["throw"][1] for r in rows[model][m]) for m in POINTS}
            throw = {m: np.mean([r["throw"][0] for r in rows[model][m]]) for m in POINTS}
            print(f"{condition:15s} {model:8s} place {place[3000].mean():.4f} → {place[8000].mean():.4f} "
                  f"(rises on {int((place[8000] > place[3000]).sum())}/{args.seeds} seeds), throw "
                  f"{throw[3000]:.4f} → {throw[8000]:.4f}, goals missed {missed[3000]} → {missed[8000]}", flush=True)


if __name__ == "__main__":
    main()
