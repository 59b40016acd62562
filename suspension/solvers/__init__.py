"""Solvers of the linear platform: statics, modes, frequency responses, transients (and
their compiled kernels), and the independent multibody engine (Exudyn)."""
