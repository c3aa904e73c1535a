"""Model B on any graph of patches: the ring of Rogers & McKane (2012, section III) on a graph.

Built-in graphs by spec string (``ring:N``, ``square:NxM``, ``triangular:NxM``,
``hexagonal:NxM``, ``petersen``, ``chicago``, ...), networkx and libpysal graphs, adjacency
lists and files. On a regular graph with equal capacities the rates are the ring's
coefficients times the spectrum of the random-walk Laplacian: the square and honeycomb tori
are bipartite and hold the alternating pattern at the ring's rate; the triangular torus
cannot alternate and its fastest mode is slower:

>>> from schelling.patches import Patches
>>> [round(Patches(g, tau=0.45, kappa=0.1).rates(rho=0.1).fastest_rate, 9)
...  for g in ("ring:10", "square:6x6", "hexagonal:6x6", "triangular:6x6")]
[0.8, 0.8, 0.8, 0.6]

The names are imported on first use, so that ``schelling.patches.params`` (which builds the
command line) costs no numerical import.
"""

from __future__ import annotations

from .._lazy import lazy_exports

_LAZY: dict[str, str] = {
    "Graph": ".graphs", "make_graph": ".graphs", "LinearPrediction": ".linear",
    "ModeRates": ".linear", "BaseState": ".meanfield", "PatchesTrajectory": ".meanfield",
    "Patches": ".model", "PARAMETERS": ".params", "PatchesEnsemble": ".stochastic",
}


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())


__all__ = [
    "PARAMETERS",
    "BaseState",
    "Graph",
    "LinearPrediction",
    "ModeRates",
    "Patches",
    "PatchesEnsemble",
    "PatchesTrajectory",
    "make_graph",
]
