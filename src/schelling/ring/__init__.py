"""Model B: a ring of large patches (Rogers & McKane 2012, section III)."""

from .linear import (
    Linearisation,
    LinearPrediction,
    ModeRates,
    growth_rates,
    linear_prediction,
    linearisation,
    stability_boundary,
    stability_diagram,
)
from .meanfield import RingTrajectory
from .model import Ring
from .stochastic import RingEnsemble

__all__ = [
    "LinearPrediction",
    "Linearisation",
    "ModeRates",
    "Ring",
    "RingEnsemble",
    "RingTrajectory",
    "growth_rates",
    "linear_prediction",
    "linearisation",
    "stability_boundary",
    "stability_diagram",
]
