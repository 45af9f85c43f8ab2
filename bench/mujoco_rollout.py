"""MujocoArm speed: movements/s through execute_batch against raw mujoco.rollout on the same θ, and the
learner's overhead over the physics in a SGIM-ACTS run.

    python bench/mujoco_rollout.py                    # 200 random movements, 1 and 2 threads, 300-movement run
    python bench/mujoco_rollout.py --movements 400 --run 600

Raw: ``mujoco.rollout`` on the very controls and initial states MujocoArm builds, with one MjData per thread,
nothing else (no control building, no outcome functions). execute_batch: the whole path a learner uses.
Overhead: a SGIM-ACTS run (all strategies, the three teachers) timed around ``MujocoArm.simulate`` (controls +
rollout: the physics) and around ``learner.run``; the rest of run is the learner's cost. Wall and CPU seconds
of this process are printed; numbers from a busy machine are lower bounds of what it can do.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import sgim
from sgim.envs.mujoco import MujocoArm
from sgim.teachers.mujoco_arm import mujoco_arm_teachers


def timed(function, *args):
    """(result, wall seconds, CPU seconds of this process)."""
    wall, cpu = time.perf_counter(), time.process_time()
    result = function(*args)
    return result, time.perf_counter() - wall, time.process_time() - cpu


def raw_rollout(env: MujocoArm, thetas: np.ndarray, threads: int) -> tuple[float, float]:
    """Wall and CPU seconds of mujoco.rollout alone on θ's controls (built beforehand, outside the timing)."""
    import mujoco
    from mujoco import rollout

    controls = env._controls(thetas)
    initial = np.repeat(env._initial[None], len(thetas), axis=0)
    datas = [mujoco.MjData(env.model) for _ in range(threads)]
    with rollout.Rollout(nthread=threads if threads > 1 else 0) as runner:
        _, wall, cpu = timed(lambda: runner.rollout(
            env.model, datas if threads > 1 else datas[0], initial, controls, control_spec=env._control_spec,
            initial_warmstart=np.zeros((len(thetas), env.model.nv))))
        return wall, cpu


def throughput(movements: int) -> None:
    thetas = MujocoArm(threads=1).policy_space.sample(np.random.default_rng(0), movements)
    print("| threads | raw mujoco.rollout: movements/s (CPU ms per movement) | MujocoArm.execute_batch: movements/s "
          "(CPU ms per movement) | execute_batch / raw, wall |")
    print("|---|---|---|---|")
    for threads in (1, 2):
        env = MujocoArm(threads=threads)
        env.execute_batch(thetas[:4])                                  # the pool starts outside the timing
        raw_wall, raw_cpu = raw_rollout(env, thetas, threads)
        _, wall, cpu = timed(env.execute_batch, thetas)
        print(f"| {threads} | {movements / raw_wall:.1f} ({1000 * raw_cpu / movements:.1f}) | {movements / wall:.1f} "
              f"({1000 * cpu / movements:.1f}) | {raw_wall / wall:.2f} |")


def overhead(movements: int) -> None:
    env = MujocoArm(threads=1)
    teachers = mujoco_arm_teachers(env, seed=0, thrower_movements=100)
    physics = {"wall": 0.0, "cpu": 0.0, "calls": 0}
    simulate = env.simulate

    def timed_simulate(thetas):
        trajectories, wall, cpu = timed(simulate, thetas)
        physics["wall"] += wall
        physics["cpu"] += cpu
        physics["calls"] += 1
        return trajectories

    env.simulate = timed_simulate
    learner = sgim.SGIMACTS(env, teachers, sgim.Config(), seed=0)
    _, wall, cpu = timed(learner.run, movements)
    learner_wall, learner_cpu = wall - physics["wall"], cpu - physics["cpu"]
    print(f"SGIM-ACTS, {movements} movements on one thread: run {wall:.2f} s wall / {cpu:.2f} s CPU; "
          f"physics (simulate, {physics['calls']} calls) {physics['wall']:.2f} s wall / {physics['cpu']:.2f} s CPU; "
          f"learner overhead {learner_wall:.3f} s wall = {100 * learner_wall / physics['wall']:.1f} % of physics "
          f"({100 * learner_cpu / physics['cpu']:.1f} % in CPU time)")
    env.simulate = simulate
    evaluation = MujocoArm(threads=len(os.sched_getaffinity(0)))
    goals = sum(len(v) for v in evaluation.benchmark().values())
    _, wall, cpu = timed(sgim.evaluate, learner, evaluation)
    print(f"evaluation on {goals} benchmark goals with {evaluation.threads} threads: {wall:.2f} s wall / "
          f"{cpu:.2f} s CPU ({goals / wall:.1f} movements/s)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--movements", type=int, default=200, help="random movements for the throughput rows")
    parser.add_argument("--run", type=int, default=300, help="movements of the SGIM-ACTS run")
    args = parser.parse_args()
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}")
    throughput(args.movements)
    overhead(args.run)


if __name__ == "__main__":
    main()
