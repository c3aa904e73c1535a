"""Model B: a ring of large patches (Rogers & McKane 2012, section III).

The linear theory about the homogeneous state (eq. 6 of the paper), for Fig. 4's parameters:
vacancies diffuse, ``zeta = alpha - beta`` anti-diffuses, the alternating mode grows at 0.8.

>>> from schelling import Ring
>>> ring = Ring(N=10, tau=0.45, kappa=0.1)
>>> lin = ring.linearisation(rho=0.1)
>>> round(lin.D_gamma, 12), round(lin.D_zeta, 12)
(0.95, -0.4)
>>> rates = ring.growth_rates(rho=0.1)
>>> round(rates.max_rate, 12), round(rates.fastest_q, 6)
(0.8, 3.141593)

Above the boundary rho* the homogeneous state is stable:

>>> from schelling.ring import stability_boundary
>>> round(stability_boundary(tau=0.45, kappa=0.1), 4)
0.2331
"""

from __future__ import annotations

from .._lazy import lazy_exports

#: Where each public name lives, imported on first use (PEP 562): a command that needs one
#: part of the model (or only its parameter declarations) does not load the rest.
_LAZY: dict[str, str] = {
    "Linearisation": ".linear",
    "LinearPrediction": ".linear",
    "ModeRates": ".linear",
    "growth_rates": ".linear",
    "linear_prediction": ".linear",
    "linearisation": ".linear",
    "stability_boundary": ".linear",
    "stability_diagram": ".linear",
    "RingTrajectory": ".meanfield",
    "Ring": ".model",
    "RingEnsemble": ".stochastic",
}


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())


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
