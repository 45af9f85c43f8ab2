"""Which MujocoArm shelf goals miss placing: a run of configs/mujoco_arm-4000.toml's condition and seed, and at
every 500 movements the placing error per benchmark goal (1 where L⁻¹'s movement does not place at all) and how
many of the 13 goals miss the type.

Run by hand:  .venv/bin/python bench/mujoco_placing_misses.py CONDITION SEED     (about 60-70 CPU-s)

The run is the sweep's own (the same seed sequence): its mean equals the records' placing error at each point.
"""

import sys
import time

import numpy as np

import sgim
from sgim.experiment.spec import environment_and_teachers, load_toml


def main(condition: str, seed: int) -> None:
    experiment, _ = load_toml("configs/mujoco_arm-4000.toml")
    env, teachers = environment_and_teachers(experiment)
    config = experiment.condition_config(condition, [t.name for t in teachers])
    learner = sgim.SGIMACTS(env, teachers, config, seed=experiment.seed_sequence(condition, seed))
    goals = env.benchmark()["place"]
    space = env.outcome_spaces["place"]
    cpu = time.process_time()
    for movements in range(500, experiment.movements + 1, 500):
        learner.run(movements - learner.movements)
        policies, _ = learner.policy.infer("place", goals)
        outcomes = env.execute_batch(policies)
        errors = [space.distance(g, o["place"]) if "place" in o else 1.0 for g, o in zip(goals, outcomes, strict=True)]
        missed = sum("place" not in o for o in outcomes)
        evaluated = sgim.evaluate(learner, env)["place"]
        print(f"{movements}: placing error {np.mean(errors):.4f} (sgim.evaluate: {evaluated:.4f}), "
              f"{missed} of {len(goals)} goals missed the type; per goal {np.round(errors, 3).tolist()}; "
              f"placing outcomes stored {learner.memory.count('place')}", flush=True)
    print(f"CPU: {time.process_time() - cpu:.1f} s")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]))
