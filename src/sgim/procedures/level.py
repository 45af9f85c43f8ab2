"""Episodes that execute procedures: ``autonomous-procedures`` and ``procedure:<teacher>`` (SGIM-PB).

**Executing** a procedure (ω_a ∈ Ω_a, ω_b ∈ Ω_b): the policy level's L⁻¹ answers with a sequence for ω_a among
the stored sequences no longer than ``max_length − 1`` (so that one primitive is left for ω_b), then with one
for ω_b no longer than what is left of ``max_length``; the two run one after another as one sequence. A sub-goal
with no stored solution that short gets a random primitive (as goal-directed optimisation starts from a random
movement while nothing is known). Procedures nest: the sequence for ω_a may itself have come from a procedure.
The episode's last execution is cut to the movements left; an execution that was cut is not the procedure's, so
the procedural memory does not store it (the policy memory does, like every movement).

**autonomous-procedures**: each execution is local with probability 1 − p_global (``PolicyLevel``'s rule on the
episode's competence) when P⁻¹(τg) exists — P⁻¹(τg), the procedure that came nearest the goal so far, with its
sub-goals perturbed — and otherwise random: a random pair of reached outcomes (for each part, an outcome type
uniformly among those reached by short enough sequences, then one of its outcomes uniformly).

**procedure:<teacher>**: the teacher's decomposition executed as given, then perturbed copies of it (as mimicry
repeats a demonstration with small variations). A perturbation adds N(0, (procedure_spread · range)²) to every
sub-goal dimension, clipped to its space's box.
"""

from __future__ import annotations

import numpy as np

from ..config import Config
from ..policy.level import Competence, p_global
from ..policy.sequences import SequenceLevel
from ..teacher import Procedure
from .memory import ProceduralMemory


class ProcedureLevel:
    """Runs the episodes of the procedural strategies through the policy level (see the module docstring)."""

    def __init__(self, policy: SequenceLevel, memory: ProceduralMemory, config: Config, rng: np.random.Generator):
        if policy.max_length < 2:
            raise ValueError("procedures need sequences of at least two primitives (max_length >= 2)")
        self.policy, self.memory, self.config, self.rng = policy, memory, config, rng
        self.spaces = policy.spaces

    def episode(self, space: str, goal: np.ndarray, given: Procedure | None, n: int) -> tuple[float, float]:
        """n movements for ``goal``: a teacher's procedure ``given`` and perturbations of it, or (None) autonomous
        exploration of procedures; returns (γ₁, γ₂)."""
        competence = self.policy.begin(space, goal, self.policy.k)
        gamma1 = competence.gamma
        spent = self.execute(given, space, goal, competence, n) if given is not None else 0
        while spent < n:
            if given is not None:
                procedure = self.perturb(given)
            else:
                known = self.memory.nearest(space, goal)
                local = known is not None and self.rng.random() >= p_global(self.config, competence.mean_nearest())
                procedure = self.perturb(known) if local else self.random_procedure()
            spent += self.execute(procedure, space, goal, competence, n - spent)
        return gamma1, competence.gamma

    def sequence(self, procedure: Procedure) -> np.ndarray:
        """The sequence that executes ``procedure``: L⁻¹(ω_a) then L⁻¹(ω_b), at most ``max_length`` together."""
        first = self.policy.sequence_for(procedure.space_a, procedure.goal_a, self.policy.max_length - 1)
        second = self.policy.sequence_for(procedure.space_b, procedure.goal_b, self.policy.max_length - len(first))
        return np.concatenate([first, second])

    def execute(self, procedure: Procedure, space: str, goal: np.ndarray, competence: Competence,
                remaining: int) -> int:
        """Execute ``procedure`` (cut to ``remaining`` movements) for ``goal``; return the movements spent."""
        whole = self.sequence(procedure)
        cut = len(whole) > remaining
        sequence = whole[:remaining]
        _, (out,) = self.policy.run(space, goal, competence, [sequence], None if cut else [procedure.pair])
        if not cut:
            self.memory.add(out, procedure, len(self.policy.memory) - 1)
        return len(sequence)

    def random_procedure(self) -> Procedure:
        """A random pair of reached outcomes (a space uniform with a goal uniform in it while nothing is)."""
        parts = []
        bound = self.policy.max_length - 1
        reached = [name for name in self.spaces if any(len(self.policy.memory.by_length[length][name])
                                                       for length in range(1, bound + 1))]
        for _ in range(2):
            if reached:
                name = reached[int(self.rng.integers(len(reached)))]
                parts += [name, self.policy.memory.draw(name, bound, self.rng)]
            else:
                name = list(self.spaces)[int(self.rng.integers(len(self.spaces)))]
                parts += [name, self.spaces[name].sample(self.rng)]
        return Procedure(*parts)

    def perturb(self, procedure: Procedure) -> Procedure:
        """``procedure`` with N(0, (procedure_spread · range)²) added to each sub-goal dimension, kept in the box."""
        goals = []
        for name, goal in ((procedure.space_a, procedure.goal_a), (procedure.space_b, procedure.goal_b)):
            space = self.spaces[name]
            goals.append(np.clip(goal + self.rng.normal(0.0, self.config.procedure_spread * space.width),
                                 space.low, space.high))
        return Procedure(procedure.space_a, goals[0], procedure.space_b, goals[1])
