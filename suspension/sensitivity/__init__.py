"""Sensitivity analysis: Sobol' indices by Saltelli's design (:mod:`~suspension.
sensitivity.sobol`), local elasticities by automatic differentiation (:mod:`~suspension.
sensitivity.local`), and the scalar and curve quantities they take (:mod:`~suspension.
sensitivity.quantities`).

The names a script needs are here: ``from suspension.sensitivity import Quantities,
sobol_indices, local_sensitivity``.
"""

from suspension.sensitivity.local import LocalSensitivity, local_sensitivity
from suspension.sensitivity.quantities import Quantities
from suspension.sensitivity.sobol import SobolResult, sobol_indices

__all__ = ["LocalSensitivity", "Quantities", "SobolResult", "local_sensitivity",
           "sobol_indices"]
