"""How the figures of ``sgim.plot`` cope with a long run: time to draw each one, and the PNGs to look at.

Run by hand:  .venv/bin/python bench/plot_scale.py [--movements 100000] [--out /tmp/plot_scale]

One SGIM-ACTS learner runs for ``--movements`` on BallArm; each of the four figures is drawn from it and
saved (wall and CPU seconds printed). The partition's size grows with the goals attempted (a leaf splits
past g_max goals of one strategy), so a long run is the test of whether the interest map stays legible.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import sgim
import sgim.plot
from sgim.plot.files import save


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--movements", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("/tmp/plot_scale"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    env = sgim.envs.BallArm()
    learner = sgim.SGIMACTS(env, sgim.teachers.paper_teachers(env, seed=0), seed=args.seed)
    started = time.perf_counter()
    learner.run(args.movements)
    print(f"{args.movements} movements in {time.perf_counter() - started:.1f} s; {learner.mapping.n_leaves()} "
          f"live leaves; {sum(len(ix) for ix in learner.memory.index.values())} outcomes")
    run = sgim.plot.from_learner(learner)
    for name in ("interest_map", "outcomes_reached", "demonstrations", "exploration"):
        wall, cpu = time.perf_counter(), time.process_time()
        path = save(getattr(sgim.plot, name)(run), args.out / f"{name}-{args.movements}.png")
        print(f"{name:17s} {time.perf_counter() - wall:6.2f} s wall, {time.process_time() - cpu:6.2f} s CPU  {path}")


if __name__ == "__main__":
    main()
