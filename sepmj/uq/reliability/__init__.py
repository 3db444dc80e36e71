"""Rare-event methods in standard normal space: FORM, SORM, importance sampling.

A limit state is a vectorized g(U (n, P)) -> (n,) of independent standard
normals, g < 0 failure, NaN a failed evaluation. Compose it with
`sepmj.uq.uncertainty.normal_to_physical` to run the engine in physical units.
"""

from sepmj.uq.reliability.form import DesignPoint, FormResult, LimitState, form
from sepmj.uq.reliability.importance import IsResult, importance_sampling, shifted_normals
from sepmj.uq.reliability.sorm import SormResult, sorm, sorm_probabilities

__all__ = [
    "DesignPoint",
    "FormResult",
    "IsResult",
    "LimitState",
    "SormResult",
    "form",
    "importance_sampling",
    "shifted_normals",
    "sorm",
    "sorm_probabilities",
]
