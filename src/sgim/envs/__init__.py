"""Environments: the paper's BallArm, PlanarArm (an n-joint arm reaching and pointing), ArmToolsToys (tool use),
PenJoysticks (sequences of primitives: a pen, two joysticks and a game character), and MujocoArm (the paper's
task in MuJoCo; ``pip install 'sgim[mujoco]'``, imported on first use)."""

from typing import Any

from .armtoolstoys import ArmToolsToys
from .ballarm import BallArm
from .pen_joysticks import PenJoysticks
from .planar_arm import PlanarArm

__all__ = ["ArmToolsToys", "BallArm", "MujocoArm", "PenJoysticks", "PlanarArm"]


def __getattr__(name: str) -> Any:
    # MujocoArm imports mujoco, an optional extra: only when it is asked for
    if name == "MujocoArm":
        from .mujoco.arm import MujocoArm

        return MujocoArm
    raise AttributeError(f"module 'sgim.envs' has no attribute {name!r}")
