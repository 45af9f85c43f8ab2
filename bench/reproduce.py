"""Wall clock of the full protocol: `sgim reproduce` into a fresh directory, set-up excluded.

Run by hand:  .venv/bin/python bench/reproduce.py [--seeds 10] [--jobs 2]

Runs the paper's 9 conditions × ``--seeds`` seeds × 8000 movements through the same code path as
``make reproduce`` (``sgim.experiment.sweep`` then ``build_report``) into a temporary directory, and prints
the sweep's wall clock, the report's, the mean CPU time per run and the parallel efficiency. The goal is
≤ 2 minutes for 10 seeds on 2 cores.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import pandas as pd

from sgim.experiment import Experiment, paper_conditions, sweep
from sgim.experiment.runner import Task, run_task
from sgim.report import build_report


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--jobs", type=int, default=os.cpu_count())
    args = parser.parse_args()
    experiment = Experiment(conditions=tuple(paper_conditions()), seeds=tuple(range(args.seeds)))
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        result = sweep(experiment, out, jobs=args.jobs, show_progress=False)
        swept = time.perf_counter() - start
        start = time.perf_counter()
        build_report(out)
        reported = time.perf_counter() - start
    runs = len(result.ran)
    plain = experiment.to_dict()
    samples = [run_task(Task(plain, condition, 0))["seconds"] for condition in experiment.condition_names]
    per_run = pd.Series(samples, index=experiment.condition_names)
    print(f"{runs} runs (9 conditions × {args.seeds} seeds × 8000 movements) on {args.jobs} workers:")
    print(f"  sweep {swept:.1f} s, report {reported:.1f} s, total {swept + reported:.1f} s")
    print(f"  one run (seed 0, in this process): mean {per_run.mean():.2f} s, max {per_run.max():.2f} s "
          f"({per_run.idxmax()})")
    print(f"  parallel efficiency ≈ {runs * per_run.mean() / (swept * args.jobs):.0%} "
          f"(ideal sweep {runs * per_run.mean() / args.jobs:.1f} s)")


if __name__ == "__main__":
    main()
