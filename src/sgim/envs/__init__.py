"""Environments: the paper's BallArm."""

from .ballarm import BallArm

__all__ = ["BallArm"]
