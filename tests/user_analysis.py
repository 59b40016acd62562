"""A user-defined analysis, as the README shows one: the static sag of each strut.

Kept in its own module (not a test module) so that Dask workers can receive it.
"""

from __future__ import annotations

import numpy as np

from suspension.solvers.statics import equilibrium


class StrutSag:
    """Static compression of the four suspension springs, m (one case, four struts)."""

    kind = "strut_sag"
    point_dim = "case"
    component_dim = "strut"
    points = np.array(["static"])
    components = ("dd", "di", "td", "ti")
    units = ("m",) * 4

    def evaluate(self, params, backend="numpy"):
        sag = np.atleast_2d(equilibrium(params, check=False).strut_compression_m)
        return sag[:, None, :]  # (n, 1, 4)

    def energy(self, response):
        return (response**2).sum(axis=(1, 2))

    def describe(self):
        return {"analysis": "strut_sag"}
