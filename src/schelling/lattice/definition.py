"""The lattice model's parameters as a plain object: the side, the rule (a preset or any rule
of :mod:`schelling.rules`), the boundary, the neighbourhood and the schedule, with what
follows from them (the neighbour offsets, the rule's kernel tables).

The engines (:mod:`.stochastic`, :mod:`.observables`, ...) take a :class:`LatticeParams`; the
facade :class:`schelling.lattice.Lattice` is one, with the methods that call them
(docs/conventions.md, "Lattice rules").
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
from . import params as _params
from .params import (  # noqa: F401 (the presets' names and defaults, declared once)
    BOUNDARIES,
    DEFAULT_T,
    DEFAULT_WANTED_SHARE,
    NEIGHBOURHOODS,
    RULES,
    SCHEDULES,
)

if TYPE_CHECKING:
    from ._tables import KernelTables

Preset = Literal["twin", "gauvin", "classic"]
Boundary = Literal["periodic", "free"]
Neighbourhood = Literal["moore", "von_neumann"]
Schedule = Literal["pairs", "sweep"]
Destination = Literal["site", "choose"]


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
class LatticeParams:
    """An L x L lattice city with a move rule: the parameters the engines take. The facade
    :class:`schelling.lattice.Lattice` adds the methods that run them; its docstring describes
    each parameter."""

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
        declared = _params.PARAMS  # the declared choices, and the type of L
        declared["boundary"].check(self.boundary)
        declared["neighbourhood"].check(self.neighbourhood)
        if not _is_int(self.radius) or self.radius < 1:
            raise SchellingError(f"radius must be a positive integer; got radius={self.radius!r}")
        object.__setattr__(self, "radius", int(self.radius))
        n = self.n_neighbours
        if n > 255:
            raise SchellingError(
                f"radius={self.radius} gives {n} neighbours; at most 255 are supported"
            )
        declared["L"].coerce(self.L, strict=True)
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
        _params.PARAMS["destination"].check(self.destination)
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
