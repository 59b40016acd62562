"""Probabilistic models: the parameters' maximum-entropy Gamma laws and their samplers
(parametric), Soize's random matrices SE+ (nonparametric)."""
