"""Master curves: the tabulated dimensionless collision of each model, its splines, the fast path
of `collide`, the inverse calibration on it, and how the tables are built."""
