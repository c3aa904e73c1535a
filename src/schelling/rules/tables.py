"""The kernel tables of a rule: its acceptance probabilities tabulated over a neighbourhood
(:class:`SurroundingsTables`) and over Model A's patch states (:class:`PatchTables`), the
arrays the numba kernels read."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property, lru_cache

import numpy as np

from ..errors import SchellingError
from ._common import A, B, _composition, _type_index
from .objects import Rule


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

