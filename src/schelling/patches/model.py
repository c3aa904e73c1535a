"""Model B on any graph of patches (the ring of Rogers & McKane 2012, section III, on a graph).

Patches are the nodes of a graph; patch ``i`` has ``K_i = c_i K`` residences. One step: draw a
residence uniformly from all ``sum_i K_i``; if it holds an agent in patch ``i``, pick a
neighbour ``j`` of ``i`` with probability ``1/deg i`` and a residence of ``j`` uniformly; if
that is vacant an A agent moves with probability ``Theta_kappa(tau - b_j/K_j)``, a B agent with
``Theta_kappa(tau - a_j/K_j)`` (the destination decides). One unit of time is ``sum_i K_i``
steps. On the cycle with unit capacities this is :class:`schelling.ring.Ring` exactly.
Equations (P1)-(P3) are derived in docs/patches.md.
"""

from __future__ import annotations

from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import SchellingError
from .graphs import Graph, make_graph
from .params import MODEL

if TYPE_CHECKING:
    import xarray as xr

    from ..seeds import SeedLike
    from .linear import LinearPrediction, ModeRates
    from .meanfield import BaseState, Operators, PatchesTrajectory
    from .stochastic import PatchesEnsemble


class Patches:
    """Model B on a graph: ``Patches(graph, tau=..., kappa=..., capacity=...)``.

    ``graph``: a spec string (``"square:10x10"``, ``"chicago"``, ...), a networkx graph, a
    libpysal weights object, an adjacency list or a :class:`~schelling.patches.graphs.Graph`;
    ``capacity``: ``c_i`` (a list, a file or a node attribute name; default all 1).

    >>> model = Patches("square:10x10", tau=0.45, kappa=0.1)
    >>> round(model.rates(rho=0.1).fastest_rate, 9)
    0.8
    """

    def __init__(self, graph: Any, tau: float, kappa: float, capacity: Any = None) -> None:
        checked = MODEL.check({"tau": tau, "kappa": kappa})
        self.tau: float = checked["tau"]
        self.kappa: float = checked["kappa"]
        self.graph: Graph = make_graph(graph, capacity)

    def __repr__(self) -> str:
        return f"Patches({self.graph.spec!r}, tau={self.tau:g}, kappa={self.kappa:g})"

    @property
    def n(self) -> int:
        return self.graph.n

    @property
    def parameters(self) -> dict[str, Any]:
        return {"graph": self.graph.spec, "tau": self.tau, "kappa": self.kappa,
                "n_patches": self.n}

    @cached_property
    def operators(self) -> Operators:
        from .meanfield import Operators

        return Operators.of(self.graph)

    # ---- mean field (eq. P1) and the base state (eq. P2) ----------------------------------
    def rhs(self, alpha: Any, beta: Any) -> tuple[np.ndarray, np.ndarray]:
        """Eq. (P1)."""
        from .meanfield import rhs

        return rhs(self.operators, self.tau, self.kappa, np.asarray(alpha, float),
                   np.asarray(beta, float))

    def jacobian(self, alpha: Any, beta: Any):
        """The exact sparse Jacobian of eq. (P1) in ``(alpha, beta)``."""
        from .meanfield import jacobian

        return jacobian(self.operators, self.tau, self.kappa, np.asarray(alpha, float),
                        np.asarray(beta, float))

    def base_state(self, rho: float) -> BaseState:
        """The symmetric stationary state at vacancy density ``rho`` (eq. (P2))."""
        from .meanfield import base_state

        return base_state(self.operators, self.tau, self.kappa, rho)

    def perturbed_base_state(self, rho: float, epsilon: float = 1e-3
                             ) -> tuple[np.ndarray, np.ndarray]:
        """The base state plus ``epsilon`` times the fastest zeta mode (largest entry 1)."""
        rates = self.rates(rho)
        u = rates.base.u
        if not 0.0 < abs(epsilon) <= u.min():
            raise SchellingError(f"epsilon must satisfy 0 < |epsilon| <= min u_i = "
                                 f"{u.min():g}; got epsilon={epsilon}")
        mode = rates.modes_zeta[:, 0]
        return u + 0.5 * epsilon * mode, u - 0.5 * epsilon * mode

    def mean_field(self, alpha0: Any = None, beta0: Any = None, t_max: float = 16.0, *,
                   rho: float | None = None, epsilon: float = 1e-3, **kwargs: Any
                   ) -> PatchesTrajectory:
        """Integrate eq. (P1) from ``(alpha0, beta0)``, or (when not given) from the base state
        at ``rho`` perturbed by ``epsilon`` times its fastest zeta mode; see
        :func:`schelling.patches.meanfield.integrate`."""
        from .meanfield import integrate

        if alpha0 is None or beta0 is None:
            if rho is None:
                raise SchellingError("give the initial densities (alpha0, beta0) or rho (to "
                                     "start from the perturbed base state)")
            alpha0, beta0 = self.perturbed_base_state(rho, epsilon)
        return integrate(self.operators, self.tau, self.kappa, alpha0, beta0, t_max,
                         parameters=self.parameters, **kwargs)

    # ---- linear theory (eq. P3) -----------------------------------------------------------
    def rates(self, rho: float, n_modes: int | None = None) -> ModeRates:
        """Every mode's growth rate and shape about the base state (eq. (P3));
        ``.to_xarray()`` carries the graph and the parameters."""
        from .linear import mode_rates

        return mode_rates(self.operators, self.tau, self.kappa, rho, n_modes,
                          provenance={**self.parameters, "graph_summary": self.graph.summary()})

    def laplacian_rates(self, rho: float) -> tuple[np.ndarray, np.ndarray]:
        """Regular graph, equal capacities: the rates from the spectrum of ``I - P``."""
        from .linear import laplacian_rates

        return laplacian_rates(self.operators, self.tau, self.kappa, rho)

    def linear_prediction(self, alpha0: Any, beta0: Any, t: Any) -> LinearPrediction:
        """zeta(t) of the linear theory from the given start (eq. (P3))."""
        from .linear import linear_prediction

        return linear_prediction(self.operators, self.tau, self.kappa, alpha0, beta0, t)

    def stability_boundary(self, tau: float | None = None) -> float:
        """The vacancy density above which the base state is stable, at ``tau``."""
        from .linear import stability_boundary

        tau = self.tau if tau is None else MODEL["tau"].check(tau)
        return stability_boundary(self.operators, tau, self.kappa)

    def stability_diagram(self, rho: Any = None, tau: Any = None) -> xr.Dataset:
        """The fastest rate about the base state over a (rho, tau) grid at this kappa."""
        from .linear import stability_diagram

        rho = np.linspace(0.02, 0.98, 25) if rho is None else rho
        tau = np.linspace(0.02, 0.98, 25) if tau is None else tau
        return stability_diagram(self.operators, self.kappa, rho, tau)

    # ---- exact simulation ---------------------------------------------------------------
    def simulate(self, K: int, rho: float | None = None, t_max: float = 16.0,
                 replicates: int = 1, seed: SeedLike = None, *, init: str = "random",
                 **kwargs: Any) -> PatchesEnsemble:
        """Exact rejection-free simulation; see :func:`schelling.patches.stochastic.simulate`.

        ``init="base"`` places the agents at the base state's occupancy (random types)."""
        from .params import PARAMETERS
        from .stochastic import simulate

        given = {"K": K, "t_max": t_max, "replicates": replicates, "init": init}
        if rho is not None:
            given["rho"] = rho
        PARAMETERS.select(*given).check(given)
        base_u = self.base_state(rho).u if init == "base" and rho is not None else None
        return simulate(self.graph, self.tau, self.kappa, K, rho, t_max, replicates, seed,
                        init=init, base_u=base_u, parameters=self.parameters, **kwargs)

    def compare(self, ensemble: PatchesEnsemble, lower: float | None = None,
                upper: float | None = None) -> xr.Dataset:
        """Fig. 4 on this graph: per replicate, ``<|zeta|>(t)`` of the run, of the linear theory
        (eq. P3) and of the mean field (eq. P1) from the run's own start, and the growth rate
        fitted to each over the same window (by default from 5 times the start to 2% of
        saturation, ``1 - rho``, as for the ring)."""
        import xarray as xr

        from .meanfield import fit_growth_rate

        t = ensemble.t
        z_sim = ensemble.zeta_abs_mean.values
        z_lin = np.empty_like(z_sim)
        z_mf = np.empty_like(z_sim)
        for n, rep in enumerate(ensemble.data["replicate"].values):
            alpha0, beta0 = ensemble.densities(int(rep))
            z_lin[n] = self.linear_prediction(alpha0, beta0, t).zeta_abs_mean
            z_mf[n] = self.mean_field(alpha0, beta0, float(t[-1]), t_eval=t).zeta_abs_mean
        hi = 0.02 * (1.0 - ensemble.rho) if upper is None else upper

        def fits(curves: np.ndarray) -> np.ndarray:
            return np.array([fit_growth_rate(t, c, 5 * z[0] if lower is None else lower, hi)
                             for z, c in zip(z_sim, curves)])

        ds = xr.Dataset({"zeta_sim": (("replicate", "t"), z_sim),
                         "zeta_linear": (("replicate", "t"), z_lin),
                         "zeta_meanfield": (("replicate", "t"), z_mf),
                         "fit_sim": ("replicate", fits(z_sim)),
                         "fit_linear": ("replicate", fits(z_lin)),
                         "fit_meanfield": ("replicate", fits(z_mf))},
                        coords={"replicate": ensemble.data["replicate"].values, "t": t},
                        attrs=dict(ensemble.data.attrs))
        ds.attrs["fastest_rate"] = self.rates(ensemble.rho, n_modes=2).fastest_rate
        return ds
