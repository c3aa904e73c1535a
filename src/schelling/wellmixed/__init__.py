"""Model A: well-mixed patches (Rogers & McKane 2012, section II)."""

from .jamming import JammingPoint, RelaxationFit, jamming_point, relaxation_times, x_inf_curve
from .meanfield import Trajectory, integrate
from .model import StateSpace, WellMixed
from .steady import SteadyState, end_state, segregated_equilibrium
from .stochastic import WellMixedEnsemble

__all__ = [
    "JammingPoint",
    "RelaxationFit",
    "StateSpace",
    "SteadyState",
    "Trajectory",
    "WellMixed",
    "WellMixedEnsemble",
    "end_state",
    "integrate",
    "jamming_point",
    "relaxation_times",
    "segregated_equilibrium",
    "x_inf_curve",
]
