"""The jerk-controlled linear inverted pendulum (1)-(4) and its predictions over the horizon (5)-(8)."""

from walkopt.model.dynamics import LIPM, CoMState
from walkopt.model.predictions import Predictions, prediction_matrices

__all__ = ["LIPM", "CoMState", "Predictions", "prediction_matrices"]
