"""Symbolic derivation of the 7-DOF platform (and its variant with a seated occupant)
and the code generator.

Data flows one way: ``derive`` (SymPy) -> ``generated/`` (checked-in NumPy and
CasADi code) -> ``suspension`` (the runtime, which never imports SymPy).

Modules
-------
symbols   names, argument orders and SymPy symbols (the public contract)
platform  Newton-Euler derivation and linearisation: M, R, K, F
paper     the paper's Eqs. (2)-(7) as printed, for comparison in tests
codegen   NumPy and CasADi printers, file headers, staleness check
"""
