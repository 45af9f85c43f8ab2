"""Start-up time of the command line and of ``import sgim``: wall and CPU seconds over repeated runs.

Run by hand:  .venv/bin/python bench/startup.py [--runs 10] [--src OTHER/src]

Each command runs ``--runs`` times in a fresh interpreter (interleaved, so a busy machine slows every
command alike); prints the minimum and median wall clock and the median CPU (user + system) seconds. With
``--src``, the same commands run with ``PYTHONPATH=OTHER/src`` too (for example an older checkout), to
compare before and after.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time

COMMANDS = {"import sgim": ["-c", "import sgim"], "sgim --help": ["-m", "sgim", "--help"],
            "sgim reproduce --help": ["-m", "sgim", "reproduce", "--help"]}


def timed(args: list[str], env: dict[str, str]) -> tuple[float, float]:
    """(wall, CPU) seconds of one run of ``python args``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    subprocess.run([sys.executable, *args], env=env, stdout=subprocess.DEVNULL, check=True)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--src", help="another checkout's src directory to compare with")
    args = parser.parse_args()
    variants = {"this": dict(os.environ)}
    if args.src:
        variants["--src"] = {**os.environ, "PYTHONPATH": args.src}
    samples: dict[tuple[str, str], list[tuple[float, float]]] = {}
    for _ in range(args.runs):
        for name, command in COMMANDS.items():
            for variant, env in variants.items():
                samples.setdefault((variant, name), []).append(timed(command, env))
    for (variant, name), values in samples.items():
        walls, cpus = [w for w, _ in values], [c for _, c in values]
        print(f"{variant:6s} {name:22s} wall min {min(walls):.3f} s, median {statistics.median(walls):.3f} s; "
              f"CPU median {statistics.median(cpus):.3f} s  ({len(values)} runs)")


if __name__ == "__main__":
    main()
