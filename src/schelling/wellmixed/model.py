"""Model A of Rogers & McKane (2012), section II: a city of well-mixed patches.

``N`` patches of ``K`` residences; a fraction ``rho`` of all residences is vacant,
a fraction ``phi`` of the agents is of type A (the paper: 1/2), the rest of type B.
One step draws two residences uniformly and independently from the whole city; if
the first holds an agent and the second is vacant, the agent moves there with the
probability the *move rule* gives (:mod:`schelling.rules`). The paper's rule, the
default: iff the destination patch holds strictly fewer than ``T`` agents of the other
type. One unit of time is ``N`` steps.

The state of the city is ``F[a, b, v]``, the fraction of patches holding ``a``
A agents, ``b`` B agents and ``v`` vacancies (``a + b + v = K``). States are
stored as a flat vector, in the order of :attr:`WellMixed.states`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..validation import check_meanfield
from .definition import StateSpace, WellMixedParams

if TYPE_CHECKING:
    from .jamming import JammingPoint
    from .meanfield import Trajectory
    from .unjamming import UnjammingResult


__all__ = ["StateSpace", "WellMixed"]


@dataclass(frozen=True)
class WellMixed(WellMixedParams):
    """Model A: ``K`` residences per patch, a move rule, a fraction ``phi`` of A agents.

    ``WellMixed(K, T)`` is the paper's model: an agent moves into a patch only if that
    patch holds strictly fewer than ``T`` agents of the other type (``Theta(T - b')`` with
    ``Theta(0) = 0``), the groups equal. ``WellMixed(K, rule=...)`` takes any rule of
    :mod:`schelling.rules` instead (``WellMixed(9, 3)`` is ``WellMixed(9,
    rule=rules.threshold(3))``, equal and interchangeable), ``phi`` the fraction of agents
    that are A.

    >>> model = WellMixed(K=9, T=3)
    >>> model.n_states
    55
    >>> from schelling import rules
    >>> WellMixed(K=9, rule=rules.threshold(3, T_B=4), phi=0.4).T is None
    True
    """

    # ---- initial states ----------------------------------------------------------
    def well_mixed_state(self, rho: float) -> np.ndarray:
        """The multinomial state ``K!/(a! b! v!) p_A^a p_B^b rho^v``, ``p_A = phi (1-rho)``.

        The N -> infinity limit of a random city (docs/conventions.md, "Initial city").
        """
        from .meanfield import well_mixed_state

        return well_mixed_state(self, rho)

    def segregated_state(self, rho: float) -> np.ndarray:
        """A segregated state: every patch holds one type of agent plus vacancies."""
        from .meanfield import segregated_state

        return segregated_state(self, rho)

    # ---- mean-field theory (eq. 2) ---------------------------------------------------
    def mean_field(self, rho: float, **kwargs: Any) -> Trajectory:
        """Integrate the master equation (eq. 2); see :func:`.meanfield.integrate`."""
        from .meanfield import integrate

        check_meanfield(self.K, kwargs.get("t_max"), kwargs.get("dt"))
        return integrate(self, rho, **kwargs)

    def jamming_point(self, **kwargs: Any) -> JammingPoint:
        """The jamming point rho_c; see :func:`schelling.wellmixed.jamming.jamming_point`."""
        from .jamming import jamming_point

        return jamming_point(self, **kwargs)

    # ---- stochastic simulation --------------------------------------------------------
    def simulate(self, N: int, rho: float, t_max: float, **kwargs: Any) -> Any:
        """Exact stochastic simulation; see :func:`schelling.wellmixed.stochastic.simulate`."""
        from .stochastic import simulate

        return simulate(self, N=N, rho=rho, t_max=t_max, **kwargs)

    def unjamming(self, N: int, rho: float, t_max: float, replicates: int = 100,
                  seed: Any = None, **kwargs: Any) -> UnjammingResult:
        """Survival of the jammed state in finite cities (Kaplan-Meier S(t), P_unjam, median
        unjamming time, each city's own mean-field fate); see
        :func:`schelling.wellmixed.unjamming.unjamming`."""
        from .unjamming import unjamming

        return unjamming(self, N, rho, t_max, replicates, seed, **kwargs)

    def explore(self, **params: Any) -> Any:
        """The live explorer on this model in a notebook cell; ``params`` set its controls
        (N, rho, seed, ...). Needs ``pip install 'schelling[notebook]'``."""
        from .._hooks import explore  # the explorer registers itself there (no upward import)

        return explore(self, **params)
