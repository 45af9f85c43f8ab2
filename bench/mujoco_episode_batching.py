"""Could a goal-directed episode run its movements as one batch? What a SGIM-ACTS run on MujocoArm says.

    nice -n 10 python bench/mujoco_episode_batching.py               # SAGG-RIAC and SGIM-ACTS, 2000 movements
    nice -n 10 python bench/mujoco_episode_batching.py --movements 4000 --seed 1

A goal-directed episode (autonomous or emulation; sgim.policy.level) executes L⁻¹(goal), then for each
further movement draws u ~ U(0, 1) and goes global (a uniform θ) when u < p_global(d̄₅), d̄₅ being the mean
distance of the goal's 5 nearest stored outcomes *after* the movements so far, else asks the Nelder–Mead
search: its first k asks are the initial simplex's vertices (known in advance), later asks need the score
of the one before. This bench logs, per episode, p_global at every decision and the kind of each local ask,
and prints:

- how much p_global moves within an episode (decisions taken with the episode's first p would differ from
  the real ones with probability |p_i − p_1| each: the expected number of changed decisions per episode);
- how many movements precede the first Nelder–Mead step (those whose θ does not depend on an earlier
  movement's outcome once the decisions are fixed): the largest batch an episode offers.

The run itself is the library's, unchanged; the logging wraps two methods from outside.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import sgim
from sgim.envs.mujoco import MujocoArm
from sgim.policy import level
from sgim.teachers.mujoco_arm import mujoco_arm_teachers


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--movements", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    env = MujocoArm(threads=1)
    teachers = mujoco_arm_teachers(env, seed=0)
    for name, strategies in (("SAGG-RIAC", ["autonomous"]), ("SGIM-ACTS", None)):
        cpu = time.process_time()
        report(name, *logged_run(env, teachers, strategies, args.movements, args.seed))
        print(f"CPU: {time.process_time() - cpu:.1f} s\n")


def logged_run(env, teachers, strategies, movements, seed):
    """A run with every goal-directed episode's decisions logged: (episodes, learner)."""
    episodes: list[dict[str, list]] = []
    goal_directed, p_global, ask = level.PolicyLevel.goal_directed, level.PolicyLevel._p_global, level.LocalSearch.ask

    def logged_goal_directed(self, space, goal, n):
        episodes.append({"p": [], "asks": []})
        return goal_directed(self, space, goal, n)

    def logged_p_global(self, mean_distance):
        p = p_global(self, mean_distance)
        episodes[-1]["p"].append(p)
        return p

    def logged_ask(self, rng):
        episodes[-1]["asks"].append((len(episodes[-1]["p"]), self.simplex is None))   # (decision, is a vertex)
        return ask(self, rng)

    level.PolicyLevel.goal_directed, level.PolicyLevel._p_global = logged_goal_directed, logged_p_global
    level.LocalSearch.ask = logged_ask
    try:
        learner = sgim.SGIMACTS(env, teachers if strategies is None else [], sgim.Config(strategies=strategies),
                                seed=seed).run(movements)
    finally:
        level.PolicyLevel.goal_directed, level.PolicyLevel._p_global, level.LocalSearch.ask = (
            goal_directed, p_global, ask)
    return episodes, learner


def report(name, episodes, learner) -> None:
    """What the logged decisions say about batching."""
    changed, prefix, drift = [], [], []
    for episode in episodes:
        p = np.array(episode["p"])
        changed.append(np.abs(p - p[0]).sum())
        drift.append(np.abs(p - p[0]).max())
        first_step = next((decision for decision, vertex in episode["asks"] if not vertex), None)
        prefix.append(1 + (first_step - 1 if first_step is not None else len(p)))     # L⁻¹ and what precedes
    print(f"{name} on MujocoArm, {learner.movements} movements: {len(episodes)} goal-directed episodes of "
          f"{len(learner.history)}")
    if not episodes:
        return
    print(f"p_global within an episode: largest |p_i - p_1| mean {np.mean(drift):.4f} (max {np.max(drift):.4f}); "
          f"expected decisions changed if all were taken with p_1: {np.mean(changed):.4f} per episode (of 9)")
    print(f"movements before the first Nelder-Mead step: mean {np.mean(prefix):.1f} of 10 "
          f"(quartiles {np.percentile(prefix, [25, 50, 75]).tolist()})")


if __name__ == "__main__":
    main()
