"""The move rules as objects: the contentment tests (criteria), the rules built on them, and
the constructors (:func:`threshold`, :func:`logit`, :func:`push`, ...); the module docstring
of :mod:`schelling.rules` says what each encodes."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ..errors import SchellingError
from ._common import (
    _EPS,
    COMPARES,
    DEFAULT_T,
    A,
    Compare,
    _check_limit,
    _composition,
    _count,
    _expit,
    _flag,
    _fraction,
    _type_index,
)

if TYPE_CHECKING:
    from .tables import PatchTables, SurroundingsTables

# ----------------------------------------------------------------------------------------
# contentment tests (what push asks at the origin; what the deterministic rules ask at the
# destination)
# ----------------------------------------------------------------------------------------
class Criterion:
    """A test of contentment: is an agent of type ``c`` content with ``(like, unlike)`` around?"""

    name: ClassVar[str] = ""

    def satisfied(self, c: int, like: int, unlike: int) -> bool:
        raise NotImplementedError

    @property
    def symmetric(self) -> bool:
        return True

    def check_size(self, limit_name: str, limit: int) -> None:
        """Raise if the test's counts do not fit a model whose counts run up to ``limit``."""

    def describe(self) -> dict[str, Any]:
        raise NotImplementedError


@dataclass(frozen=True)
class UnlikeCount(Criterion):
    """Content iff ``unlike < T`` (``unlike <= T`` when not strict), T per agent type."""

    T_A: int
    T_B: int
    strict: bool = True
    name: ClassVar[str] = "unlike_count"

    def __post_init__(self) -> None:
        object.__setattr__(self, "T_A", _count("T_A", self.T_A))
        object.__setattr__(self, "T_B", _count("T_B", self.T_B))
        object.__setattr__(self, "strict", _flag("strict", self.strict))

    def satisfied(self, c: int, like: int, unlike: int) -> bool:
        T = self.T_A if c == A else self.T_B
        return unlike < T if self.strict else unlike <= T

    @property
    def symmetric(self) -> bool:
        return self.T_A == self.T_B

    def check_size(self, limit_name: str, limit: int) -> None:
        _check_limit("T_A", self.T_A, limit_name, limit)
        _check_limit("T_B", self.T_B, limit_name, limit)

    def describe(self) -> dict[str, Any]:
        return {"criterion": self.name, "T_A": self.T_A, "T_B": self.T_B, "strict": self.strict}


@dataclass(frozen=True)
class UnlikeShare(Criterion):
    """Content iff no agent is around, or ``unlike <= share (like + unlike)`` (``<`` if strict)."""

    share_A: float
    share_B: float
    strict: bool = False
    name: ClassVar[str] = "unlike_share"

    def __post_init__(self) -> None:
        object.__setattr__(self, "share_A", _fraction("share_A", self.share_A))
        object.__setattr__(self, "share_B", _fraction("share_B", self.share_B))
        object.__setattr__(self, "strict", _flag("strict", self.strict))

    def satisfied(self, c: int, like: int, unlike: int) -> bool:
        occupied = like + unlike
        if occupied == 0:
            return True
        share = self.share_A if c == A else self.share_B
        if self.strict:
            return unlike < share * occupied - _EPS
        return unlike <= share * occupied + _EPS

    @property
    def symmetric(self) -> bool:
        return self.share_A == self.share_B

    def describe(self) -> dict[str, Any]:
        return {"criterion": self.name, "share_A": self.share_A, "share_B": self.share_B,
                "strict": self.strict}


@dataclass(frozen=True)
class LikeShare(Criterion):
    """Content iff ``like >= wanted_share (like + unlike)`` (NetLogo's Segregation model: an agent
    with no agent around is content)."""

    wanted_share: float
    name: ClassVar[str] = "like_share"

    def __post_init__(self) -> None:
        object.__setattr__(self, "wanted_share", _fraction("wanted_share", self.wanted_share))

    def satisfied(self, c: int, like: int, unlike: int) -> bool:
        return like >= self.wanted_share * (like + unlike) - _EPS

    def describe(self) -> dict[str, Any]:
        return {"criterion": self.name, "wanted_share": self.wanted_share}


@dataclass(frozen=True)
class LikeCount(Criterion):
    """Content iff ``like >= wanted_count`` (Mesa's old Schelling example)."""

    wanted_count: int
    name: ClassVar[str] = "like_count"

    def __post_init__(self) -> None:
        object.__setattr__(self, "wanted_count", _count("wanted_count", self.wanted_count))

    def satisfied(self, c: int, like: int, unlike: int) -> bool:
        return like >= self.wanted_count

    def check_size(self, limit_name: str, limit: int) -> None:
        _check_limit("wanted_count", self.wanted_count, limit_name, limit)

    def describe(self) -> dict[str, Any]:
        return {"criterion": self.name, "wanted_count": self.wanted_count}


_CRITERIA: dict[str, type[Criterion]] = {
    cls.name: cls for cls in (UnlikeCount, UnlikeShare, LikeShare, LikeCount)
}


# ----------------------------------------------------------------------------------------
# rules
# ----------------------------------------------------------------------------------------
class Rule:
    """The acceptance probability of a move; the base of every rule (see the module docstring).

    Subclasses define :meth:`destination_factor` (and :meth:`origin_factor`, default 1) when they
    factorise, or :meth:`acceptance` when they do not. The scalar methods are the definition;
    the tables are built from them, so the two agree to the last bit.
    """

    name: ClassVar[str] = ""

    # ---- the definition --------------------------------------------------------------
    @property
    def factorises(self) -> bool:
        """Is the probability origin_factor(origin) * destination_factor(destination)?"""
        return True

    @property
    def symmetric(self) -> bool:
        """Do A and B agents follow the same test?"""
        return True

    def origin_factor(self, c: int, like: int, unlike: int) -> float:
        """The origin's factor of a factorising rule (1: any agent may leave)."""
        return 1.0

    def destination_factor(self, c: int, like: int, unlike: int) -> float:
        """The destination's factor of a factorising rule."""
        raise NotImplementedError

    def acceptance(self, c: int | str, origin: Sequence[int], destination: Sequence[int]
                   ) -> float:
        """The probability that an agent of type ``c`` moves from a place whose surroundings
        are ``origin = (like, unlike)`` to one whose surroundings after the move are
        ``destination = (like', unlike')`` (the agent itself not counted at either end)."""
        c = _type_index(c)
        lo, uo = _composition("origin", origin)
        ld, ud = _composition("destination", destination)
        return self._pair(c, lo, uo, ld, ud)

    def _pair(self, c: int, lo: int, uo: int, ld: int, ud: int) -> float:
        return self.origin_factor(c, lo, uo) * self.destination_factor(c, ld, ud)

    def contentment(self) -> Criterion:
        """The test an agent applies where it stands under :func:`push` with this rule."""
        raise SchellingError(f"{self} has no contentment test of its own: give push(..., "
                             f"happy=...) one, e.g. happy=rules.threshold(3)")

    def check_size(self, limit_name: str, limit: int) -> None:
        """Raise if the rule does not fit a model whose thresholds run up to ``limit``."""

    def describe(self) -> dict[str, Any]:
        """A JSON-able description; :func:`from_dict` rebuilds the rule from it."""
        raise NotImplementedError

    def __str__(self) -> str:
        args = ", ".join(f"{k}={v}" for k, v in self.describe().items() if k != "rule")
        return f"{self.name}({args})"

    # ---- tables ---------------------------------------------------------------------------
    def neighbourhood_tables(self, n: int) -> SurroundingsTables:
        """The tables over the compositions of ``n`` neighbour sites (the lattice engine's)."""
        n = _count("n (the number of neighbours)", n)
        self.check_size("the number of neighbours", n)
        from .tables import _surroundings

        return _surroundings(self, n)

    def patch_tables(self, K: int) -> PatchTables:
        """The tables over the patch states of Model A with ``K`` residences per patch."""
        K = _count("K", K)
        if K < 2:
            raise SchellingError(f"K (residences per patch) must be at least 2; got K={K}")
        self.check_size("K", K)
        from .tables import _patch_tables

        return _patch_tables(self, K)


@dataclass(frozen=True)
class Threshold(Rule):
    """Accepted iff the destination holds fewer than T unlike agents (``unlike' < T``, or
    ``unlike' <= T`` when not strict); T_A for A movers, T_B for B movers."""

    T_A: int
    T_B: int
    strict: bool = True
    name: ClassVar[str] = "threshold"

    def __post_init__(self) -> None:
        object.__setattr__(self, "T_A", _count("T_A", self.T_A))
        object.__setattr__(self, "T_B", _count("T_B", self.T_B))
        object.__setattr__(self, "strict", _flag("strict", self.strict))

    @property
    def symmetric(self) -> bool:
        return self.T_A == self.T_B

    def contentment(self) -> Criterion:
        return UnlikeCount(self.T_A, self.T_B, self.strict)

    def destination_factor(self, c: int, like: int, unlike: int) -> float:
        T = self.T_A if c == A else self.T_B
        return 1.0 if (unlike < T if self.strict else unlike <= T) else 0.0

    def check_size(self, limit_name: str, limit: int) -> None:
        self.contentment().check_size(limit_name, limit)

    def describe(self) -> dict[str, Any]:
        return {"rule": self.name, "T_A": self.T_A, "T_B": self.T_B, "strict": self.strict}


@dataclass(frozen=True)
class FractionThreshold(Rule):
    """Accepted iff no agent is around the destination, or its unlike share is at most ``share``
    (``unlike' <= share (like' + unlike')``, ``<`` when strict); share_A, share_B per type."""

    share_A: float
    share_B: float
    strict: bool = False
    name: ClassVar[str] = "fraction_threshold"

    def __post_init__(self) -> None:
        object.__setattr__(self, "share_A", _fraction("share", self.share_A))
        object.__setattr__(self, "share_B", _fraction("share_B", self.share_B))
        object.__setattr__(self, "strict", _flag("strict", self.strict))

    @property
    def symmetric(self) -> bool:
        return self.share_A == self.share_B

    def contentment(self) -> Criterion:
        return UnlikeShare(self.share_A, self.share_B, self.strict)

    def destination_factor(self, c: int, like: int, unlike: int) -> float:
        return 1.0 if self.contentment().satisfied(c, like, unlike) else 0.0

    def describe(self) -> dict[str, Any]:
        return {"rule": self.name, "share_A": self.share_A, "share_B": self.share_B,
                "strict": self.strict}


@dataclass(frozen=True)
class Logit(Rule):
    """Noisy moves: accepted with probability ``1 / (1 + exp(-(u(dest) - u(origin)) / temp))``.

    Utility ``u = T - 1/2 - unlike`` (``T + 1/2 - unlike`` when not strict), T_A or T_B by type.
    ``compare="tolerance"``: u(origin) is the indifference level 0, so the probability is
    ``expit((T - 1/2 - unlike') / temperature)``; it factorises, and its zero-temperature limit
    is ``threshold(T, strict=...)`` exactly. ``compare="origin"``: u(origin) is the utility
    where the agent stands, the probability ``expit((unlike - unlike') / temperature)`` (T
    cancels); it does not factorise, and its zero-temperature limit accepts iff the destination
    has strictly fewer unlike agents, 1/2 at ties. ``temperature = 0`` is the limit itself.
    """

    temperature: float
    T_A: int
    T_B: int
    strict: bool = True
    compare: Compare = "tolerance"
    name: ClassVar[str] = "logit"

    def __post_init__(self) -> None:
        temp = self.temperature
        if isinstance(temp, bool) or not isinstance(temp, int | float | np.integer | np.floating):
            raise SchellingError(f"temperature must be a number >= 0; got temperature={temp!r}")
        temp = float(temp)
        if not (temp >= 0 and math.isfinite(temp)):
            raise SchellingError(f"temperature must be a finite number >= 0 (0: the "
                                 f"deterministic limit); got temperature={temp}")
        object.__setattr__(self, "temperature", temp)
        object.__setattr__(self, "T_A", _count("T_A", self.T_A))
        object.__setattr__(self, "T_B", _count("T_B", self.T_B))
        object.__setattr__(self, "strict", _flag("strict", self.strict))
        if self.compare not in COMPARES:
            raise SchellingError(f"compare must be 'tolerance' or 'origin'; got "
                                 f"compare={self.compare!r}")

    @property
    def factorises(self) -> bool:
        return self.compare == "tolerance"

    @property
    def symmetric(self) -> bool:
        return self.T_A == self.T_B

    def utility(self, c: int, unlike: int) -> float:
        """u = T - 1/2 - unlike (T + 1/2 - unlike when not strict)."""
        T = self.T_A if c == A else self.T_B
        return (T - 0.5 if self.strict else T + 0.5) - unlike

    def _probability(self, gain: float) -> float:
        if self.temperature == 0.0:
            return 1.0 if gain > 0 else (0.5 if gain == 0 else 0.0)
        return _expit(gain / self.temperature)

    def destination_factor(self, c: int, like: int, unlike: int) -> float:
        if self.compare != "tolerance":
            raise SchellingError("logit(..., compare='origin') does not factorise")
        return self._probability(self.utility(c, unlike))

    def _pair(self, c: int, lo: int, uo: int, ld: int, ud: int) -> float:
        if self.compare == "tolerance":
            return self.destination_factor(c, ld, ud)
        return self._probability(self.utility(c, ud) - self.utility(c, uo))

    def contentment(self) -> Criterion:
        return UnlikeCount(self.T_A, self.T_B, self.strict)

    def check_size(self, limit_name: str, limit: int) -> None:
        self.contentment().check_size(limit_name, limit)

    def describe(self) -> dict[str, Any]:
        return {"rule": self.name, "temperature": self.temperature, "T_A": self.T_A,
                "T_B": self.T_B, "strict": self.strict, "compare": self.compare}


@dataclass(frozen=True)
class Push(Rule):
    """An agent leaves only if it is unhappy where it stands (``happy`` fails at the origin); the
    destination is then judged by ``destination``: ``P = [not happy(origin)] P_dest``."""

    destination: Rule
    happy: Criterion
    name: ClassVar[str] = "push"

    def __post_init__(self) -> None:
        if not isinstance(self.destination, Rule):
            raise SchellingError(f"push needs a destination rule, e.g. push(threshold(3)); got "
                                 f"{self.destination!r}")
        if isinstance(self.destination, Push):
            raise SchellingError("push(push(...)) is push(...): give push a destination rule")
        if not isinstance(self.happy, Criterion):
            raise SchellingError(f"happy must be a contentment test (e.g. rules.UnlikeCount, or a "
                                 f"threshold rule); got {self.happy!r}")

    @property
    def factorises(self) -> bool:
        return self.destination.factorises

    @property
    def symmetric(self) -> bool:
        return self.destination.symmetric and self.happy.symmetric

    def _leaves(self, c: int, like: int, unlike: int) -> float:
        return 0.0 if self.happy.satisfied(c, like, unlike) else 1.0

    def origin_factor(self, c: int, like: int, unlike: int) -> float:
        return self._leaves(c, like, unlike) * self.destination.origin_factor(c, like, unlike)

    def destination_factor(self, c: int, like: int, unlike: int) -> float:
        return self.destination.destination_factor(c, like, unlike)

    def _pair(self, c: int, lo: int, uo: int, ld: int, ud: int) -> float:
        if self.factorises:
            return super()._pair(c, lo, uo, ld, ud)
        return self._leaves(c, lo, uo) * self.destination._pair(c, lo, uo, ld, ud)

    def contentment(self) -> Criterion:
        return self.happy

    def check_size(self, limit_name: str, limit: int) -> None:
        self.destination.check_size(limit_name, limit)
        self.happy.check_size(limit_name, limit)

    def describe(self) -> dict[str, Any]:
        return {"rule": self.name, "destination": self.destination.describe(),
                "happy": self.happy.describe()}

    def __str__(self) -> str:
        happy = ", ".join(f"{k}={v}" for k, v in self.happy.describe().items())
        return f"push({self.destination}, happy: {happy})"


@dataclass(frozen=True)
class Always(Rule):
    """Every move is accepted (the destination test of :func:`classic`)."""

    name: ClassVar[str] = "always"

    def destination_factor(self, c: int, like: int, unlike: int) -> float:
        return 1.0

    def describe(self) -> dict[str, Any]:
        return {"rule": self.name}


@dataclass(frozen=True)
class Tabulated(Rule):
    """A destination probability per unlike count: ``accept_A[unlike']`` for A movers,
    ``accept_B[unlike']`` for B movers (each a tuple of probabilities covering every count the
    model can produce: at least K entries for Model A, n + 1 for n lattice neighbours)."""

    accept_A: tuple[float, ...]
    accept_B: tuple[float, ...]
    name: ClassVar[str] = "tabulated"

    def __post_init__(self) -> None:
        for name in ("accept_A", "accept_B"):
            raw = getattr(self, name)
            try:
                values = tuple(float(p) for p in raw)
            except (TypeError, ValueError):
                raise SchellingError(f"{name} must be a list of probabilities; got {raw!r}"
                                     ) from None
            if not values:
                raise SchellingError(f"{name} must list at least one probability")
            for k, p in enumerate(values):
                if not 0.0 <= p <= 1.0:
                    raise SchellingError(f"{name}[{k}] = {p} is not a probability: every entry "
                                         f"must lie between 0 and 1")
            object.__setattr__(self, name, values)

    @property
    def symmetric(self) -> bool:
        return self.accept_A == self.accept_B

    def destination_factor(self, c: int, like: int, unlike: int) -> float:
        table = self.accept_A if c == A else self.accept_B
        return table[unlike] if unlike < len(table) else 0.0

    def check_size(self, limit_name: str, limit: int) -> None:
        # the largest unlike count at a destination: K - 1 in Model A, n on the lattice
        need = limit if limit_name == "K" else limit + 1
        for name in ("accept_A", "accept_B"):
            have = len(getattr(self, name))
            if have < need:
                raise SchellingError(f"{name} gives {have} probabilities; {limit_name}={limit} "
                                     f"needs one for each unlike count 0..{need - 1}")

    def describe(self) -> dict[str, Any]:
        return {"rule": self.name, "accept_A": list(self.accept_A),
                "accept_B": list(self.accept_B)}


# ----------------------------------------------------------------------------------------
# constructors
# ----------------------------------------------------------------------------------------
def threshold(T: int = DEFAULT_T, T_B: int | None = None, *, strict: bool = True) -> Threshold:
    """Accepted iff the destination holds fewer than ``T`` unlike agents (``<= T`` when not
    strict). ``T`` is the A agents' threshold, ``T_B`` the B agents' (default ``T``).

    >>> threshold(3).acceptance("A", origin=(4, 4), destination=(3, 2))
    1.0
    >>> threshold(3).acceptance("A", origin=(4, 4), destination=(3, 3))
    0.0
    """
    return Threshold(T, T if T_B is None else T_B, strict)


def fraction_threshold(share: float, share_B: float | None = None, *, strict: bool = False
                       ) -> FractionThreshold:
    """Accepted iff the unlike share among the destination's agents (the mover not counted) is at
    most ``share`` (below it when strict); a destination with no agent around is acceptable.
    ``share_B`` is the B agents' tolerance (default ``share``). The lattice's ``gauvin`` preset."""
    return FractionThreshold(share, share if share_B is None else share_B, strict)


def logit(temperature: float, T: int = DEFAULT_T, T_B: int | None = None, *,
          strict: bool = True, compare: Compare = "tolerance") -> Logit:
    """Noisy moves at ``temperature``; see :class:`Logit` for the utility and the two comparisons.
    The default (``compare="tolerance"``) tends to ``threshold(T, T_B, strict=strict)`` as the
    temperature goes to 0."""
    return Logit(temperature, T, T if T_B is None else T_B, strict, compare)


def push(destination: Rule, happy: Criterion | Rule | None = None) -> Push:
    """Only unhappy agents leave; ``destination`` judges where they go.

    ``happy`` is the test of contentment where the agent stands: a :class:`Criterion`, or a rule
    whose test to borrow (``push(always(), happy=threshold(3))``). Default: the destination
    rule's own test (a threshold's ``unlike < T``, a fraction threshold's share; a logit rule's
    zero-temperature threshold).
    """
    if not isinstance(destination, Rule):
        raise SchellingError(f"push needs a destination rule, e.g. push(threshold(3)); got "
                             f"{destination!r}")
    if happy is None:
        happy = destination.contentment()
    elif isinstance(happy, Rule):
        happy = happy.contentment()
    return Push(destination, happy)


def always() -> Always:
    """Every move is accepted."""
    return Always()


def tabulated(accept_A: Sequence[float], accept_B: Sequence[float] | None = None) -> Tabulated:
    """A destination probability per unlike count (``accept_A[unlike']``), for any rule of the
    destination's unlike count that the named rules do not cover."""
    return Tabulated(tuple(accept_A), tuple(accept_A if accept_B is None else accept_B))


def twin(T: int = DEFAULT_T) -> Threshold:
    """The lattice's ``twin`` preset: Model A's threshold rule on the destination's neighbours."""
    return threshold(T)


def gauvin(T: float = 0.5) -> FractionThreshold:
    """The lattice's ``gauvin`` preset (Gauvin, Vannimenus and Nadal 2009): unlike share of the
    occupied neighbours after the move ``<= T``, no occupied neighbour counting as satisfying."""
    return fraction_threshold(T, strict=False)


def classic(wanted_share: float | None = None, wanted_count: int | None = None) -> Push:
    """The lattice's ``classic`` preset (NetLogo's Segregation model, Mesa's Schelling example):
    an agent that is unhappy where it stands (like share below ``wanted_share``, default 0.3, or
    fewer than ``wanted_count`` like neighbours) moves to any vacancy. The lattice runs it in
    sweeps (every agent activated once a unit of time); that schedule is the engine's, not the
    rule's."""
    if wanted_share is not None and wanted_count is not None:
        raise SchellingError("give classic either wanted_share or wanted_count, not both")
    happy: Criterion = (LikeCount(wanted_count) if wanted_count is not None
                        else LikeShare(0.3 if wanted_share is None else wanted_share))
    return Push(Always(), happy)


