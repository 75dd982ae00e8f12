"""Actuator compensation: forward predictors and delay/amplitude estimators.

Pure functions and small state machines over signal histories (chapter 5 of
the reference); no MuJoCo, no Rerun.
"""

from vlab.compensation.laguerre import LaguerreExtrapolator, LaguerrePredictor
from vlab.compensation.mcsmd import MCSmdController
from vlab.compensation.predictors import PREDICTORS, Poly3Predictor, make_predictor
from vlab.compensation.registry import ESTIMATORS, OUTER_LOOPS, make_estimator, make_outer_loop

__all__ = [
    "ESTIMATORS",
    "OUTER_LOOPS",
    "PREDICTORS",
    "LaguerreExtrapolator",
    "LaguerrePredictor",
    "MCSmdController",
    "Poly3Predictor",
    "make_estimator",
    "make_outer_loop",
    "make_predictor",
]
