"""MuJoCo robots as sgim environments (``pip install 'sgim[mujoco]'``; only this package imports mujoco).

``MujocoEnvironment`` turns any MJCF model driven by position servos into an sgim environment (θ = weights
of Gaussian basis functions per servo, plus declared extra dimensions such as a ``Release``; outcomes are
functions of the recorded ``Trajectory``). ``MujocoArm`` is the paper's task in real physics: a 3-joint
arm that throws, places and reaches, with its teachers in ``sgim.envs.mujoco.teachers.mujoco_arm_teachers``.
"""

try:
    import mujoco  # noqa: F401
except ModuleNotFoundError as exc:
    raise ModuleNotFoundError("sgim.envs.mujoco needs MuJoCo: pip install 'sgim[mujoco]'", name="mujoco") from exc

from ..outcomes import Outcome
from .arm import MujocoArm
from .environment import MujocoEnvironment, MujocoModelError, OutcomeFunctionError, Release, Trajectory

__all__ = ["MujocoArm", "MujocoEnvironment", "MujocoModelError", "Outcome", "OutcomeFunctionError", "Release",
           "Trajectory"]
