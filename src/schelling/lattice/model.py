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

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from .. import rules as _rules
from ..errors import SchellingError
from ..validation import check_lattice

if TYPE_CHECKING:
    from ._tables import KernelTables
    from .stochastic import LatticeEnsemble, LatticeRun

Preset = Literal["twin", "gauvin", "classic"]
Boundary = Literal["periodic", "free"]
Neighbourhood = Literal["moore", "von_neumann"]
Schedule = Literal["pairs", "sweep"]
Destination = Literal["site", "choose"]

RULES: tuple[str, ...] = ("twin", "gauvin", "classic")
BOUNDARIES: tuple[str, ...] = ("periodic", "free")
NEIGHBOURHOODS: tuple[str, ...] = ("moore", "von_neumann")
SCHEDULES: tuple[str, ...] = ("pairs", "sweep")
DESTINATIONS: tuple[str, ...] = ("site", "choose")

#: The default threshold of each preset that takes one.
DEFAULT_T: dict[str, float] = {"twin": 3, "gauvin": 0.5}
#: The classic rule's default wanted share (NetLogo's default %-similar-wanted = 30).
DEFAULT_WANTED_SHARE = 0.3

VACANT, A, B = 0, 1, 2


def _is_int(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, int | np.integer)


def _is_number(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, int | float | np.integer | np.floating)


def neighbourhood_offsets(neighbourhood: str, radius: int) -> tuple[np.ndarray, np.ndarray]:
    """The offsets (dy, dx) of the neighbours of a site, the site itself excluded.

    Moore: max(|dy|, |dx|) <= radius; von Neumann: |dy| + |dx| <= radius.
    """
    dys, dxs = [], []
    for dy in range(-radius, radius + 1):
        for dx in range(-radius, radius + 1):
            if dy == 0 and dx == 0:
                continue
            if neighbourhood == "von_neumann" and abs(dy) + abs(dx) > radius:
                continue
            dys.append(dy)
            dxs.append(dx)
    return np.array(dys, dtype=np.int64), np.array(dxs, dtype=np.int64)


@dataclass(frozen=True)
class Lattice:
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

    >>> Lattice(100).n_neighbours
    8
    >>> from schelling import rules
    >>> Lattice(100, rule=rules.threshold(3, T_B=4), phi=0.4).move_rule.T_B
    4
    """

    L: int
    T: float | int | None = None
    rule: Preset | _rules.Rule = "twin"
    boundary: Boundary = "periodic"
    neighbourhood: Neighbourhood = "moore"
    radius: int = 1
    wanted_share: float | None = None
    wanted_count: int | None = None
    phi: float = _rules.DEFAULT_PHI
    schedule: Schedule | None = None
    destination: Destination = "site"

    def __post_init__(self) -> None:
        rule = self.rule
        if isinstance(rule, Mapping):
            rule = _rules.from_dict(rule)
            object.__setattr__(self, "rule", rule)
        if not isinstance(rule, _rules.Rule) and rule not in RULES:
            raise SchellingError(f"rule must be one of {', '.join(RULES)} or a rule of "
                                 f"schelling.rules (e.g. rules.threshold(3)); got rule={rule!r}")
        if self.boundary not in BOUNDARIES:
            raise SchellingError(
                f"boundary must be 'periodic' or 'free'; got boundary={self.boundary!r}"
            )
        if self.neighbourhood not in NEIGHBOURHOODS:
            raise SchellingError(
                "neighbourhood must be 'moore' or 'von_neumann'; "
                f"got neighbourhood={self.neighbourhood!r}"
            )
        if not _is_int(self.radius) or self.radius < 1:
            raise SchellingError(f"radius must be a positive integer; got radius={self.radius!r}")
        object.__setattr__(self, "radius", int(self.radius))
        n = self.n_neighbours
        if n > 255:
            raise SchellingError(
                f"radius={self.radius} gives {n} neighbours; at most 255 are supported"
            )
        if not _is_int(self.L):
            raise SchellingError(f"L must be an integer; got L={self.L!r}")
        if self.L < 2 * self.radius + 1:
            raise SchellingError(
                f"L must be at least {2 * self.radius + 1} (2*radius + 1) for a "
                f"{self.neighbourhood} neighbourhood of radius {self.radius}, else a site would "
                f"be its own neighbour; got L={self.L}"
            )
        object.__setattr__(self, "L", int(self.L))
        if self.n_sites >= 2**31:
            raise SchellingError(f"L={self.L} is too large: the engine numbers sites in 32 bits "
                                 f"(L at most 46340)")
        check_lattice(self.L)
        if isinstance(rule, _rules.Rule):
            self._validate_rule_object()
        else:
            self._validate_thresholds(n)
        object.__setattr__(self, "phi", _rules.check_phi(self.phi))
        schedule = self.schedule
        if schedule is None:
            schedule = "sweep" if rule == "classic" else "pairs"
        if schedule not in SCHEDULES:
            raise SchellingError(f"schedule must be 'pairs' or 'sweep'; got schedule={schedule!r}")
        object.__setattr__(self, "schedule", schedule)
        if self.destination not in DESTINATIONS:
            raise SchellingError(f"destination must be 'site' or 'choose'; "
                                 f"got destination={self.destination!r}")
        if self.destination == "choose" and (rule != "gauvin" or schedule != "pairs"):
            raise SchellingError("destination='choose' is a reading of the gauvin preset: it "
                                 "takes rule='gauvin' (and its schedule, 'pairs')")
        self.tables  # noqa: B018  (the rule must fit this neighbourhood: fail now, not later)

    def _validate_rule_object(self) -> None:
        for name in ("T", "wanted_share", "wanted_count"):
            if getattr(self, name) is not None:
                raise SchellingError(
                    f"{name} is a parameter of the presets ('twin', 'gauvin', 'classic'); a rule "
                    f"object carries its own thresholds (got {name}={getattr(self, name)!r} with "
                    f"rule={self.rule})"
                )

    def _validate_thresholds(self, n: int) -> None:
        rule = self.rule
        if rule in ("twin", "gauvin"):
            for name in ("wanted_share", "wanted_count"):
                if getattr(self, name) is not None:
                    raise SchellingError(
                        f"{name} belongs to rule='classic'; rule={rule!r} takes T instead"
                    )
            T = DEFAULT_T[rule] if self.T is None else self.T
            if rule == "twin":
                if not _is_int(T) and not (_is_number(T) and float(T).is_integer()):
                    raise SchellingError(
                        f"for rule='twin' T is a number of neighbours, an integer; got T={T!r}"
                    )
                T = int(T)
                if not 1 <= T <= n:
                    raise SchellingError(
                        f"for rule='twin' T must be between 1 and the number of neighbours {n}; "
                        f"got T={T}"
                    )
            else:
                if not _is_number(T) or not 0.0 <= float(T) <= 1.0:
                    raise SchellingError(
                        "for rule='gauvin' T is the tolerated share of unlike neighbours, "
                        f"a fraction between 0 and 1; got T={T!r}"
                    )
                T = float(T)
            object.__setattr__(self, "T", T)
            return
        # classic
        if self.T is not None:
            raise SchellingError(
                "rule='classic' takes wanted_share or wanted_count, not T; "
                f"got T={self.T!r}"
            )
        share, count = self.wanted_share, self.wanted_count
        if share is not None and count is not None:
            raise SchellingError(
                "give rule='classic' either wanted_share or wanted_count, not both"
            )
        if count is not None:
            if not _is_int(count) or not 0 <= count <= n:
                raise SchellingError(
                    f"wanted_count must be an integer between 0 and the number of neighbours {n};"
                    f" got wanted_count={count!r}"
                )
            object.__setattr__(self, "wanted_count", int(count))
            return
        share = DEFAULT_WANTED_SHARE if share is None else share
        if not _is_number(share) or not math.isfinite(float(share)) or not 0 <= share <= 1:
            raise SchellingError(
                f"wanted_share must be a fraction between 0 and 1; got wanted_share={share!r}"
            )
        object.__setattr__(self, "wanted_share", float(share))

    # ---- geometry --------------------------------------------------------------------
    @cached_property
    def offsets(self) -> tuple[np.ndarray, np.ndarray]:
        """Neighbour offsets (dy, dx), read-only int64 arrays."""
        dy, dx = neighbourhood_offsets(self.neighbourhood, self.radius)
        dy.setflags(write=False)
        dx.setflags(write=False)
        return dy, dx

    @property
    def n_neighbours(self) -> int:
        """Neighbours of a site away from free edges (8 for Moore of radius 1)."""
        r = self.radius
        if self.neighbourhood == "moore":
            return (2 * r + 1) ** 2 - 1
        return 2 * r * (r + 1)

    @property
    def n_sites(self) -> int:
        return self.L * self.L

    @property
    def periodic(self) -> bool:
        return self.boundary == "periodic"

    @property
    def scheme(self) -> str:
        """The schedule: ``"pairs"`` (two uniform sites a step) or ``"sweep"`` (every agent
        activated once a unit of time)."""
        return str(self.schedule)

    # ---- the rule ------------------------------------------------------------------------
    @property
    def preset(self) -> str | None:
        """The preset's name (``"twin"``, ``"gauvin"``, ``"classic"``), None for a rule object."""
        return self.rule if isinstance(self.rule, str) else None

    @cached_property
    def move_rule(self) -> _rules.Rule:
        """The rule as a :class:`schelling.rules.Rule` (a preset's named rule)."""
        if isinstance(self.rule, _rules.Rule):
            return self.rule
        if self.rule == "twin":
            return _rules.twin(int(self.T))  # type: ignore[arg-type]
        if self.rule == "gauvin":
            return _rules.gauvin(float(self.T))  # type: ignore[arg-type]
        return _rules.classic(self.wanted_share if self.wanted_count is None else None,
                              self.wanted_count)

    @cached_property
    def tables(self) -> KernelTables:
        """What the engine reads: the rule's tables over the states of a site (cached)."""
        from ._tables import kernel_tables

        return kernel_tables(self.move_rule, self.n_neighbours)

    @property
    def uses_like(self) -> bool:
        """Does the rule look at the destination's like neighbours (so a mover standing next to
        its destination, which is not its own neighbour there, matters)?"""
        return self.tables.uses_like

    @cached_property
    def contentment_table(self) -> np.ndarray:
        """``H[c, like, unlike]`` (uint8, shape (2, n+1, n+1), c = 0 for A, 1 for B): is an agent
        of type c content where it stands with ``like`` like and ``unlike`` unlike neighbours?

        The rule's own test (:meth:`schelling.rules.Rule.contentment`): twin ``unlike < T``;
        gauvin no occupied neighbour or ``unlike <= T (like + unlike)``; classic ``like >=
        wanted_share (like + unlike)`` or ``like >= wanted_count``. All ones for a rule without
        a test of its own (``always``, ``tabulated``: nobody is counted unhappy). The
        ``unhappy`` observable counts the agents for whom it fails.
        """
        return self.tables.content

    @property
    def happy_table(self) -> np.ndarray:
        """Type A's :attr:`contentment_table` (both types' for a symmetric rule)."""
        return self.contentment_table[0]

    @property
    def has_contentment(self) -> bool:
        """Does the rule have a test of contentment (else ``unhappy`` is not recorded)?"""
        return self.tables.has_contentment

    def is_happy(self, like: int, unlike: int, c: int | str = "A") -> bool:
        """The rule's test for one agent of type ``c`` with ``like`` like and ``unlike`` unlike
        neighbours."""
        k = {"A": 0, "B": 1, 0: 0, 1: 1}.get(c.upper() if isinstance(c, str) else c)
        if k is None:
            raise SchellingError(f"an agent type is 'A' (0) or 'B' (1); got {c!r}")
        return bool(self.contentment_table[k, like, unlike])

    @property
    def rule_label(self) -> str:
        """A short text: ``twin (T=3)``, ``classic (wanted_count=3)``, or the rule object."""
        if self.rule == "classic":
            want = (f"wanted_count={self.wanted_count}" if self.wanted_count is not None
                    else f"wanted_share={self.wanted_share:g}")
            text = f"classic ({want})"
        elif isinstance(self.rule, str):
            text = f"{self.rule} (T={self.T:g})"
            if self.destination != "site":
                text = f"{self.rule} (T={self.T:g}, destination={self.destination})"
        else:
            text = str(self.rule)
        return text if self.phi == _rules.DEFAULT_PHI else f"{text}, phi={self.phi:g}"

    @property
    def parameters(self) -> dict[str, Any]:
        """The constructor arguments, as resolved (defaults filled in; a rule object as its
        description): ``Lattice(**parameters)`` rebuilds the lattice."""
        return {
            "L": self.L,
            "T": self.T,
            "rule": self.rule if isinstance(self.rule, str) else self.rule.describe(),
            "boundary": self.boundary,
            "neighbourhood": self.neighbourhood,
            "radius": self.radius,
            "wanted_share": self.wanted_share,
            "wanted_count": self.wanted_count,
            "phi": self.phi,
            "schedule": self.schedule,
            "destination": self.destination,
        }

    @property
    def rule_provenance(self) -> dict[str, Any]:
        """What a result records of the rule and the city's make-up: the rule's description
        (``rules.from_dict`` rebuilds it; a preset's named rule too) and phi."""
        return {"rule": self.move_rule.describe(), "phi": self.phi}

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
