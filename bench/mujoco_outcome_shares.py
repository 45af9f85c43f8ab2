"""How often random movements produce each MujocoArm outcome: the share that random babbling gets by chance.

    nice -n 10 python bench/mujoco_outcome_shares.py                 # 2000 uniform movements, seed 1
    nice -n 10 python bench/mujoco_outcome_shares.py --movements 4000 --seed 2

Prints, for movements θ drawn uniformly from the policy box: the share producing each outcome type, the
share producing both a throw and a placing, placings on the shelf (x < 0), and among throws those that are
drops — let go slower than 1 m/s, or landing within 1 m of where the ball was let go. Then, for the
placing benchmark, how many of its goals random babbling came within 1 cm and 2.5 cm of. CPU seconds of
this process are printed (rollouts on two threads; the machine may be shared).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sgim.envs.mujoco import MujocoArm


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--movements", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    cpu = time.process_time()
    arm = MujocoArm(threads=2)
    thetas = arm.policy_space.sample(np.random.default_rng(args.seed), args.movements)
    outs, released = [], []                           # released: (x, speed) of the ball when the hand let it go
    for start in range(0, len(thetas), 256):
        for t in arm.simulate(thetas[start:start + 256]):
            step = t.step_at(t.releases["grip"])
            released.append((t.joint("ball")[step, 0], np.linalg.norm(t.joint_velocity("ball")[step, :3])))
            outs.append(arm.outcomes_of(t))
    released = np.array(released)
    n = len(outs)
    print(f"{n} uniform movements (seed {args.seed}), MujocoArm({arm.params()})\n")
    print("| outcome | movements | share |")
    print("|---|---|---|")
    for key in arm.outcome_spaces:
        count = sum(key in out for out in outs)
        print(f"| {key} | {count} | {100 * count / n:.2f} % |")
    both = sum("throw" in out and "place" in out for out in outs)
    shelf = sum("place" in out and out["place"][0] < 0 for out in outs)
    print(f"| throw and place | {both} | {100 * both / n:.2f} % |")
    print(f"| place on the shelf | {shelf} | {100 * shelf / n:.2f} % |")
    thrown = [i for i, out in enumerate(outs) if "throw" in out]
    if thrown:
        slow = np.mean(released[thrown, 1] < 1.0)
        near = np.mean([abs(outs[i]["throw"][0] - released[i, 0]) < 1.0 for i in thrown])
        print(f"\nthrows let go slower than 1 m/s: {100 * slow:.1f} %; landing within 1 m of the release: "
              f"{100 * near:.1f} %")
    placed = np.array([out["place"][0] for out in outs if "place" in out])
    goals = arm.benchmark()["place"][:, 0]
    for within in (0.01, 0.025):
        covered = (np.abs(goals[:, None] - placed[None, :]).min(axis=1) <= within).sum() if len(placed) else 0
        print(f"placing goals within {100 * within:.1f} cm of a random placing: {covered} of {len(goals)}")
    print(f"\nCPU: {time.process_time() - cpu:.1f} s (the benchmark included)")


if __name__ == "__main__":
    main()
