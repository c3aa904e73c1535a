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

from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import rules as _rules
from ..errors import SchellingError
from ..validation import check_meanfield, check_wellmixed

if TYPE_CHECKING:
    from .jamming import JammingPoint
    from .meanfield import Trajectory
    from .unjamming import UnjammingResult


@dataclass(frozen=True)
class StateSpace:
    """The patch states (a, b, v) with a + b + v = K, as parallel integer arrays."""

    K: int
    a: np.ndarray = field(repr=False)
    b: np.ndarray = field(repr=False)
    v: np.ndarray = field(repr=False)
    index: np.ndarray = field(repr=False)  # index[a, b] -> state number, -1 if a + b > K

    @classmethod
    def of(cls, K: int) -> StateSpace:
        pairs = [(a, b) for a in range(K + 1) for b in range(K + 1 - a)]
        a = np.array([p[0] for p in pairs], dtype=np.int64)
        b = np.array([p[1] for p in pairs], dtype=np.int64)
        v = K - a - b
        index = -np.ones((K + 1, K + 1), dtype=np.int64)
        index[a, b] = np.arange(len(pairs))
        for arr in (a, b, v, index):
            arr.setflags(write=False)
        return cls(K=K, a=a, b=b, v=v, index=index)

    def __len__(self) -> int:
        return len(self.a)

    def of_counts(self, a: int, b: int) -> int:
        """The state number of a patch with ``a`` A agents and ``b`` B agents."""
        if a < 0 or b < 0 or a + b > self.K:
            raise SchellingError(f"no patch state with a={a}, b={b} for K={self.K}")
        return int(self.index[a, b])


@dataclass(frozen=True)
class WellMixed:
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

    K: int
    T: int | None = None
    rule: _rules.Rule | None = None
    phi: float = _rules.DEFAULT_PHI

    def __post_init__(self) -> None:
        if isinstance(self.K, bool) or not isinstance(self.K, int | np.integer):
            raise SchellingError(f"K must be an integer; got K={self.K!r}")
        if self.K < 2:
            raise SchellingError(f"K (residences per patch) must be at least 2; got K={self.K}")
        object.__setattr__(self, "K", int(self.K))
        check_wellmixed(self.K)
        if self.rule is None:
            self._threshold_from_T()
        else:
            if self.T is not None and self.rule != _rules.threshold(self.T):
                raise SchellingError(f"give T or rule, not both (T={self.T} is "
                                     f"rules.threshold({self.T}); got rule={self.rule})")
            if not isinstance(self.rule, _rules.Rule):
                raise SchellingError(f"rule must be a move rule of schelling.rules, e.g. "
                                     f"rules.threshold(3); got rule={self.rule!r}")
            self.rule.patch_tables(self.K)  # the rule must fit K
            T = self.rule.T_A if self._is_paper_rule(self.rule) else None
            object.__setattr__(self, "T", T)
        object.__setattr__(self, "phi", _rules.check_phi(self.phi))

    def _threshold_from_T(self) -> None:
        value = self.T
        if value is None:
            raise SchellingError("give T (the tolerance threshold, e.g. WellMixed(K=9, T=3)) or "
                                 "a move rule (WellMixed(K=9, rule=rules.threshold(3)))")
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise SchellingError(f"T must be an integer; got T={value!r}")
        if not 1 <= value <= self.K - 1:
            raise SchellingError(
                f"T must be between 1 and K-1 = {self.K - 1}; got T={value} for K={self.K}"
            )
        object.__setattr__(self, "T", int(value))
        object.__setattr__(self, "rule", _rules.threshold(int(value)))

    @staticmethod
    def _is_paper_rule(rule: _rules.Rule) -> bool:
        return isinstance(rule, _rules.Threshold) and rule.symmetric and rule.strict

    # ---- the state space -------------------------------------------------------
    @cached_property
    def states(self) -> StateSpace:
        """The (K+1)(K+2)/2 patch states (a, b, v)."""
        return StateSpace.of(self.K)

    @property
    def n_states(self) -> int:
        return len(self.states)

    @property
    def parameters(self) -> dict[str, Any]:
        """K, T (None unless the rule is the paper's threshold rule), the rule, phi."""
        return {"K": self.K, "T": self.T, "rule": self.rule.describe(), "phi": self.phi}

    @property
    def rule_provenance(self) -> dict[str, Any]:
        """What a result records of the rule and the city's make-up (rebuild the model with
        ``WellMixed(K, rule=rules.from_dict(rule), phi=phi)``)."""
        return {"rule": self.rule.describe(), "phi": self.phi}

    @property
    def label(self) -> str:
        """``K=9, T=3`` for the paper's model, else K, the rule and phi."""
        text = f"K={self.K}, T={self.T}" if self.T is not None else f"K={self.K}, {self.rule}"
        return text if self.phi == _rules.DEFAULT_PHI else f"{text}, phi={self.phi:g}"

    @cached_property
    def tables(self) -> _rules.PatchTables:
        """The rule's acceptance tables over the patch states (:meth:`rules.Rule.patch_tables`)."""
        return self.rule.patch_tables(self.K)

    @property
    def symmetric(self) -> bool:
        """A/B symmetric: the rule treats both types alike and the groups are equal."""
        return self.rule.symmetric and self.phi == _rules.DEFAULT_PHI

    @cached_property
    def accepts_A(self) -> np.ndarray:
        """The destination factor for an A agent per state (Theta(T - b) for the paper's rule;
        0 where the patch has no vacancy)."""
        return np.asarray(self.tables.destination[0])

    @cached_property
    def accepts_B(self) -> np.ndarray:
        """The destination factor for a B agent per state (Theta(T - a) for the paper's rule)."""
        return np.asarray(self.tables.destination[1])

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
