"""CPU cost of a run at two LWLR policy widths, measured interleaved in one process.

Run by hand:  .venv/bin/python bench/policy_width_cost.py [--widths 0.1,0.15] [--seeds 3] [--repeats 2]

For each condition and width: the CPU time (``time.process_time``) of ``--seeds`` runs of 8000 movements with
the protocol's 9 evaluations (0, 1000, …, 8000), per run; the widths alternate within each repeat, and the
minimum over repeats is printed. This machine's speed drifts (docs/performance.md), so only numbers measured
side by side like this are compared.
"""

from __future__ import annotations

import argparse
import time

import sgim
from sgim.experiment import Experiment
from sgim.experiment.spec import environment_and_teachers

CONDITIONS = ("sagg-riac", "emulate:placer", "sgim-acts", "mimic:placer")


def cpu_per_run(experiment, env, teachers, condition: str, width: float, seeds: int) -> float:
    """CPU seconds per run of ``condition`` at ``width``, evaluations included."""
    config = experiment.config(experiment.strategies(condition, [t.name for t in teachers]))
    config = config.replace(lwlr_policy_width=width)
    start = time.process_time()
    for seed in range(seeds):
        learner = sgim.SGIMACTS(env, teachers, config, seed=experiment.seed_sequence(condition, seed))
        sgim.evaluate(learner, env)
        for _ in range(experiment.movements // experiment.eval_every):
            learner.run(experiment.eval_every)
            sgim.evaluate(learner, env)
    return (time.process_time() - start) / seeds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--widths", default="0.1,0.15")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    widths = [float(w) for w in args.widths.split(",")]
    experiment = Experiment()
    env, teachers = environment_and_teachers(experiment)
    best: dict[tuple[str, float], float] = {}
    for _ in range(args.repeats):
        for condition in CONDITIONS:
            for width in widths:
                cost = cpu_per_run(experiment, env, teachers, condition, width, args.seeds)
                best[condition, width] = min(best.get((condition, width), cost), cost)
    print("| condition | " + " | ".join(f"width {w}, CPU-s per run" for w in widths) + " |")
    print("|---|" + "---|" * len(widths))
    for condition in CONDITIONS:
        print(f"| {condition} | " + " | ".join(f"{best[condition, w]:.2f}" for w in widths) + " |")


if __name__ == "__main__":
    main()
