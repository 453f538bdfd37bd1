"""Inference: calibration of a model's damping to restitution data, model comparison, and how well
data pin the parameters down."""
