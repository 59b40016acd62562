"""Sensitivity analysis: Sobol' indices (Saltelli), local elasticities by automatic
differentiation, and the scalar and curve quantities they take."""
