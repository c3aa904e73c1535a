"""Model A: well-mixed patches (Rogers & McKane 2012, section II).

The mean field (eq. 2) from a random city, below and above the jamming point:

>>> from schelling import WellMixed
>>> model = WellMixed(K=9, T=3)
>>> [model.mean_field(rho=rho).outcome for rho in (0.05, 0.1)]
['jammed', 'segregated']

The jamming point, by bisection inside a given bracket (the default scans for one, and
narrows it to 1e-9):

>>> jp = model.jamming_point(tol=1e-6, bracket=(0.07, 0.09), eigen=False)
>>> round(jp.rho_c, 5)
0.07961

Finite cities, simulated exactly: replicate ``i`` depends only on the seed and ``i``.

>>> runs = model.simulate(N=200, rho=0.3, t_max=100, replicates=3, seed=1)
>>> runs.x.dims, runs.x.shape
(('replicate', 't'), (3, 201))
>>> alone = model.simulate(N=200, rho=0.3, t_max=100, replicate_ids=[2], seed=1)
>>> bool((alone.x.values[0] == runs.x.values[2]).all())
True
"""

from __future__ import annotations

from .._lazy import lazy_exports

#: Where each public name lives, imported on first use (PEP 562): a command that needs one
#: part of the model (or only its parameter declarations) does not load the rest.
_LAZY: dict[str, str] = {
    "JammingPoint": ".jamming",
    "RelaxationFit": ".jamming",
    "jamming_point": ".jamming",
    "relaxation_times": ".jamming",
    "x_inf_curve": ".jamming",
    "Trajectory": ".meanfield",
    "integrate": ".meanfield",
    "StateSpace": ".model",
    "WellMixed": ".model",
    "SteadyState": ".steady",
    "end_state": ".steady",
    "segregated_equilibrium": ".steady",
    "WellMixedEnsemble": ".stochastic",
}


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())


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
