"""Model A's parameters as a plain object: K, the move rule, phi, and what follows from them
(the patch states (a, b, v), the rule's acceptance tables over them).

The engines (:mod:`.meanfield`, :mod:`.stochastic`, :mod:`.jamming`, ...) take a
:class:`WellMixedParams`; the facade :class:`schelling.wellmixed.WellMixed` is one, with the
methods that call them (Rogers & McKane 2012, section II; docs/conventions.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from .. import rules as _rules
from ..errors import SchellingError
from ..rule_options import RULE_OPTIONS
from ..validation import check_wellmixed
from . import params as _declared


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
class WellMixedParams:
    """Model A's parameters: ``K`` residences per patch, a move rule, a fraction ``phi`` of A
    agents (validated), with the state space and the rule's tables over it.

    ``WellMixedParams(K, T)`` is the paper's rule (``rules.threshold(T)``); ``rule=`` takes any
    rule of :mod:`schelling.rules`. The facade :class:`schelling.wellmixed.WellMixed` adds the
    methods that run the engines.
    """

    K: int
    T: int | None = None
    rule: _rules.Rule | None = None
    phi: float = _rules.DEFAULT_PHI

    def __post_init__(self) -> None:
        object.__setattr__(self, "K", _declared.PARAMS["K"].check(self.K, strict=True))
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
        value = RULE_OPTIONS["T"].coerce(value, strict=True)  # the declared type; its range:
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
