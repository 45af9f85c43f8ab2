"""PenJoysticks: with each inverse model, the share of benchmark goals whose L⁻¹(goal) produces nothing of the
goal's type, for SGIM-ACTS (single primitives, the three policy teachers) as configs/pen_joysticks.toml builds it.

Run by hand:  nice -n 10 .venv/bin/python bench/pen_joysticks_inverse_models.py [--movements 5000] [--seed 0]

Prints one line per inverse model ("lwlr", then "nn"): per outcome type the share of its benchmark goals whose
answer, executed, does not produce the type (100 % for a type the learner never produced), and the CPU-seconds
of this process (``time.process_time``) for learning and testing.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from sgim import SGIMACTS
from sgim.experiment.spec import environment_and_teachers, load_toml, teacher_names


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--movements", type=int, default=5000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    experiment, _ = load_toml("configs/pen_joysticks.toml")
    env, teachers = environment_and_teachers(experiment, args.seed)
    for model in ("lwlr", "nn"):
        config = dataclasses.replace(experiment.condition_config("sgim-acts", *teacher_names(teachers)),
                                     inverse_model=model)
        start = time.process_time()
        learner = SGIMACTS(env, teachers, config, seed=args.seed).run(args.movements)
        missed = {}
        for space, goals in env.benchmark().items():
            if not len(learner.memory.index[space]):
                missed[space] = 1.0
                continue
            outs = [env.execute_sequence(np.atleast_2d(learner.infer(space, goal))) for goal in goals]
            missed[space] = float(np.mean([space not in out for out in outs]))
        print(f"{model}, {args.movements} movements, seed {args.seed}: "
              + ", ".join(f"{space} {share:.0%}" for space, share in missed.items())
              + f"; {time.process_time() - start:.1f} CPU-s", flush=True)


if __name__ == "__main__":
    main()
