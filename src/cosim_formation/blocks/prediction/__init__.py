"""Delay compensation between the channel and the followers' controllers.

- ``block.py``: :class:`LeaderPrediction`, the reference (velocity extrapolation, or the
  leader's sampled closed loop over the age of its data);
- ``prediction_core.c``: the same once in C (``native/block_core.h``), compiled into the
  compiled step loop and into the prediction FMU; :mod:`~.spec` its configuration.
"""

from cosim_formation.blocks.prediction.block import LeaderPrediction
from cosim_formation.blocks.prediction.spec import (
    PREDICTING_MODES,
    PredictionLayout,
    prediction_parameters,
    prediction_spec,
)

__all__ = ["PREDICTING_MODES", "LeaderPrediction", "PredictionLayout",
           "prediction_parameters", "prediction_spec"]
