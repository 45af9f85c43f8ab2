"""Teachers: ``Teacher`` and ``Demonstration``, the paper's three teachers for BallArm, people and their replays."""

from .human import HumanTeacher, RequestDesk
from .paper import paper_teachers
from .replay import ReplayTeacher
from .teacher import Demonstration, Teacher

__all__ = ["Demonstration", "HumanTeacher", "ReplayTeacher", "RequestDesk", "Teacher", "paper_teachers"]
