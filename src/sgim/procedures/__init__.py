"""Procedures (SGIM-PB): the room above the policy level where a goal is reached through two easier ones.

A procedure is a pair of sub-goals (ω_a ∈ Ω_a, ω_b ∈ Ω_b); executing it asks the policy level's L⁻¹ for a
sequence reaching ω_a, then one reaching ω_b, and runs them one after the other (``level.py``). The procedural
memory (``memory.py``) keeps, for every outcome a procedure produced, that procedure: P⁻¹(ω) is the procedure that
came nearest ω. The strategies that execute procedures are ``autonomous-procedures`` and ``procedure:<teacher>``.
"""

from .level import ProcedureLevel
from .memory import ProceduralMemory

__all__ = ["ProceduralMemory", "ProcedureLevel"]
