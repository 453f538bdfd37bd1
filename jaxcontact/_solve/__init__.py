"""The ODE solve: options, the dimensionless problem, its phases and event root finder, the results
in SI units, and batching."""
