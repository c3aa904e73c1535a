"""Model B on a graph: its parameters, declared once (validation and the command line)."""

from __future__ import annotations

from ..params import REQUIRED, Parameter, Parameters

#: Widest smoothing of the threshold: Theta_kappa(1) = 0.51 at kappa = 100 (as on the ring).
MAX_KAPPA = 100.0

PARAMETERS = Parameters(
    Parameter("graph", str, REQUIRED, "the graph of patches: ring:N, path:N, square:NxM, "
              "square-free:NxM, moore:NxM, moore-free:NxM, triangular:NxM, hexagonal:NxM, "
              "petersen, file:PATH (edge list or GraphML) or chicago", label="graph"),
    Parameter("capacity", str, None, "capacities c_i (K_i = c_i K): a file of one number a "
              "line, or the name of a node attribute of the graph or map", label="c_i"),
    Parameter("tau", float, REQUIRED, "threshold T/K_j, a fraction of the destination's "
              "capacity", minimum=0.0, maximum=1.0, open_minimum=True, open_maximum=True,
              equation="eq. (P1)", label="τ", step=0.005),
    Parameter("kappa", float, REQUIRED, "width of the smoothed threshold Theta_kappa",
              minimum=0.0, maximum=MAX_KAPPA, open_minimum=True, equation="eq. (P1)",
              label="κ", log=True),
    Parameter("rho", float, REQUIRED, "the vacancy density", minimum=0.0, maximum=1.0,
              open_minimum=True, open_maximum=True, equation="eq. (P2)", label="ρ",
              step=0.005),
    Parameter("K", int, REQUIRED, "residences per unit capacity", minimum=1, label="K",
              log=True),
    Parameter("t_max", float, 16.0, "final time", minimum=0.0, open_minimum=True,
              maximum=1e10, unit="sum_i K_i steps", label="t_max"),
    Parameter("dt", float, None, "recording interval (default t_max/160)", minimum=0.0,
              open_minimum=True, unit="sum_i K_i steps"),
    Parameter("replicates", int, 1, "independent runs", minimum=1, maximum=100000),
    Parameter("seed", int, None, "seed of the runs (default: fresh, and reported)",
              minimum=0),
    Parameter("init", str, "random", "initial city: agents placed uniformly (random) or at "
              "the base state's occupancy with random types (base)",
              choices=("random", "base")),
)

#: What a :class:`schelling.patches.Patches` model is made of.
MODEL = PARAMETERS.select("tau", "kappa")
