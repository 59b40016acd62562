"""Robust design of springs and dampers: sample-average ride measures in CasADi, IPOPT,
the Pareto sweep and the out-of-sample rating (:mod:`suspension.design.robust`).

The names a script needs are here: ``from suspension.design import DesignProblem,
optimise, pareto, rate, report``.
"""

from suspension.design.robust import (VARIABLES, DesignProblem, DesignResult, RoadCase, apply,
                                      optimise, pareto, rate, report)

__all__ = ["VARIABLES", "DesignProblem", "DesignResult", "RoadCase", "apply", "optimise",
           "pareto", "rate", "report"]
