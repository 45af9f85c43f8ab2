"""Teachers (each a ``sgim.Demonstrator``, the contract in ``sgim.teacher``): ``Teacher`` (fixed demonstrations),
the paper's three for BallArm, PlanarArm's two, ArmToolsToys's three, people and their replays; procedural teachers
(``sgim.Decomposer``): ``ProceduralTeacher``, and PenJoysticks's five (three policy, two procedural). MujocoArm's
(``sgim.teachers.mujoco_arm``) need the mujoco extra and are imported on first use."""

from ..teacher import Demonstration, Demonstrator, NoDemonstration
from .armtoolstoys import armtoolstoys_teachers
from .human import HumanTeacher, RequestDesk
from .paper import paper_teachers
from .pen_joysticks import pen_joysticks_teachers
from .planar_arm import planar_teachers
from .procedural import ProceduralTeacher
from .replay import ReplayTeacher
from .scripted import Teacher

__all__ = ["Demonstration", "Demonstrator", "HumanTeacher", "NoDemonstration", "ProceduralTeacher", "ReplayTeacher",
           "RequestDesk", "Teacher", "armtoolstoys_teachers", "paper_teachers", "pen_joysticks_teachers",
           "planar_teachers"]
