"""An episode's competence progress: ``prog = 2·(sig(x) − 1)``, x = α_p·(γ₁ − γ₂)/(|T_i|·nbA), |T_i| = 1 [paper].

The paper names the function sig but prints ``sig(x) = (eˣ + e⁻ˣ)/2``: cosh. The two readings differ in kind:

- ``form="tanh"`` (the default, [unpublished] reading) takes sig for the logistic its name denotes and returns
  ``2·logistic(x) − 1 = tanh(x/2)``: bounded by 1, linear for small x. It is signed, but γ₂ ≤ γ₁ always (the
  memory only grows, so competence never falls), so in a run it lies in [0, 1): the magnitude of progress, like
  SAGG-RIAC's interest. On normalised competence (J in [0, 1] for every outcome space) its value does not depend on
  the units of an outcome space, so the progress of a throw and of a placing are comparable.
- ``form="cosh"`` is the formula as printed, ``2·(cosh x − 1)`` ≥ 0, kept as an ablation. It grows as e^|x|: with
  α_p = 1000 and nbA = 10, the first outcome of a type (γ₁ = 1) scores 10⁴¹, and mode 2, which draws pairs in
  proportion to interest, then follows that one pair; positive interests span up to 53 decades
  (docs/decisions/engine.md has the measurements).
"""

from __future__ import annotations

import math

#: x is clipped to ±X_MAX: 2·cosh(690) ≈ 2e299, so an interest (a mean of progresses) and a block of mode 2's
#: sampler stay finite with the literal form. With α_p = 1000 and nbA = 10, |x| ≤ 100.
X_MAX = 690.0


def progress(gamma1: float, gamma2: float, n_movements: int, alpha_p: float, form: str = "tanh") -> float:
    """Competence progress of an episode of ``n_movements`` from γ₁ to γ₂ (see the module docstring)."""
    x = min(max(alpha_p * (gamma1 - gamma2) / n_movements, -X_MAX), X_MAX)
    if form == "cosh":
        return 2.0 * (math.cosh(x) - 1.0)
    return 2.0 / (1.0 + math.exp(-x)) - 1.0
