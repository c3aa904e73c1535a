"""Move rules as data: the probability that a move is accepted, and the tables each engine needs.

Every model of this package moves agents the same way: an agent of type ``c`` (A or B) leaves
the place where it stands (the *origin*) for a vacancy (the *destination*), and the move happens
with a probability that depends only on what surrounds the agent at both ends. A rule is that
probability, as a frozen, validated, hashable object; the models take a rule and never branch on
which one it is. The city's make-up (the fraction ``phi`` of agents that are A) belongs to the
model, not to the rule (docs/conventions.md, "Initial city").

Compositions
------------
What surrounds the agent is a *composition* ``(like, unlike)``: the numbers of agents of its own
type and of the other type among its ``m`` surrounding places, **the agent itself never counted**,
at the origin as they are before the move and at the destination as they would be after it:

- Model A (docs/conventions.md, "Model A"): the other ``m = K - 1`` residences of the patch. An
  A agent leaving a patch in state ``(a, b, v)`` has the origin composition ``(a - 1, b)``; moving
  into a patch in state ``(a', b', v')`` it has the destination composition ``(a', b')`` (a B
  agent: ``(b - 1, a)`` and ``(b', a')``). A move within one patch changes nothing; its
  destination composition is then the patch as it stands, the mover among the like.
- The lattice (docs/conventions.md, "Lattice rules"): the ``m = n`` neighbour sites (8 for the
  Moore neighbourhood of radius 1). The origin composition is the neighbourhood of the agent's
  site; the destination composition is the neighbourhood of the vacancy *after* the move: when the
  mover stands next to the vacancy its old site is then vacant, so it is not among its own like
  neighbours there (the ``gauvin`` preset's convention; ``twin`` does not look at like
  neighbours, so for it the two readings agree).

Vacancies play no part in any rule here (the number of vacant places is ``m - like - unlike``),
so compositions are pairs; :meth:`Rule.acceptance` also accepts ``(like, unlike, vacant)``.

Rules
-----
- :func:`threshold` (today's rule, the default; :func:`twin` on the lattice): accepted iff the
  destination holds fewer than ``T`` unlike agents (``unlike' < T``; ``unlike' <= T`` with
  ``strict=False``; docs/conventions.md, "Threshold strictness"); ``T_A != T_B`` for asymmetric
  tolerances.
- :func:`fraction_threshold` (:func:`gauvin` on the lattice): accepted iff the unlike share among
  the destination's agents is at most ``share`` (``unlike' <= share (like' + unlike')``; ``<``
  with ``strict=True``); a destination with no agent around counts as acceptable.
- :func:`logit`: accepted with probability ``1 / (1 + exp(-(u(dest) - u(origin)) / temperature))``
  for the utility ``u = T - 1/2 - unlike`` (``T + 1/2 - unlike`` with ``strict=False``). With
  ``compare="tolerance"`` (the default) the origin's utility is the indifference level 0, so the
  probability is ``expit((T - 1/2 - unlike') / temperature)``: it factorises, and as the
  temperature goes to 0 it is exactly the threshold rule. With ``compare="origin"`` the agent
  compares the destination with where it stands: ``expit((unlike - unlike') / temperature)``
  (T cancels): it does not factorise, and at zero temperature it moves iff the destination has
  strictly fewer unlike agents, with probability 1/2 at ties, which is *not* the threshold rule.
- :func:`push`: an agent leaves only if it is unhappy where it stands; combined with any
  destination rule. :func:`classic` (the lattice's NetLogo/Mesa preset) is ``push(always(), ...)``
  with the like-share test.
- :func:`always` (every move accepted) and :func:`tabulated` (a destination probability per
  unlike count, given as numbers) complete the set.

A rule *factorises* when its probability is ``origin_factor(origin) * destination_factor(dest)``:
then Model A's mean field keeps its O(number of states) right-hand side, and the engines draw
origin and destination independently. It is *symmetric* when A and B agents follow the same
test (the A/B mirror of Model A's mean field needs that and ``phi = 1/2``).

Tables (what the engines read; built once per rule and size, cached, read-only)
-------------------------------------------------------------------------------
- :meth:`Rule.neighbourhood_tables` (the lattice, ``n`` neighbours) returns a
  :class:`SurroundingsTables` with ``origin[c, like, unlike]`` and
  ``destination[c, like', unlike']`` (float64, shape ``(2, n+1, n+1)``, ``c`` 0 for A and 1 for
  B, filled for every pair of counts up to ``n``, possible or not) and, for every rule,
  ``pair[c, k, k']`` (shape ``(2, n_comp, n_comp)``) over the composition numbers
  ``k = index[like, unlike]`` (``-1`` where ``like + unlike > n``). For a factorising rule
  ``pair`` is the outer product of the two factors; for the others it is the only table.
- :meth:`Rule.patch_tables` (Model A, ``K`` residences per patch) returns a :class:`PatchTables`
  over the patch states ``(a, b, v)`` in the order of ``schelling.WellMixed(K, ...).states``:
  ``origin[c, s]`` (0 where the patch holds no agent of type c), ``destination[c, s]`` (0 where
  it holds no vacancy) and ``pair[c, s, s']``.

Every table says whether all its probabilities are 0 or 1 (``binary``: an engine then needs no
extra random number), whether some move is refused (``can_refuse``: only then can a city be
absorbed, "jammed", with no move possible) and ``symmetric``, ``factorises``.

The city's make-up
------------------
:func:`check_phi` validates the fraction ``phi`` of agents that are A (a parameter of every
model's city, strictly between 0 and 1, default 1/2) and :func:`agent_numbers` gives the numbers
of A and B agents of a random city, the same way for every model.

Descriptions
------------
:meth:`Rule.describe` gives a JSON-able dict and :func:`from_dict` rebuilds the rule from it (this
is what results record in their provenance); :func:`from_options` builds a rule from the flat
options of the command line and of sweep files (``T``, ``T_A``, ``T_B``, ``share``,
``temperature``, ``push``...).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from typing import Any, ClassVar, Literal

import numpy as np

from .errors import SchellingError
from .rule_options import COMPARES, DEFAULT_PHI, DEFAULT_T, OPTION_KEYS  # noqa: F401 (declared once)

__all__ = [
    "DEFAULT_PHI",
    "DEFAULT_T",
    "Always",
    "Criterion",
    "FractionThreshold",
    "LikeCount",
    "LikeShare",
    "Logit",
    "PatchTables",
    "Push",
    "Rule",
    "SurroundingsTables",
    "Tabulated",
    "Threshold",
    "UnlikeCount",
    "UnlikeShare",
    "agent_numbers",
    "always",
    "check_phi",
    "classic",
    "fraction_threshold",
    "from_dict",
    "from_options",
    "gauvin",
    "logit",
    "push",
    "tabulated",
    "threshold",
    "twin",
]

#: Table index of each agent type.
A, B = 0, 1
TYPE_NAMES = ("A", "B")
#: The threshold of the paper (K = 9, T = 3), used when no threshold is given (declared, with the
#: other flat options and phi, in schelling.rule_options).
#: Slack for comparing a count with a share times a count (1/3 of 3 neighbours is 1): the same as
#: the lattice presets use, so that their tables come out identical.
_EPS = 1e-9

Compare = Literal["tolerance", "origin"]


# ----------------------------------------------------------------------------------------
# validation helpers
# ----------------------------------------------------------------------------------------
def _type_index(c: Any) -> int:
    if isinstance(c, str) and c.upper() in TYPE_NAMES:
        return TYPE_NAMES.index(c.upper())
    if not isinstance(c, bool) and isinstance(c, int | np.integer) and int(c) in (A, B):
        return int(c)
    raise SchellingError(f"an agent type is 'A' (0) or 'B' (1); got {c!r}")


def _is_int(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, int | np.integer)


def _count(name: str, value: Any) -> int:
    if not _is_int(value):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise SchellingError(f"{name} is a number of agents, a whole number; got "
                                 f"{name}={value!r}")
    if value < 0:
        raise SchellingError(f"{name} must be at least 0; got {name}={value}")
    return int(value)


def _fraction(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise SchellingError(f"{name} must be a number between 0 and 1; got {name}={value!r}")
    value = float(value)
    if not 0.0 <= value <= 1.0:
        raise SchellingError(f"{name} must lie between 0 and 1; got {name}={value}")
    return value


def _flag(name: str, value: Any) -> bool:
    if not isinstance(value, bool | np.bool_):
        raise SchellingError(f"{name} must be True or False; got {name}={value!r}")
    return bool(value)


def _composition(name: str, value: Any) -> tuple[int, int]:
    try:
        parts = tuple(int(v) for v in value)
    except (TypeError, ValueError):
        raise SchellingError(f"{name} must be (like, unlike) or (like, unlike, vacant); "
                             f"got {value!r}") from None
    if len(parts) not in (2, 3) or min(parts) < 0:
        raise SchellingError(f"{name} must be (like, unlike) or (like, unlike, vacant) of "
                             f"non-negative counts; got {value!r}")
    return parts[0], parts[1]


def _check_limit(name: str, value: int, limit_name: str, limit: int) -> None:
    if value > limit:
        raise SchellingError(f"{name}={value} is outside 0..{limit_name}={limit}: the rule cannot "
                             f"be used with {limit_name}={limit}")


def _expit(x: float) -> float:
    """1 / (1 + exp(-x)) without overflow (x may be +-inf)."""
    if x >= 0:
        return 1.0 / (1.0 + math.exp(-x))
    e = math.exp(x)
    return e / (1.0 + e)


# ----------------------------------------------------------------------------------------
# the city's make-up (not the rule's: but every model needs it the same way)
# ----------------------------------------------------------------------------------------
def check_phi(phi: Any) -> float:
    """Validate ``phi``, the fraction of agents that are A: a number strictly between 0 and 1."""
    if isinstance(phi, bool) or not isinstance(phi, int | float | np.integer | np.floating):
        raise SchellingError(f"phi (the fraction of agents that are A) must be a number between "
                             f"0 and 1; got phi={phi!r}")
    value = float(phi)
    if not 0.0 < value < 1.0:
        raise SchellingError(f"phi (the fraction of agents that are A) must lie strictly between "
                             f"0 and 1; got phi={phi}")
    return value


def agent_numbers(rho: float, phi: float, N: int, K: int = 1) -> tuple[int, int]:
    """(n_A, n_B) of a random city of ``N K`` places with vacancy density ``rho``.

    ``phi = 1/2``: ``round((1 - rho)/2 N K)`` of each type (docs/conventions.md, "Initial city",
    computed in that order, so the numbers are the ones every model has always used); otherwise
    ``round(phi (1 - rho) N K)`` A agents and ``round((1 - phi)(1 - rho) N K)`` B agents (Python's
    round: halves to even).
    """
    if phi == DEFAULT_PHI:
        n = round((1.0 - rho) / 2.0 * N * K)
        return n, n
    return round(phi * (1.0 - rho) * N * K), round((1.0 - phi) * (1.0 - rho) * N * K)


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
        return _surroundings(self, n)

    def patch_tables(self, K: int) -> PatchTables:
        """The tables over the patch states of Model A with ``K`` residences per patch."""
        K = _count("K", K)
        if K < 2:
            raise SchellingError(f"K (residences per patch) must be at least 2; got K={K}")
        self.check_size("K", K)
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


# ----------------------------------------------------------------------------------------
# descriptions
# ----------------------------------------------------------------------------------------
def _criterion_from_dict(d: Mapping[str, Any]) -> Criterion:
    if not isinstance(d, Mapping) or d.get("criterion") not in _CRITERIA:
        raise SchellingError(f"not a description of a contentment test: {d!r}")
    kwargs = {k: v for k, v in d.items() if k != "criterion"}
    try:
        return _CRITERIA[d["criterion"]](**kwargs)
    except TypeError as err:
        raise SchellingError(f"bad description of a contentment test {dict(d)!r}: {err}"
                             ) from None


_RULES: dict[str, type[Rule]] = {
    cls.name: cls for cls in (Threshold, FractionThreshold, Logit, Push, Always, Tabulated)
}


def from_dict(d: Mapping[str, Any]) -> Rule:
    """Rebuild a rule from :meth:`Rule.describe`."""
    if not isinstance(d, Mapping) or d.get("rule") not in _RULES:
        known = ", ".join(_RULES)
        raise SchellingError(f"not a description of a rule (its 'rule' must be one of {known}): "
                             f"{d!r}")
    kwargs = {k: v for k, v in d.items() if k != "rule"}
    if d["rule"] == "push":
        if set(kwargs) != {"destination", "happy"}:
            raise SchellingError(f"a push rule is described by destination and happy; got "
                                 f"{sorted(kwargs)}")
        return Push(from_dict(kwargs["destination"]), _criterion_from_dict(kwargs["happy"]))
    try:
        return _RULES[d["rule"]](**kwargs)
    except TypeError as err:
        raise SchellingError(f"bad description of a rule {dict(d)!r}: {err}") from None



def from_options(*, T: int | None = None, T_A: int | None = None, T_B: int | None = None,
                 share: float | None = None, share_B: float | None = None,
                 strict: bool | None = None, temperature: float | None = None,
                 compare: str | None = None, push: bool = False) -> Rule:
    """The rule that the flat options of the command line and sweep files describe.

    - the count threshold: ``T`` (both types; default 3) or ``T_A`` / ``T_B`` (each defaults to
      the other, then to ``T``); ``strict`` (default True) chooses ``<`` or ``<=``;
    - ``share`` (and ``share_B``): a fraction threshold instead (default not strict);
    - ``temperature``: logit moves around the count threshold (``compare``: "tolerance",
      the default, or "origin");
    - ``push``: only unhappy agents leave.

    Options that contradict each other are refused with a message saying which.
    """
    counts_given = [name for name, v in (("T", T), ("T_A", T_A), ("T_B", T_B)) if v is not None]
    if T is not None and (T_A is not None or T_B is not None):
        raise SchellingError("give T (both types) or T_A / T_B (one per type), not both")
    if share_B is not None and share is None:
        raise SchellingError("share_B needs share (the A agents' tolerated unlike share)")
    if compare is not None and temperature is None:
        raise SchellingError("compare chooses how logit moves compare utilities: it needs a "
                             "temperature")
    if share is not None:
        if counts_given:
            raise SchellingError(f"give a count threshold ({', '.join(counts_given)}) or an "
                                 f"unlike share (share), not both")
        if temperature is not None:
            raise SchellingError("logit moves (temperature) use a count threshold T, not share")
        rule: Rule = fraction_threshold(share, share_B,
                                        strict=False if strict is None else strict)
    else:
        if T_A is None and T_B is None:
            T_A = T_B = DEFAULT_T if T is None else T
        elif T_A is None:
            T_A = T_B
        elif T_B is None:
            T_B = T_A
        strict = True if strict is None else strict
        if temperature is not None:
            rule = logit(temperature, T_A, T_B, strict=strict,
                         compare="tolerance" if compare is None else compare)  # type: ignore[arg-type]
        else:
            rule = threshold(T_A, T_B, strict=strict)
    if push:
        rule = Push(rule, rule.contentment())
    return rule


# ----------------------------------------------------------------------------------------
# tables
# ----------------------------------------------------------------------------------------
def _readonly(arr: np.ndarray) -> np.ndarray:
    arr.setflags(write=False)
    return arr


def _grid(fn, n: int) -> np.ndarray:
    """(2, n+1, n+1): fn(c, like, unlike) for every pair of counts up to n."""
    out = np.zeros((2, n + 1, n + 1))
    for c in (A, B):
        for like in range(n + 1):
            for unlike in range(n + 1):
                out[c, like, unlike] = fn(c, like, unlike)
    return out


def _check_probabilities(rule: Rule, *tables: np.ndarray) -> None:
    for t in tables:
        if not (np.all(t >= 0.0) and np.all(t <= 1.0)):
            raise SchellingError(f"{rule} gives probabilities outside [0, 1]")


@dataclass(frozen=True)
class SurroundingsTables:
    """A rule's acceptance over the compositions of ``n`` surrounding places (lattice: the ``n``
    neighbour sites; see the module docstring for how the mover is counted).

    ``origin[c, like, unlike]``, ``destination[c, like, unlike]``: float64, shape
    ``(2, n+1, n+1)``, ``c`` 0 for A and 1 for B, defined for every pair of counts up to ``n``
    (possible or not). For a rule that does not factorise they are an envelope, for the engines
    that propose moves with them and accept with ``pair / (origin x destination)``: ``origin`` is
    the largest probability of leaving that composition, ``destination`` is 1 where some move
    into the composition has a positive probability (0 elsewhere); so ``pair <= origin x
    destination``, with equality for a factorising rule.

    ``index[like, unlike]`` (int64, -1 where ``like + unlike > n``) numbers the compositions,
    ``like[k]``, ``unlike[k]`` invert it; ``pair[c, k, k']`` is the probability of a move from
    composition k to composition k'.
    """

    n: int
    factorises: bool
    symmetric: bool
    origin: np.ndarray = field(repr=False)
    destination: np.ndarray = field(repr=False)
    index: np.ndarray = field(repr=False)
    like: np.ndarray = field(repr=False)
    unlike: np.ndarray = field(repr=False)
    #: the pair table of a rule that does not factorise; None for one that does (then
    #: :attr:`pair` is the outer product of the factors, built only when asked for: it has
    #: (n+1)^2 (n+2)^2 / 2 entries, 10 GB at 250 neighbours)
    pair_table: np.ndarray | None = field(default=None, repr=False)

    @property
    def n_compositions(self) -> int:
        return len(self.like)

    @cached_property
    def pair(self) -> np.ndarray:
        """(2, n_compositions, n_compositions) float64, read-only: the probability of a move
        from composition k to composition k'."""
        if self.pair_table is not None:
            return self.pair_table
        o, d = self._factors
        return _readonly(o[:, :, None] * d[:, None, :])

    @cached_property
    def _factors(self) -> tuple[np.ndarray, np.ndarray]:
        """The origin and destination factors per composition number, (2, n_compositions)."""
        return (self.origin[:, self.like, self.unlike],
                self.destination[:, self.like, self.unlike])

    @cached_property
    def binary(self) -> bool:
        """Every probability is 0 or 1 (an engine needs no random number to decide)."""
        if self.pair_table is not None:
            return bool(np.all((self.pair == 0.0) | (self.pair == 1.0)))
        o, d = self._factors
        products = [np.multiply.outer(np.unique(o[c]), np.unique(d[c])) for c in (A, B)]
        return all(bool(np.all((p == 0.0) | (p == 1.0))) for p in products)

    @cached_property
    def can_refuse(self) -> bool:
        """Some move has probability 0 (only then can a city be absorbed)."""
        if self.pair_table is not None:
            return bool(np.any(self.pair == 0.0))
        o, d = self._factors
        return bool(np.any(o == 0.0) or np.any(d == 0.0))

    @cached_property
    def origin_trivial(self) -> bool:
        """The origin plays no part: every agent may leave (the engine need not look at it)."""
        if not self.factorises:
            return False
        valid = self.index >= 0
        return bool(np.all(self.origin[:, valid] == 1.0))

    @cached_property
    def destination_uses_like(self) -> bool:
        """Does the destination's like count matter (so a mover next to its destination, which is
        not its own neighbour there, must be subtracted: the lattice's ``uses_like``)?"""
        no_like = self.index[0, self.unlike]  # the composition (0, unlike') of each k'
        if self.pair_table is not None:
            return bool(np.any(self.pair != self.pair[:, :, no_like]))
        o, d = self._factors
        return any(bool(np.any(o[c] != 0.0) and np.any(d[c] != d[c][no_like])) for c in (A, B))

    def acceptance(self, c: int | str, origin: Sequence[int], destination: Sequence[int]
                   ) -> float:
        """``pair`` looked up by compositions ``(like, unlike)``."""
        c = _type_index(c)
        ko = self.index[_composition("origin", origin)]
        kd = self.index[_composition("destination", destination)]
        if ko < 0 or kd < 0:
            raise SchellingError(f"a composition holds at most n={self.n} agents")
        return float(self.pair[c, ko, kd])


@lru_cache(maxsize=256)
def _surroundings(rule: Rule, n: int) -> SurroundingsTables:
    index = -np.ones((n + 1, n + 1), dtype=np.int64)
    pairs = [(like, unlike) for like in range(n + 1) for unlike in range(n + 1 - like)]
    like = np.array([p[0] for p in pairs], dtype=np.int64)
    unlike = np.array([p[1] for p in pairs], dtype=np.int64)
    index[like, unlike] = np.arange(len(pairs))
    if rule.factorises:
        origin = _grid(rule.origin_factor, n)
        destination = _grid(rule.destination_factor, n)
        pair = None  # the outer product of the factors, built only when asked for
    else:
        pair = np.zeros((2, len(pairs), len(pairs)))
        for c in (A, B):
            for ko, (lo, uo) in enumerate(pairs):
                for kd, (ld, ud) in enumerate(pairs):
                    pair[c, ko, kd] = rule._pair(c, lo, uo, ld, ud)
        origin = np.zeros((2, n + 1, n + 1))
        destination = np.zeros((2, n + 1, n + 1))
        origin[:, like, unlike] = pair.max(axis=2)
        destination[:, like, unlike] = (pair.max(axis=1) > 0).astype(float)
    _check_probabilities(rule, origin, destination, *([] if pair is None else [pair]))
    return SurroundingsTables(
        n=n, factorises=rule.factorises, symmetric=rule.symmetric, origin=_readonly(origin),
        destination=_readonly(destination), index=_readonly(index), like=_readonly(like),
        unlike=_readonly(unlike), pair_table=None if pair is None else _readonly(pair))


@dataclass(frozen=True)
class PatchTables:
    """A rule's acceptance over Model A's patch states ``(a, b, v)``, ``a + b + v = K``, in the
    order of ``WellMixed(K, ...).states`` (a ascending, then b ascending).

    ``origin[c, s]``: the factor of an agent of type c leaving a patch in state s (composition
    ``(a - 1, b)`` for A, ``(b - 1, a)`` for B; 0 where the patch holds no agent of type c).
    ``destination[c, s]``: the factor of a patch in state s as destination (composition
    ``(a, b)`` for A, ``(b, a)`` for B; 0 where it holds no vacancy). ``pair[c, s, s']``: the
    probability of the move (0 where there is no such agent or vacancy). For a rule that does
    not factorise ``origin`` and ``destination`` are the envelopes of
    :class:`SurroundingsTables` (``pair <= origin x destination``).
    """

    K: int
    factorises: bool
    symmetric: bool
    a: np.ndarray = field(repr=False)
    b: np.ndarray = field(repr=False)
    v: np.ndarray = field(repr=False)
    origin: np.ndarray = field(repr=False)
    destination: np.ndarray = field(repr=False)
    surroundings: SurroundingsTables = field(repr=False)

    @property
    def n_states(self) -> int:
        return len(self.a)

    @cached_property
    def _comps(self) -> tuple[np.ndarray, np.ndarray]:
        """Composition numbers of each state as an origin and as a destination, per type."""
        idx = self.surroundings.index
        a, b = self.a, self.b
        org = np.stack([np.where(a >= 1, idx[np.maximum(a - 1, 0), np.minimum(b, self.K - 1)],
                                 -1),
                        np.where(b >= 1, idx[np.maximum(b - 1, 0), np.minimum(a, self.K - 1)],
                                 -1)])
        dst = np.stack([np.where(self.v >= 1, idx[np.minimum(a, self.K - 1),
                                                  np.minimum(b, self.K - 1)], -1),
                        np.where(self.v >= 1, idx[np.minimum(b, self.K - 1),
                                                  np.minimum(a, self.K - 1)], -1)])
        return org, dst

    @cached_property
    def pair(self) -> np.ndarray:
        """(2, n_states, n_states) float64: the probability of each move (read-only)."""
        if self.factorises:
            return _readonly(self.origin[:, :, None] * self.destination[:, None, :])
        org, dst = self._comps
        n = self.n_states
        out = np.zeros((2, n, n))
        for c in (A, B):
            ok_o, ok_d = org[c] >= 0, dst[c] >= 0
            out[c][np.ix_(ok_o, ok_d)] = self.surroundings.pair[c][np.ix_(org[c][ok_o],
                                                                          dst[c][ok_d])]
        return _readonly(out)

    def _valid_pairs(self) -> np.ndarray:
        org, dst = self._comps
        return np.stack([(org[c] >= 0)[:, None] & (dst[c] >= 0)[None, :] for c in (A, B)])

    def _possible_factors(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per type, the origin factors of the states holding such an agent and the destination
        factors of the states holding a vacancy (a factorising rule's possible moves)."""
        org, dst = self._comps
        return [(self.origin[c][org[c] >= 0], self.destination[c][dst[c] >= 0]) for c in (A, B)]

    @cached_property
    def binary(self) -> bool:
        """Every probability of a possible move is 0 or 1."""
        if self.factorises:
            return all(bool(np.all((p == 0.0) | (p == 1.0)))
                       for o, d in self._possible_factors()
                       for p in [np.multiply.outer(np.unique(o), np.unique(d))])
        p = self.pair[self._valid_pairs()]
        return bool(np.all((p == 0.0) | (p == 1.0)))

    @cached_property
    def can_refuse(self) -> bool:
        """Some possible move has probability 0: only then can a city be absorbed ("jammed")."""
        if self.factorises:
            return any(o.size and d.size and bool(np.any(o == 0.0) or np.any(d == 0.0))
                       for o, d in self._possible_factors())
        return bool(np.any(self.pair[self._valid_pairs()] == 0.0))

    @cached_property
    def origin_trivial(self) -> bool:
        """Factorises with every agent free to leave (the origin factor is 1 wherever defined)."""
        org, _ = self._comps
        return self.factorises and all(bool(np.all(self.origin[c][org[c] >= 0] == 1.0))
                                       for c in (A, B))


@lru_cache(maxsize=256)
def _patch_tables(rule: Rule, K: int) -> PatchTables:
    pairs = [(a, b) for a in range(K + 1) for b in range(K + 1 - a)]
    a = np.array([p[0] for p in pairs], dtype=np.int64)
    b = np.array([p[1] for p in pairs], dtype=np.int64)
    v = K - a - b
    sur = _surroundings(rule, K - 1)
    m = K - 1
    origin = np.zeros((2, len(pairs)))
    destination = np.zeros((2, len(pairs)))
    hasA, hasB, hasV = a >= 1, b >= 1, v >= 1
    origin[A, hasA] = sur.origin[A, a[hasA] - 1, b[hasA]]
    origin[B, hasB] = sur.origin[B, b[hasB] - 1, a[hasB]]
    destination[A, hasV] = sur.destination[A, np.minimum(a[hasV], m), b[hasV]]
    destination[B, hasV] = sur.destination[B, np.minimum(b[hasV], m), a[hasV]]
    return PatchTables(K=K, factorises=rule.factorises, symmetric=rule.symmetric,
                       a=_readonly(a), b=_readonly(b), v=_readonly(v), origin=_readonly(origin),
                       destination=_readonly(destination), surroundings=sur)
