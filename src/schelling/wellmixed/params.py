"""Model A's parameters, declared once (paper section II; docs/conventions.md, "Model A").

Every interface is generated from :data:`PARAMS` (and the rule options of
:mod:`schelling.rule_options`): the checks of :class:`~schelling.wellmixed.WellMixed` and of
:func:`~schelling.wellmixed.stochastic.simulate`, the options of ``schelling simulate
wellmixed``, ``meanfield``, ``jamming`` and ``relaxation``, the keys of the sweep kinds
``wellmixed.*`` and the explorer's controls. The constants every layer shares (the engines'
names, the jamming threshold, the integrators' names) are defined here and nowhere else.

This module imports nothing heavy: a command line is built from it without numpy.
"""

from __future__ import annotations

from typing import Any

from ..errors import SchellingError
from ..params import REQUIRED, RHO, RUN, Parameter, Parameters
from ..validation import check_wellmixed_simulation

#: The engines of :func:`schelling.wellmixed.stochastic.simulate` (``auto`` first: the default).
ENGINES: tuple[str, ...] = ("auto", "rejection-free", "pairs", "micro")
#: A replicate has unjammed once its interface density x falls below this: jammed states have
#: x near 0.45, segregated ones near 0 (Fig. 2).
JAM_THRESHOLD = 0.25
#: The integrators of eq. (2): adaptive Dormand-Prince, or forward Euler (the paper's scheme).
#: The integrators of eq. (2): Dormand-Prince (converged, the mean field's default), CVODE's
#: BDF with the analytic Jacobian (the jamming-point searches' default), RODAS4 (a
#: Rosenbrock method) and forward Euler (the paper's scheme); schelling.wellmixed.meanfield.
METHODS: tuple[str, ...] = ("adaptive", "stiff", "rodas4", "euler")
#: The mean field's initial states.
INITIALS: tuple[str, ...] = ("well-mixed", "segregated")
#: The widest bisection bracket for rho_c one may ask for (the scan that brackets it steps by
#: 0.025).
MAX_TOL = 0.01

PARAMS = Parameters(
    Parameter("K", int, 9, "residences per patch", minimum=2, equation="eq. (2)",
              label="K (residences per patch)"),
    Parameter("N", int, 1000, minimum=1, label="N (patches)",
              help="number of patches, each of K residences (one unit of time is N steps)"),
    RHO.replace(equation="eq. (2)",
                note="each type gets round((1-rho)/2 N K) agents (with --phi: "
                     "round(phi (1-rho) N K) A agents)"),
    Parameter("t_max", float, REQUIRED, minimum=0.0, open_minimum=True,
              unit="units of N steps", help="length of the run"),
    *RUN,
    Parameter("engine", str, ENGINES[0], choices=ENGINES,
              help="auto (default: pairs or rejection-free, window by window, from the moves "
                   "it counts), rejection-free (fast near jamming), pairs (only the steps that "
                   "draw an agent, then a vacancy) or micro (step by step); the same process, "
                   "each drawing its own numbers"),
    Parameter("record_every", float, None, minimum=0.0, open_minimum=True,
              help="time between recorded points (default t_max/200)"),
    Parameter("jam_threshold", float, JAM_THRESHOLD, minimum=0.0, maximum=1.0,
              open_minimum=True, help="a replicate unjams when x falls below this",
              note="x lies in [0, 1]"),
    Parameter("method", str, METHODS[0], choices=METHODS,
              help="adaptive: Dormand-Prince (the mean field's default); stiff: CVODE's BDF "
                   "(the jamming point's default); rodas4: Rosenbrock; euler: forward Euler "
                   "(the paper's scheme)"),
    Parameter("dt", float, 0.01, minimum=0.0, open_minimum=True, help="Euler step"),
    Parameter("initial", str, INITIALS[0], choices=INITIALS,
              help="the initial state of eq. (2)"),
    Parameter("tol", float, 1e-9, minimum=0.0, open_minimum=True, maximum=MAX_TOL,
              help="width of the final bisection bracket of rho_c",
              too_large=f"tol must be at most {MAX_TOL:g} (the scan that brackets rho_c "
                        f"already steps by 0.025); got tol={{value:g}}"),
)


def check_simulation(K: int, *, N: Any, t_max: Any, engine: Any, jam_threshold: Any,
                     replicates: Any, replicate_ids: Any, record_every: Any = None,
                     t_eval: Any = None) -> dict[str, Any]:
    """The arguments of :func:`schelling.wellmixed.stochastic.simulate` checked against
    :data:`PARAMS` and against each other; returns ``N``, ``t_max``, ``jam_threshold`` and the
    replicate numbers ``ids`` in their canonical types.

    ``N K`` must stay below 2**32 (the engines number residences in 32 bits); the memory and
    the steps the run would take are refused up front
    (:func:`schelling.validation.check_wellmixed_simulation`)."""
    N = PARAMS["N"].check(N, strict=True)
    if N * K > 2**32 - 1:
        raise SchellingError(f"N*K must stay below 2**32 = {2**32}; got N={N}, K={K}: "
                             f"use N <= {(2**32 - 1) // K}")
    t_max = PARAMS["t_max"].check(t_max)
    PARAMS["engine"].check(engine)
    jam_threshold = PARAMS["jam_threshold"].check(jam_threshold)
    check_wellmixed_simulation(N, K, replicates, t_max, record_every, t_eval, replicate_ids,
                               engine)
    if replicate_ids is not None:
        one = PARAMS["first_replicate"].replace(name="replicate id", help="")
        ids = [one.check(i, strict=True) for i in replicate_ids]
        if not ids or len(set(ids)) != len(ids):
            raise SchellingError("replicate_ids must be a non-empty list of distinct integers")
        if replicates is not None and replicates != len(ids):
            raise SchellingError(f"replicates={replicates} but {len(ids)} replicate_ids given: "
                                 "give one or the other")
    else:
        ids = list(range(PARAMS["replicates"].check(1 if replicates is None else replicates,
                                                    strict=True)))
    return {"N": N, "t_max": t_max, "jam_threshold": jam_threshold, "ids": ids}


#: The unjamming criterion of finite cities (:class:`schelling.wellmixed.unjamming.
#: UnjammingCriterion`): a Schmitt trigger on x(t), its ``lower`` level the jamming threshold.
UNJAMMING = Parameters(
    Parameter("lower", float, JAM_THRESHOLD, minimum=0.0, maximum=1.0, open_minimum=True,
              open_maximum=True, help="a city unjams when x falls below this"),
    Parameter("upper", float, 0.40, minimum=0.0, maximum=1.0, open_minimum=True,
              open_maximum=True,
              help="... and counts as jammed again if x climbs back above this"),
    Parameter("settled", float, 0.10, minimum=0.0, maximum=1.0, open_minimum=True,
              open_maximum=True,
              help="an unjammed city is let go once x is below this"),
    Parameter("predict", bool, True,
              help="integrate eq. (2) from each city's own start (default: yes)"),
    Parameter("predict_limit", float, 1e6, minimum=0.0, open_minimum=True,
              help="longest integration of a city's own eq. (2)"),
)
