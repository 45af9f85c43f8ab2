"""Teachers: ``Teacher`` and ``Demonstration``, and the paper's three teachers for BallArm."""

from .paper import paper_teachers
from .teacher import Demonstration, Teacher

__all__ = ["Demonstration", "Teacher", "paper_teachers"]
