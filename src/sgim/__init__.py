"""sgim: socially guided intrinsically motivated learning (SGIM-ACTS, Nguyen & Oudeyer 2012).

    import sgim
    env = sgim.envs.BallArm()
    teachers = sgim.teachers.paper_teachers(env, seed=0)
    learner = sgim.SGIMACTS(env, teachers, config=sgim.Config(), seed=0)
    learner.run(8000)
    print(sgim.evaluate(learner, env))
"""

from . import envs, teachers
from .config import Config, ConfigError
from .environment import ContractError, Environment, ExecutionError, NonFiniteOutcomeWarning, UnsafePolicyError
from .evaluation import evaluate
from .learner import SGIMACTS, condition_name
from .spaces import Box, OutcomeSpace
from .teacher import Demonstration, Demonstrator, NoDemonstration
from .teachers import Teacher
from .version import __version__

__all__ = ["SGIMACTS", "Box", "Config", "ConfigError", "ContractError", "Demonstration", "Demonstrator", "Environment",
           "ExecutionError", "NoDemonstration", "NonFiniteOutcomeWarning", "OutcomeSpace", "Teacher",
           "UnsafePolicyError", "__version__", "condition_name", "envs", "evaluate", "teachers"]
