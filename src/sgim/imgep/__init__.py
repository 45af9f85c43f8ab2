"""The published goal-exploration algorithm as a policy level of its own (``Config.policy_level = "imgep"``).

Forestier, Mollard & Oudeyer's *Intrinsically Motivated Goal Exploration Processes with Automatic Curriculum
Learning*, as the authors' public code runs its baselines (shared/design/ARMTOOLSTOYS.md, "Baselines"): per
module a database of the movements that moved its object (``databases``), and per goal 4 exploration
movements around the database's nearest θ plus, for active model babbling, 1 exploitation movement whose
outcome alone updates the module's progress (``decision``). The module and the goal come from the
strategy level's baselines' rules (``sgim.space_choice``): random model babbling (``space_choice =
"random"``), active model babbling (``"proportional"``), flat random goal babbling (``"flat"``); random motor
babbling is the strategy list ``["random"]``. SGIM-ACTS's episodes are the other policy level
(``sgim.policy``); the learner, its memory, records, evaluation and checkpoints are the same.
"""

from .databases import ModuleDatabases
from .decision import IMGEP, Decision

__all__ = ["IMGEP", "Decision", "ModuleDatabases"]
