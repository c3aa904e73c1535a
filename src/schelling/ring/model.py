"""Model B of Rogers & McKane (2012), section III: a ring of large patches.

``N`` patches on a ring (a 1-D torus), ``K`` residences each. Agents move only to
the two neighbouring patches, and the hard threshold of Model A is smoothed to
``Theta_kappa(x) = (1 + tanh(2x/kappa))/2``.

One step (docs/conventions.md, "Model B"): draw a residence uniformly from all ``N*K``; if it
holds an agent in patch ``i``, pick one of the two neighbours ``j`` of ``i`` with
probability 1/2 each and a residence in ``j`` uniformly; if that is vacant an A
agent moves with probability ``Theta_kappa(tau - b_j/K)``, a B agent with
``Theta_kappa(tau - a_j/K)``. **The destination's counts decide.** One unit of
time is ``N*K`` steps. In the limit ``K -> infinity`` the densities
``alpha = a/K``, ``beta = b/K``, ``gamma = v/K`` obey the paper's eq. (5) with the
neighbour-average Laplacian ``Delta u_i = (u_{i+1} + u_{i-1})/2 - u_i``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .definition import MAX_KAPPA, RingParams
from .stochastic import RingEnsemble

if TYPE_CHECKING:
    import xarray as xr

    from ..seeds import SeedLike
    from .linear import Linearisation, ModeRates
    from .meanfield import RingTrajectory

__all__ = ["MAX_KAPPA", "Ring"]


@dataclass(frozen=True)
class Ring(RingParams):
    """Model B: ``N`` patches on a ring, threshold ``tau = T/K``, smoothing ``kappa``.

    Validated when made: ``N >= 3`` (with two patches both neighbours would be the
    same patch), ``0 < tau < 1``, ``kappa > 0``.

    >>> ring = Ring(N=10, tau=0.45, kappa=0.1)
    >>> round(ring.growth_rates(rho=0.1).max_rate, 12)
    0.8
    """

    # ---- states -------------------------------------------------------------------
    def homogeneous_state(self, rho: float) -> tuple[np.ndarray, np.ndarray]:
        """alpha_i = beta_i = (1 - rho)/2 for all i: the homogeneous fixed point of eq. (5)."""
        from .meanfield import homogeneous_state

        return homogeneous_state(self, rho)

    def alternating_state(self, rho: float, epsilon: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
        """The paper's alternating perturbation: alpha_i = s + eps(-1)^i, beta_i = s - eps(-1)^i."""
        from .meanfield import alternating_state

        return alternating_state(self, rho, epsilon)

    def random_city(self, K: int, rho: float, seed: SeedLike = None
                    ) -> tuple[np.ndarray, np.ndarray]:
        """Counts (a, b) of a random city (multivariate hypergeometric over patches)."""
        from ..seeds import replicate_rng, resolve_seed
        from .stochastic import random_city

        return random_city(self, K, rho, replicate_rng(resolve_seed(seed), 0))

    # ---- mean field (eq. 5) ----------------------------------------------------------
    def rhs(self, alpha: np.ndarray, beta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The right-hand side of eq. (5)."""
        from .meanfield import rhs

        return rhs(self, alpha, beta)

    def mean_field(self, alpha0: Any, beta0: Any, t_max: float, **kwargs: Any) -> RingTrajectory:
        """Integrate eq. (5); see :func:`schelling.ring.meanfield.integrate`."""
        from .meanfield import integrate

        return integrate(self, alpha0, beta0, t_max, **kwargs)

    # ---- linear theory (eq. 6) ---------------------------------------------------------
    def linearisation(self, rho: float) -> Linearisation:
        """Eq. (5) generalised: the diffusion coefficients of gamma and zeta (any rho)."""
        from .linear import linearisation

        return linearisation(rho, self.tau, self.kappa)

    def growth_rates(self, rho: float) -> ModeRates:
        """The growth rate of every Fourier mode of zeta and of the vacancies."""
        from .linear import growth_rates

        return growth_rates(self, rho)

    def linear_prediction(self, alpha0: Any, beta0: Any, t: Any) -> np.ndarray:
        """<|zeta|>(t) of the linearised dynamics from the given initial densities."""
        from .linear import linear_prediction

        return linear_prediction(self, alpha0, beta0, t).zeta_abs_mean

    def stability_diagram(self, **kwargs: Any) -> xr.Dataset:
        """The largest growth rate over (rho, tau) at this ring's kappa (and N)."""
        from .linear import stability_diagram

        return stability_diagram(self.kappa, N=self.N, **kwargs)

    # ---- stochastic simulation ------------------------------------------------------------
    def simulate(self, K: int, rho: float | None = None, t_max: float = 16.0,
                 replicates: int = 1, seed: SeedLike = None, **kwargs: Any) -> RingEnsemble:
        """Exact rejection-free simulation; see :func:`schelling.ring.stochastic.simulate`."""
        from .stochastic import simulate

        return simulate(self, K, rho, t_max, replicates, seed, **kwargs)

    def explore(self, **params: Any) -> Any:
        """The live explorer on this model in a notebook cell; ``params`` set its controls
        (K, rho, t_max, seed, ...). Needs ``pip install 'schelling[notebook]'``."""
        from .._hooks import explore  # the explorer registers itself there (no upward import)

        return explore(self, **params)


RingEnsemble.model_class = Ring  # ens.ring is a Ring, with its methods
