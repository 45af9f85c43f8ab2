"""PenJoysticks: the share of random movements producing each outcome type, and movements per CPU-second.

Run by hand:  nice -n 10 .venv/bin/python bench/pen_joysticks_shares.py [--movements 100000] [--seed 0]

(a) ``movements`` one-primitive movements, θ uniform in [-1, 1]⁹; (b) ``movements`` sequences of a uniform
random length 1–4 of uniform primitives, overall and per length. Executed in chunks of ``--chunk``
(``execute_batch`` and ``execute_sequences``); the first 2000 movements of (a) are also timed one ``execute`` at a
time. Times are CPU-seconds of this process (``time.process_time``:
what the code costs, on a shared machine too); a movement is one primitive executed.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sgim.envs import PenJoysticks

ONE_AT_A_TIME = 2000       # movements timed through execute, one call each


def shares(outs: list[dict[str, np.ndarray]], names: list[str]) -> dict[str, float]:
    """Per outcome type, the share of ``outs`` that produced it."""
    return {name: sum(name in out for out in outs) / max(len(outs), 1) for name in names}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--movements", type=int, default=100_000)
    parser.add_argument("--chunk", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    env = PenJoysticks()
    names = list(env.outcome_spaces)
    rng = np.random.default_rng(args.seed)

    thetas = env.policy_space.sample(rng, args.movements)
    start = time.process_time()
    singles = [out for i in range(0, len(thetas), args.chunk) for out in env.execute_batch(thetas[i: i + args.chunk])]
    single_cpu = time.process_time() - start

    lengths = rng.integers(1, env.max_length + 1, size=args.movements)
    sequences = [env.policy_space.sample(rng, int(n)) for n in lengths]
    start = time.process_time()
    outs = [out for i in range(0, len(sequences), args.chunk)
            for out in env.execute_sequences(sequences[i: i + args.chunk])]
    sequence_cpu = time.process_time() - start

    columns = {f"one primitive ({len(singles):,})": shares(singles, names),
               f"sequences 1–4 ({len(outs):,})": shares(outs, names)}
    for n in range(1, env.max_length + 1):
        members = [out for out, length in zip(outs, lengths, strict=True) if length == n]
        columns[f"L = {n} ({len(members):,})"] = shares(members, names)
    print("| type | " + " | ".join(columns) + " |")
    print("|---|" + "---|" * len(columns))
    for name in names:
        print(f"| {name} | " + " | ".join(f"{column[name]:.2%}" for column in columns.values()) + " |")
    primitives = int(lengths.sum())
    start = time.process_time()
    for theta in thetas[:ONE_AT_A_TIME]:
        env.execute(theta)
    one_cpu = time.process_time() - start
    print(f"\none-primitive batches: {len(singles):,} movements in {single_cpu:.2f} CPU-s = "
          f"{len(singles) / single_cpu:,.0f} movements per CPU-second")
    print(f"execute, one at a time: {ONE_AT_A_TIME:,} movements in {one_cpu:.2f} CPU-s = "
          f"{ONE_AT_A_TIME / one_cpu:,.0f} movements per CPU-second")
    print(f"sequences: {len(outs):,} sequences ({primitives:,} primitives) in {sequence_cpu:.2f} CPU-s = "
          f"{len(outs) / sequence_cpu:,.0f} sequences, {primitives / sequence_cpu:,.0f} movements per CPU-second")


if __name__ == "__main__":
    main()
