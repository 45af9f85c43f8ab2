"""ArmToolsToys movements per second: one ``execute`` at a time against ``execute_batch`` of growing batches.

Run by hand:  .venv/bin/python bench/armtoolstoys_speed.py [--movements 4000] [--repeats 3]

Uniform random policies (a fixed seed); per row the best of ``repeats`` timings, both in CPU-seconds of this
process (``time.process_time``: what the code costs, on a shared machine too) and wall clock. Also prints
the share of those movements that grasp a stick, for context (the rest skip the sticks' step loop).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sgim.envs import ArmToolsToys


def best_of(repeats: int, run) -> tuple[float, float]:
    """The smallest CPU time and the smallest wall-clock time of ``repeats`` calls of ``run()``."""
    cpu, wall = [], []
    for _ in range(repeats):
        start_cpu, start_wall = time.process_time(), time.perf_counter()
        run()
        cpu.append(time.process_time() - start_cpu)
        wall.append(time.perf_counter() - start_wall)
    return min(cpu), min(wall)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--movements", type=int, default=4000)
    parser.add_argument("--repeats", type=int, default=3)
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


if __name__ == "__main__":
    main()
