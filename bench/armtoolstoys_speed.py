"""ArmToolsToys movements per second: the world alone, then whole learning runs per condition.

Run by hand:  .venv/bin/python bench/armtoolstoys_speed.py [--movements 4000] [--repeats 3] [--runs 20000]

The world: uniform random policies (a fixed seed); per row the best of ``repeats`` timings, both in
CPU-seconds of this process (``time.process_time``: what the code costs, on a shared machine too) and wall
clock; also the share of those movements that grasp a stick (the others skip the sticks' simulation).

With ``--runs N``: one run of N movements (seed 0) per condition, evaluated every 5000 movements as the
protocol does (benchmark error and exploration), with its movements per CPU-second and its cost per
movement as a ratio to one ``execute`` timed in this process between its evaluations. The conditions are the
published baselines (``policy_level = "imgep"``) when this sgim has them, and sgim's own policy level with the
baselines' goal choice (issue 15's conditions), which earlier versions also run (for a before/after).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import sgim
from sgim.envs import ArmToolsToys

EVAL_EVERY = 5000
#: issue 15's conditions: sgim's policy level (its [learner] table) with the baselines' goal choice
SGIM_LEVEL = {"inverse_model": "nn", "simplex_step": 0.05, "local_tolerance": 1.0, "local_scale": 0.01}
CONDITIONS = {
    "random motor babbling (imgep)": {"strategies": ["random"], "policy_level": "imgep"},
    "flat random goal babbling (imgep)": {"strategies": ["autonomous"], "policy_level": "imgep",
                                          "space_choice": "flat"},
    "random model babbling (imgep)": {"strategies": ["autonomous"], "policy_level": "imgep", "space_choice": "random"},
    "active model babbling (imgep)": {"strategies": ["autonomous"], "policy_level": "imgep",
                                      "space_choice": "proportional"},
    "random (sgim level)": {"strategies": ["random"], **SGIM_LEVEL},
    "flat random goals (sgim level)": {"strategies": ["autonomous"], "space_choice": "flat", **SGIM_LEVEL},
    "random modules (sgim level)": {"strategies": ["autonomous"], "space_choice": "random", **SGIM_LEVEL},
    "progress, ε-greedy (sgim level)": {"strategies": ["autonomous"], "space_choice": "progress", **SGIM_LEVEL},
}


def best_of(repeats: int, run) -> tuple[float, float]:
    """The smallest CPU time and the smallest wall-clock time of ``repeats`` calls of ``run()``."""
    cpu, wall = [], []
    for _ in range(repeats):
        start_cpu, start_wall = time.process_time(), time.perf_counter()
        run()
        cpu.append(time.process_time() - start_cpu)
        wall.append(time.perf_counter() - start_wall)
    return min(cpu), min(wall)


def execute_cost(env: ArmToolsToys, n: int = 300) -> float:
    """CPU-seconds of one single ``execute`` (uniform policies)."""
    thetas = env.policy_space.sample(np.random.default_rng(1), n)
    start = time.process_time()
    for theta in thetas:
        env.execute(theta)
    return (time.process_time() - start) / n


def learning_runs(env: ArmToolsToys, movements: int, only: str = "") -> None:
    """One run per condition this sgim can build (whose name contains ``only``): movements per CPU-second and
    the ratio to one execute."""
    print(f"\n| condition ({movements:,} movements, evaluated every {EVAL_EVERY}) | CPU-s | movements per CPU-s | "
          f"÷ execute |\n|---|---|---|---|")
    for name, values in CONDITIONS.items():
        if only not in name:
            continue
        try:
            config = sgim.Config(**values)
        except (sgim.ConfigError, TypeError):
            continue                                   # an sgim without this policy level
        learner = sgim.SGIMACTS(env, [], config, seed=0)
        spent, executes = 0.0, []
        while learner.movements < movements:
            start = time.process_time()
            learner.run(min(EVAL_EVERY, movements - learner.movements))
            sgim.evaluate(learner, env)
            sgim.exploration.explored(learner, env)
            spent += time.process_time() - start
            executes.append(execute_cost(env))
        ratio = spent / movements / np.mean(executes)
        print(f"| {name} | {spent:.1f} | {movements / spent:,.0f} | {ratio:.2f} |", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--movements", type=int, default=4000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--runs", type=int, default=0, help="movements of each learning run (0: none)")
    parser.add_argument("--only", default="", help="only the conditions whose name contains this, e.g. imgep")
    args = parser.parse_args()
    env = ArmToolsToys()
    thetas = env.policy_space.sample(np.random.default_rng(0), args.movements)
    cpu, wall = best_of(args.repeats, lambda: [env.execute(theta) for theta in thetas[:1000]])
    print("| how | movements per CPU-second | movements per wall second |\n|---|---|---|")
    print(f"| execute, one at a time | {1000 / cpu:,.0f} | {1000 / wall:,.0f} |")
    for size in (10, 100, 1000, args.movements):
        cpu, wall = best_of(args.repeats, lambda size=size: [env.execute_batch(thetas[i: i + size])
                                                             for i in range(0, len(thetas), size)])
        print(f"| execute_batch, batches of {size} | {len(thetas) / cpu:,.0f} | {len(thetas) / wall:,.0f} |")
    rest = env.execute(np.zeros(20))
    grasps = sum(not np.array_equal(o["stick1"], rest["stick1"]) or not np.array_equal(o["stick2"], rest["stick2"])
                 for o in env.execute_batch(thetas))
    print(f"\n{grasps} of {len(thetas)} uniform movements move a stick")
    if args.runs:
        learning_runs(env, args.runs, args.only)


if __name__ == "__main__":
    main()
