"""Cost per movement and memory as a run grows to 10⁶ movements.

Run by hand:  .venv/bin/python bench/scaling.py [--max 1000000] [--condition sgim-acts]

One learner runs on; for each decade [10^k, 10^(k+1)) it prints the mean cost per movement, the
resident memory (RSS) at the decade's end, and the ratio of each decade's cost to that of [10³, 10⁴).
The goal: the cost of [10⁵, 10⁶) within 2× of [10³, 10⁴) (nothing per movement grows with memory size),
and a 10⁶-movement run in < 1 GiB. A final evaluation on the benchmark is timed too.
"""

from __future__ import annotations

import argparse
import itertools
import resource
import time

import sgim
from sgim.experiment.spec import condition_strategies


def rss_mib() -> float:
    """Current resident set size in MiB (Linux /proc)."""
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max", type=int, default=1_000_000)
    parser.add_argument("--condition", default="sgim-acts")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    env = sgim.envs.BallArm()
    teachers = sgim.teachers.paper_teachers(env, seed=0)
    strategies = condition_strategies(args.condition, [t.name for t in teachers])
    learner = sgim.SGIMACTS(env, teachers, sgim.Config(strategies=strategies), seed=args.seed)
    print(f"{args.condition}, seed {args.seed}; RSS before learning {rss_mib():.0f} MiB")
    print(f"{'movements':>21s} {'µs/movement':>12s} {'× [1e3,1e4)':>12s} {'RSS MiB':>8s} {'leaves':>7s} "
          f"{'episodes':>9s}")
    edges = [10**k for k in range(3, 8) if 10**k <= args.max]
    learner.run(edges[0])
    base = None
    for lo, hi in itertools.pairwise(edges):
        start = time.perf_counter()
        learner.run(hi - lo)
        per = (time.perf_counter() - start) / (hi - lo)
        base = base or per
        print(f"{lo:>10,}–{hi:<10,} {per * 1e6:12.1f} {per / base:12.2f} {rss_mib():8.0f} "
              f"{learner.mapping.n_leaves():7d} {learner.episodes:9,}")
    start = time.perf_counter()
    errors = sgim.evaluate(learner, env)
    print(f"evaluation at {learner.movements:,} movements: {time.perf_counter() - start:.3f} s, errors "
          f"{ {k: round(v, 4) for k, v in errors.items()} }")
    start = time.perf_counter()
    history = learner.history
    print(f"history DataFrame ({len(history):,} rows): {time.perf_counter() - start:.2f} s; "
          f"peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB")


if __name__ == "__main__":
    main()
