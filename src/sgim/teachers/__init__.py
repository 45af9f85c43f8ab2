"""Teachers (each a ``sgim.Demonstrator``, the contract in ``sgim.teacher``): ``Teacher`` (fixed demonstrations),
the paper's three for BallArm, PlanarArm's two, ArmToolsToys's three, people and their replays. MujocoArm's
(``sgim.teachers.mujoco_arm``) need the mujoco extra and are imported on first use."""

from ..teacher import Demonstration, Demonstrator, NoDemonstration
from .armtoolstoys import armtoolstoys_teachers
from .human import HumanTeacher, RequestDesk
from .paper import paper_teachers
from .planar_arm import planar_teachers
from .replay import ReplayTeacher
from .scripted import Teacher

__all__ = ["Demonstration", "Demonstrator", "HumanTeacher", "NoDemonstration", "ReplayTeacher", "RequestDesk",
           "Teacher", "armtoolstoys_teachers", "paper_teachers", "planar_teachers"]
