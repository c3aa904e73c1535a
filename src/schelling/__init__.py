"""schelling: the physics of segregation.

Schelling-type models of segregation, their exact stochastic simulation and
their mean-field theory, after T. Rogers and A. J. McKane, "Jamming and pattern
formation in models of segregation", Phys. Rev. E 85, 041136 (2012).

>>> import schelling as sg
>>> model = sg.WellMixed(K=9, T=3)
"""

from __future__ import annotations

__version__ = "0.1.0"

from .errors import SchellingError
from .results import load, read_provenance, save
from .wellmixed import WellMixed

__all__ = [
    "SchellingError",
    "WellMixed",
    "__version__",
    "load",
    "read_provenance",
    "save",
]
