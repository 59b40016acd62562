"""The platform's model: its parameters, the generated equations (M, R, K, F and the
road's input maps), the assembled system every solver takes, its inputs over time and
its state-space forms."""
