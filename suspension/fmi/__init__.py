"""The model out to FMI tools: an FMI 2.0 FMU (Model Exchange and Co-Simulation) built
from the CasADi functions' generated C."""
