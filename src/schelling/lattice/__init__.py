"""The lattice model: the paper's comparison (Fig. 1, grey squares) and the classic Schelling
lattice as presets of one engine that takes any rule of :mod:`schelling.rules`
(docs/conventions.md, "Lattice rules"). :class:`LatticeRun` advances one run in chunks.

>>> from schelling import Lattice
>>> ens = Lattice(40, T=3, rule="twin").simulate(rho=0.3, t_max=50, replicates=2, seed=1)
>>> x = ens.x.mean("replicate")
>>> round(float(x[0]), 1), bool(x[-1] < x[0] / 2)   # a random city, then segregation
(0.5, True)
"""

from __future__ import annotations

from .._lazy import lazy_exports

#: Where each public name lives, imported on first use (PEP 562): a command that needs one
#: part of the model (or only its parameter declarations) does not load the rest.
_LAZY: dict[str, str] = {
    "Lattice": ".model",
    "lattice_from_options": ".model",
    "neighbourhood_offsets": ".model",
    "AcceptableVacancies": ".observables",
    "acceptable_vacancies": ".observables",
    "cluster_sizes": ".observables",
    "interface_density": ".observables",
    "neighbour_counts": ".observables",
    "segregation_coefficient": ".observables",
    "unhappy_fraction": ".observables",
    "animate": ".plotting",
    "plot_snapshot": ".plotting",
    "LatticeEnsemble": ".stochastic",
    "LatticeFinal": ".stochastic",
    "LatticeObservation": ".stochastic",
    "LatticeRun": ".stochastic",
    "random_city": ".stochastic",
    "simulate": ".stochastic",
    "simulate_final": ".stochastic",
}


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())


__all__ = [
    "AcceptableVacancies",
    "Lattice",
    "LatticeEnsemble",
    "LatticeFinal",
    "LatticeObservation",
    "LatticeRun",
    "acceptable_vacancies",
    "animate",
    "cluster_sizes",
    "interface_density",
    "lattice_from_options",
    "neighbour_counts",
    "neighbourhood_offsets",
    "plot_snapshot",
    "random_city",
    "segregation_coefficient",
    "simulate",
    "simulate_final",
    "unhappy_fraction",
]
