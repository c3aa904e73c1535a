"""The lattice model: an L x L square lattice of sites, each vacant or holding one agent.

The paper (Rogers & McKane 2012, Fig. 1, grey squares) compares Model A with "a lattice based
version of the model" whose rules it does not spell out; our conventions page
(docs/conventions.md, "Lattice rules") fixes them.

A lattice takes any move rule of :mod:`schelling.rules` (``Lattice(L, rule=rules.threshold(3,
T_B=4))``, ``rules.push(...)``, ``rules.logit(...)``...) and a fraction ``phi`` of its agents of
type A (a parameter of the city; default 1/2). An agent of type c moves from its site (the
*origin*) to a vacancy (the *destination*) with the probability the rule gives for the
compositions ``(like, unlike)`` of the origin's neighbours and of the destination's neighbours
*after* the move (the mover's old site is then vacant, so it is not its own neighbour there).
Three rules keep their names, as presets:

``"twin"`` (the default; ``rules.twin(T)`` = ``rules.threshold(T)``)
    Model A's twin with K = 9 (docs/conventions.md, "Lattice rules"): an agent moves into a
    vacancy iff **strictly fewer than T agents of the other type** stand among its neighbours
    (the 8 Moore neighbours by default: the destination's 3x3 block is Model A's patch of
    K = 9). The rule does not look at agents of the mover's own type, so whether the mover
    stands next to the destination plays no part, and neither does its satisfaction where it
    stands.

``"gauvin"`` (``rules.gauvin(T)`` = ``rules.fraction_threshold(T)``)
    Gauvin, Vannimenus and Nadal (2009), as docs/conventions.md ("Lattice rules") fixes it: an
    agent, satisfied or not, moves to the vacancy iff there the **unlike share of its occupied
    neighbours is <= T**, T a fraction in [0, 1]; a site with no occupied neighbour counts as
    satisfying.

``"classic"`` (``rules.classic(wanted_share, wanted_count)``, run in sweeps)
    The rule of NetLogo's Segregation model and Mesa's Schelling example: an agent is *happy*
    when the share of like agents among its occupied neighbours is at least ``wanted_share``
    (NetLogo's ``similar-nearby >= %-similar-wanted * total-nearby / 100``, so an agent with no
    occupied neighbour is happy), or, with ``wanted_count`` (the ABMFrameworksComparison
    benchmark, Mesa's example of old), when its number of like neighbours is at least
    ``wanted_count``; an unhappy agent moves to an empty site drawn uniformly.

Schedules (``schedule=``): ``"pairs"`` (the default for every rule but the classic preset)
draws two sites uniformly and independently a step; if the first holds an agent and the second
is vacant, the move is made with the rule's probability. One unit of time = L*L steps.
``"sweep"`` (the classic preset's) activates every agent once a unit of time, in a fresh
uniformly random order; an activated agent that may leave (the rule's origin factor is not 0)
draws an empty site uniformly and moves there with the rule's probability.

Destinations (``destination=``, the gauvin preset only): ``"site"`` (the default) as above, the
agent drawn with a site and moving iff the site is a vacancy that satisfies it; ``"choose"``: a
step draws an agent uniformly, which moves to a vacancy drawn uniformly among those that satisfy
it (its old site counted as vacant), else stays; one unit of time is then N_agents steps, one
attempt per agent (Gauvin et al.'s Monte Carlo step; :mod:`._choose_kernels`).

Edges are periodic by default or free (``boundary="free"``: no wrap-around, sites at the edge
have fewer neighbours). The neighbourhood is Moore (the (2r+1)^2 - 1 sites within Chebyshev
distance r) or von Neumann (within Manhattan distance r), of radius r = ``radius``.

Site states are 0 (vacant), 1 (type A) and 2 (type B).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import rules as _rules
from ..errors import SchellingError
from .definition import (
    BOUNDARIES,
    DEFAULT_T,
    DEFAULT_WANTED_SHARE,
    NEIGHBOURHOODS,
    RULES,
    SCHEDULES,
    VACANT,
    A,
    B,
    Boundary,
    LatticeParams,
    Neighbourhood,
    Preset,
    Schedule,
    neighbourhood_offsets,
)
from .stochastic import LatticeEnsemble

if TYPE_CHECKING:
    from .stochastic import LatticeFinal, LatticeRun

__all__ = [
    "BOUNDARIES",
    "DEFAULT_T",
    "DEFAULT_WANTED_SHARE",
    "NEIGHBOURHOODS",
    "RULES",
    "SCHEDULES",
    "VACANT",
    "A",
    "B",
    "Boundary",
    "Lattice",
    "Neighbourhood",
    "Preset",
    "Schedule",
    "lattice_from_options",
    "neighbourhood_offsets",
]


@dataclass(frozen=True)
class Lattice(LatticeParams):
    """An L x L lattice city with a move rule (see the module docstring).

    Parameters
    ----------
    L:
        Side of the lattice (L*L sites); at least 2*radius + 1.
    T:
        The presets' threshold. ``"twin"``: the integer threshold, 1 <= T <= number of
        neighbours (8 for Moore, radius 1); an agent moves into a site only if fewer than T of
        its neighbours are of the other type. Default 3, the paper's Fig. 1. ``"gauvin"``: the
        tolerated unlike share, in [0, 1]; default 0.5. Not used by ``"classic"`` nor by a rule
        object (which carries its own thresholds).
    rule:
        A preset, ``"twin"`` (default), ``"gauvin"`` or ``"classic"``, or any rule of
        :mod:`schelling.rules` (or its :meth:`~schelling.rules.Rule.describe` dict).
    boundary:
        ``"periodic"`` (default) or ``"free"``.
    neighbourhood, radius:
        ``"moore"`` (default) or ``"von_neumann"``, of radius ``radius`` (default 1).
    wanted_share, wanted_count:
        ``"classic"`` only, at most one of them: the like share in [0, 1] (default 0.3) or the
        number of like neighbours an agent wants.
    phi:
        The fraction of the agents that are of type A (default 1/2: equal groups).
    schedule:
        ``"pairs"`` or ``"sweep"``; default ``"sweep"`` for the classic preset, ``"pairs"``
        otherwise.
    destination:
        The gauvin preset's reading of "a vacancy where it would be satisfied": ``"site"``
        (default; a step draws an agent and a site) or ``"choose"`` (a step draws an agent,
        which picks uniformly among the vacancies that satisfy it); see the module docstring.
    destination:
        The gauvin preset's reading of "a vacancy where it would be satisfied": ``"site"``
        (default; a step draws an agent and a site) or ``"choose"`` (a step draws an agent,
        which picks uniformly among the vacancies that satisfy it); see the module docstring.

    >>> Lattice(100).n_neighbours
    8
    >>> from schelling import rules
    >>> Lattice(100, rule=rules.threshold(3, T_B=4), phi=0.4).move_rule.T_B
    4
    """

    # ---- cities and simulation ----------------------------------------------------------
    def agent_counts(self, rho: float) -> tuple[int, int]:
        """(N_A, N_B) of a city of vacancy density rho: ``round((1-rho)/2 L^2)`` each for equal
        groups, else ``round(phi (1-rho) L^2)`` and ``round((1-phi)(1-rho) L^2)``."""
        from .stochastic import agent_counts

        return agent_counts(self, rho)

    def random_city(self, rho: float, seed: Any = None) -> np.ndarray:
        """A random initial city (L x L int8 grid); see :func:`.stochastic.random_city`."""
        from .stochastic import random_city

        return random_city(self, rho, seed=seed)

    def run(self) -> LatticeRun:
        """An engine for runs of this lattice, advanced in chunks; see
        :class:`schelling.lattice.stochastic.LatticeRun`."""
        from .stochastic import LatticeRun

        return LatticeRun(self)

    def simulate(self, rho: float, t_max: float, **kwargs: Any) -> LatticeEnsemble:
        """Stochastic simulation; see :func:`schelling.lattice.stochastic.simulate`."""
        from .stochastic import simulate

        return simulate(self, rho, t_max, **kwargs)

    def simulate_final(self, rho: float, t_max: float, **kwargs: Any) -> LatticeFinal:
        """:meth:`simulate` keeping only the end of the runs (no Dataset); see
        :func:`schelling.lattice.stochastic.simulate_final`."""
        from .stochastic import simulate_final

        return simulate_final(self, rho, t_max, **kwargs)

    def explore(self, **params: Any) -> Any:
        """The live explorer on this model in a notebook cell; ``params`` set its controls
        (rho, seed, ...). Needs ``pip install 'schelling[notebook]'``."""
        from .._hooks import explore  # the explorer registers itself there (no upward import)

        return explore(self, **params)


LatticeEnsemble.model_class = Lattice  # ens.lattice is a Lattice, with its methods


def lattice_from_options(L: int, *, rule: str = "twin", T: float | None = None,
                         T_A: int | None = None, T_B: int | None = None,
                         share: float | None = None, share_B: float | None = None,
                         strict: bool | None = None, temperature: float | None = None,
                         compare: str | None = None, push: bool = False,
                         phi: float | None = None, **geometry: Any) -> Lattice:
    """A lattice from the flat options of the command line and of sweep files.

    Without rule options (``T_A``, ``T_B``, ``share``, ``share_B``, ``strict``,
    ``temperature``, ``compare``, ``push``) it is the
    preset ``rule`` with its ``T`` (and ``wanted_share`` / ``wanted_count`` for classic, in
    ``geometry`` with ``boundary``, ``neighbourhood``, ``radius``, ``schedule``). With them, the
    rule is :func:`schelling.rules.from_options` of them, the twin's ``T`` read as the count
    threshold and the gauvin preset's as the share (``rule="gauvin", T=0.4, push=True`` is
    ``rules.push(rules.gauvin(0.4))``). ``phi`` is the city's, for any rule.
    """
    phi_kw = {} if phi is None else {"phi": phi}
    options = {"T_A": T_A, "T_B": T_B, "share": share, "share_B": share_B, "strict": strict,
               "temperature": temperature, "compare": compare}
    given = [k for k, v in options.items() if v is not None] + (["push"] if push else [])
    if not given:
        if T is not None and rule == "twin" and float(T).is_integer():
            T = int(T)
        return Lattice(L, T=T, rule=rule, **geometry, **phi_kw)  # type: ignore[arg-type]
    if rule == "classic":
        raise SchellingError(f"the classic preset takes wanted_share or wanted_count, not "
                             f"{', '.join(given)} (those build a rule of the twin's kind: leave "
                             f"out rule=classic)")
    if rule not in ("twin", "gauvin"):
        raise SchellingError(f"rule must be one of {', '.join(RULES)}; got rule={rule!r}")
    if rule == "gauvin":
        if share is not None and T is not None:
            raise SchellingError("the gauvin preset's T is its share: give T or share, not both")
        if share is None:
            share = DEFAULT_T["gauvin"] if T is None else T
        T = None
    elif T is not None:
        if not float(T).is_integer():
            raise SchellingError(f"T is a number of neighbours, an integer; got T={T}")
        T = int(T)
    move_rule = _rules.from_options(T=T, T_A=T_A, T_B=T_B, share=share,  # type: ignore[arg-type]
                                    share_B=share_B, strict=strict, temperature=temperature,
                                    compare=compare, push=push)
    for name in ("wanted_share", "wanted_count"):
        if geometry.get(name) is not None:
            raise SchellingError(f"{name} belongs to rule='classic'")
    geometry = {k: v for k, v in geometry.items() if k not in ("wanted_share", "wanted_count")}
    return Lattice(L, rule=move_rule, **geometry, **phi_kw)
