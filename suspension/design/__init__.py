"""Robust design of springs and dampers: sample-average ride measures in CasADi, IPOPT,
the Pareto sweep and the out-of-sample rating."""
