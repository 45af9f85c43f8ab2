"""Environments: the paper's BallArm, and PlanarArm (an n-joint arm reaching and pointing)."""

from .ballarm import BallArm
from .planar_arm import PlanarArm

__all__ = ["BallArm", "PlanarArm"]
