"""Environments: the paper's BallArm, PlanarArm (an n-joint arm reaching and pointing) and ArmToolsToys (tool use)."""

from .armtoolstoys import ArmToolsToys
from .ballarm import BallArm
from .planar_arm import PlanarArm

__all__ = ["ArmToolsToys", "BallArm", "PlanarArm"]
