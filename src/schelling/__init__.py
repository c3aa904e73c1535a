"""schelling: the physics of segregation.

Schelling-type models of segregation, their exact stochastic simulation and
their mean-field theory, after T. Rogers and A. J. McKane, "Jamming and pattern
formation in models of segregation", Phys. Rev. E 85, 041136 (2012).

>>> import schelling as sg
>>> model = sg.WellMixed(K=9, T=3)
"""

from __future__ import annotations

from ._lazy import lazy_exports

#: The release. Bumped whenever a default changes the numbers a seed draws (CHANGELOG.md).
__version__ = "0.3.0"


from .errors import SchellingError

#: Where each public name lives. They are imported on first use (PEP 562), so that a command
#: or a script pays only for the parts it touches (the whole package takes about 1.8 s to
#: import: numba, scipy, xarray, matplotlib).
_LAZY: dict[str, str] = {
    "figures": ".figures", "rules": ".rules", "studies": ".studies", "sweep": ".sweep",
    "explore": ".explore",  # the package; called, the notebook explorer
    "Lattice": ".lattice", "LatticeEnsemble": ".lattice",
    "build_report": ".report", "reproduce": ".report",
    "Ensemble": ".results", "load": ".results", "read_provenance": ".results", "save": ".results",
    "Ring": ".ring", "RingEnsemble": ".ring", "RingTrajectory": ".ring",
    "Patches": ".patches",
    "JammingPoint": ".wellmixed", "Trajectory": ".wellmixed", "WellMixed": ".wellmixed",
    "WellMixedEnsemble": ".wellmixed",
}


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())


__all__ = [
    "Ensemble",
    "JammingPoint",
    "Lattice",
    "LatticeEnsemble",
    "Patches",
    "Ring",
    "RingEnsemble",
    "RingTrajectory",
    "SchellingError",
    "Trajectory",
    "WellMixed",
    "WellMixedEnsemble",
    "__version__",
    "build_report",
    "explore",
    "figures",
    "load",
    "read_provenance",
    "reproduce",
    "rules",
    "save",
    "studies",
    "sweep",
]
