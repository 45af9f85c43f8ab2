"""MuJoCo robots as sgim environments (``pip install 'sgim[mujoco]'``; only this package imports mujoco).

``MujocoEnvironment`` turns any MJCF model driven by position servos into an sgim environment (θ = weights
of Gaussian basis functions per servo, plus declared extra dimensions such as a ``Release``; outcomes are
functions of the recorded ``Trajectory``: sensors, joints, body and site positions, contacts);
``position_servos`` converts a model driven by motors. ``grid_goals`` and ``teacher_goals`` build
explicit benchmarks. ``MujocoArm`` is the paper's task in real physics: a 3-joint
arm that throws, places and reaches, with its teachers in ``sgim.teachers.mujoco_arm.mujoco_arm_teachers``.
"""

import ctypes.util
import os
import sys

if sys.platform.startswith("linux") and not os.environ.get("DISPLAY") and "MUJOCO_GL" not in os.environ:
    # MuJoCo picks its OpenGL backend when first imported: offscreen, EGL, else OSMesa (see .render)
    for _backend, _library in (("egl", "EGL"), ("osmesa", "OSMesa")):
        if ctypes.util.find_library(_library):
            os.environ["MUJOCO_GL"] = _backend
            break

try:
    import mujoco  # noqa: F401
except ModuleNotFoundError as exc:
    raise ModuleNotFoundError("sgim.envs.mujoco needs MuJoCo: pip install 'sgim[mujoco]'", name="mujoco") from exc

from ..outcomes import Outcome, grid_goals, teacher_goals
from .arm import MujocoArm
from .environment import MujocoEnvironment, MujocoModelError, OutcomeFunctionError, Release
from .servos import ServoError, actuator_kind, position_servos
from .trajectory import Contacts, Trajectory

__all__ = ["Contacts", "MujocoArm", "MujocoEnvironment", "MujocoModelError", "Outcome", "OutcomeFunctionError",
           "Release", "ServoError", "Trajectory", "actuator_kind", "grid_goals", "position_servos", "teacher_goals"]
