"""Teachers: ``Teacher`` and ``Demonstration``, the paper's three teachers for BallArm, and ArmToolsToys's three."""

from .armtoolstoys import armtoolstoys_teachers
from .paper import paper_teachers
from .teacher import Demonstration, Teacher

__all__ = ["Demonstration", "Teacher", "armtoolstoys_teachers", "paper_teachers"]
