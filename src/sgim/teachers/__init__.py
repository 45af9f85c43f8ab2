"""Teachers: ``Teacher`` and ``Demonstration``, the paper's three teachers for BallArm, ArmToolsToys's three, people
and their replays."""

from .armtoolstoys import armtoolstoys_teachers
from .human import HumanTeacher, RequestDesk
from .paper import paper_teachers
from .pen_joysticks import pen_joysticks_teachers
from .replay import ReplayTeacher
from .teacher import Demonstration, Teacher

__all__ = ["Demonstration", "HumanTeacher", "ReplayTeacher", "RequestDesk", "Teacher", "armtoolstoys_teachers",
           "paper_teachers"]
__all__ += ["pen_joysticks_teachers"]  # PenJoysticks's pen, j1 and j2 users
