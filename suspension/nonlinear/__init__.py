"""The nonlinear platform: finite rotations and nonlinear force elements (tire lift-off,
bump and rebound stops, asymmetric dampers), integrated in batches (NumPy or Numba)."""
