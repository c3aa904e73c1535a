"""Model B's parameters, declared once (paper section III; docs/conventions.md, "Model B").

:class:`~schelling.ring.Ring` checks ``N``, ``tau`` and ``kappa`` against :data:`PARAMS`; the
commands ``schelling ring stability`` / ``ring meanfield`` / ``simulate ring``, the sweep kinds
``ring.*`` and the explorer's ring controls are generated from it. Imports nothing heavy.
"""

from __future__ import annotations

from ..params import REQUIRED, RHO, RUN, Parameter, Parameters

#: Widest smoothing of the threshold: Theta_kappa(1) = 0.51 at kappa = 100.
MAX_KAPPA = 100.0
#: The mean field's starts: the paper's alternating perturbation, or a random city.
INITS: tuple[str, ...] = ("alternating", "random")

PARAMS = Parameters(
    Parameter("N", int, 10, minimum=3, label="N (patches)",
              help="patches on the ring (at least 3: a patch has two distinct neighbours)"),
    RHO.replace(equation="eq. (5)"),
    Parameter("tau", float, REQUIRED, "the tolerated fraction T/K", minimum=0.0, maximum=1.0,
              open_minimum=True, open_maximum=True, equation="eq. (5)", label="tau = T/K"),
    Parameter("kappa", float, REQUIRED, "the width of Theta_kappa", minimum=0.0,
              open_minimum=True, maximum=MAX_KAPPA, equation="eq. (5)",
              label="kappa (smoothing)",
              too_large=f"kappa must be at most {MAX_KAPPA:g} (beyond it Theta_kappa is flat "
                        f"to 2% over the whole range of its argument); got kappa={{value:g}}"),
    Parameter("K", int, REQUIRED, "residences per patch", minimum=2,
              label="K (residences per patch)"),
    Parameter("t_max", float, 16.0, minimum=0.0, open_minimum=True, unit="units of N K steps",
              help="final time"),
    Parameter("dt", float, None, minimum=0.0, open_minimum=True,
              help="recording interval (default t_max/160)"),
    Parameter("epsilon", float, 1e-3, minimum=0.0, open_minimum=True, equation="eq. (6)",
              label="epsilon (alternating amplitude)",
              help="amplitude of the alternating perturbation"),
    Parameter("method", str, "DOP853", help="scipy's integrator of eq. (5) (solve_ivp)"),
    Parameter("init", str, INITS[0], choices=INITS,
              help="initial state: the paper's alternating perturbation or a random city"),
    *RUN,
)
