"""Teachers: ``Teacher`` and ``Demonstration``, the paper's three teachers for BallArm, ArmToolsToys's three, people
and their replays."""

from .armtoolstoys import armtoolstoys_teachers
from .human import HumanTeacher, RequestDesk
from .paper import paper_teachers
from .replay import ReplayTeacher
from .teacher import Demonstration, Teacher

__all__ = ["Demonstration", "HumanTeacher", "ReplayTeacher", "RequestDesk", "Teacher", "armtoolstoys_teachers",
           "paper_teachers"]
