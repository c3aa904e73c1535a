"""A rule's tables as the lattice kernels read them: one entry per *state of a site*.

The kernels keep each site as one small unsigned integer, its *state*::

    state = 3 k + type        k = the number of the composition (n_A, n_B)

``type`` 0 vacant, 1 A, 2 B; ``(n_A, n_B)`` the A and B agents among its neighbours, numbered
``k = index[n_A, n_B]`` (``n_A + n_B <= n`` for ``n`` neighbours: 45 compositions, so 135
states, one byte, for the Moore neighbourhood). One read of a state gives what a decision
needs, and every table below is indexed by the state itself, so a move's bookkeeping is a few
table look-ups per neighbour, free of branches: a neighbour gaining or losing an agent of type
A or B goes to ``next[dir, state]`` (``dir`` 0: one A more, 1: one A fewer, 2: one B more, 3:
one B fewer), an agent arriving (leaving) adds (subtracts) its type.

The probabilities come from :meth:`schelling.rules.Rule.neighbourhood_tables`, unchanged:

- ``dest[c, state]`` (a vacancy's state, ``c`` the mover's type, 0 for A): the destination
  factor of a factorising rule, with the composition ``(like, unlike)`` the mover has there
  (for a mover standing next to the vacancy the kernel looks up the state with one like
  neighbour fewer, its old site being vacant);
- ``orig[state]`` (an agent's state): its origin factor (for a rule that does not factorise,
  the largest probability of leaving, which the sweep schedule uses to skip agents that cannot
  leave);
- ``comp[state]``, ``dcomp[c, state]`` and ``pair[c, k, k']`` for a rule that does not
  factorise: the composition numbers (the rule's ``(like, unlike)`` numbering) of an origin and
  a destination, and the probability of the move.

Counters (:meth:`KernelTables.counters`): the kernels keep ten sums over the sites up to date
move by move, so they are known at every step without a scan (``tot``, int64; the indices are
``T_*`` below):

- ``W_A``, ``W_B``: vacancies acceptable to some A (B) agent (:data:`ORIGIN_FREE`), or to an A
  (B) agent that may leave and does not stand next to it (:data:`MOVERS`);
- ``U_A``, ``U_B``: A (B) agents for whom the rule's test of contentment fails;
- ``C1_A``, ``C1_B`` (:data:`MOVERS` with a rule that looks at like neighbours): vacancies
  acceptable to an A (B) agent that may leave and stands next to it;
- ``M_A``, ``M_B`` (:data:`MOVERS`): A (B) agents that may leave (origin factor > 0);
- ``UNLIKE``, ``OCCUPIED``: over the agents, the sums of their unlike and of their occupied
  neighbours (twice the unlike and the occupied neighbour pairs: x is their ratio).

``counters(N_A, N_B)[state]`` holds, per state, the first four as 0/1 flags packed in
16-bit fields of column 0 (``W_A + W_B << 16 + U_A << 32 + U_B << 48``), the next four likewise
in column 1, and the state's unlike and occupied neighbours (an agent's) in columns 2 and 3. A
change of a state adds ``F[new] - F[old]`` of the packed columns to a per-move sum, whose 16-bit
fields (each at most ``2 (n + 1)`` in size) are unpacked into ``tot`` once the move is done;
``UNLIKE`` and ``OCCUPIED`` change by twice the mover's own change.

Frozen cities (no move has a positive probability; docs/conventions.md, "Jammed state"), by the
positivity pattern of the rule:

- :data:`ORIGIN_FREE`: every agent may leave; frozen iff ``W = 0`` for both types (exact).
- :data:`MOVERS`: whether a move may happen factorises into "the agent may leave" times "the
  vacancy is acceptable": frozen iff, for each type, no agent may leave or no vacancy is
  acceptable to one that may; decided from ``M``, ``W`` and ``C1``, except when at most ``n``
  agents may leave and the rule looks at like neighbours: then, as always in
- :data:`GENERAL` (positivity does not factorise, e.g. ``rules.logit(0, compare="origin")``),
  the kernel scans the city once ``L*L`` attempts (then twice as many, ...) have gone by
  without a move, and at the end of every chunk. The time of freezing is that of the last
  move, exact in every mode.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from .. import rules as _rules
from ..errors import SchellingError

#: Frozen-detection modes (see the module docstring).
ORIGIN_FREE, MOVERS, GENERAL = 0, 1, 2
#: Indices of the kernels' counters ``tot`` (see the module docstring).
T_W, T_U, T_C1, T_M, T_UNLIKE, T_OCCUPIED = 0, 2, 4, 6, 8, 9
N_TOTALS = 10
#: A rule that does not factorise needs a table over pairs of compositions; above this many
#: compositions (n = 50 neighbours) it would take more than ~30 MB.
MAX_PAIR_COMPOSITIONS = 1326


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class KernelTables:
    """A rule's tables over the states of a site with ``n`` neighbours (module docstring)."""

    n: int
    factorised: bool
    origin_one: bool
    uses_like: bool
    binary: bool
    can_refuse: bool
    mode: int
    has_contentment: bool
    #: index[n_A, n_B]: the composition number k (-1 where n_A + n_B > n); the state's type,
    #: n_A, n_B per state; next[dir, state]
    index: np.ndarray = field(repr=False)
    type_of: np.ndarray = field(repr=False)
    n_A_of: np.ndarray = field(repr=False)
    n_B_of: np.ndarray = field(repr=False)
    next: np.ndarray = field(repr=False)
    dest: np.ndarray = field(repr=False)
    orig: np.ndarray = field(repr=False)
    comp: np.ndarray = field(repr=False)
    dcomp: np.ndarray = field(repr=False)
    pair: np.ndarray = field(repr=False)
    #: positivity: opos[state] an agent may leave; d0[c, state] / d1[c, state] a vacancy is
    #: acceptable to a mover of type c not standing / standing next to it
    opos: np.ndarray = field(repr=False)
    d0: np.ndarray = field(repr=False)
    d1: np.ndarray = field(repr=False)
    #: content[c, like, unlike]: the rule's test of contentment (all ones without one)
    content: np.ndarray = field(repr=False)
    _base: np.ndarray = field(repr=False)
    _cache: dict = field(default_factory=dict, repr=False)

    @property
    def n_states(self) -> int:
        return len(self.type_of)

    @property
    def dtype(self) -> type:
        """The smallest unsigned integer type that holds every state."""
        if self.n_states <= 1 << 8:
            return np.uint8
        return np.uint16 if self.n_states <= 1 << 16 else np.uint32

    @property
    def pair_gate(self) -> np.ndarray:
        """The gate of the random-pair kernel: ``gate[t, c]`` (t the type at the first site
        drawn, c the state of the second) is 0 unless t is an agent's type and c a vacancy's
        state and, for a factorised rule that ignores the mover's own like neighbour, the
        destination factor ``dest[t - 1, c]`` is positive (then it is that factor; else 1).
        ``(3, n_states)`` float64, read-only, cached."""
        out = self._cache.get("gate")
        if out is None:
            vacant = np.arange(self.n_states) % 3 == 0
            gate = np.zeros((3, self.n_states))
            for t in (1, 2):
                factor = self.dest[t - 1] if self.factorised and not self.uses_like \
                    else np.ones(self.n_states)
                gate[t] = np.where(vacant, factor, 0.0)
            out = self._cache.setdefault("gate", _readonly(gate))
        return out

    def counters(self, n_A: int, n_B: int) -> np.ndarray:
        """The counter table for a city of ``n_A`` A and ``n_B`` B agents: ``(n_states, 4)``
        int64 (module docstring; read-only, cached)."""
        key = (min(n_A, self.n + 1), min(n_B, self.n + 1))
        out = self._cache.get(key)
        if out is None:
            flags = self._base.copy()  # (10, n_states): 0/1 per counter, then unlike, occupied
            if self.mode == ORIGIN_FREE:
                flags[T_W:T_W + 2] = self._acceptable_to_some(*key)
            table = np.zeros((self.n_states, 4), dtype=np.int64)
            for col, first in ((0, T_W), (1, T_C1)):
                for k in range(4):
                    table[:, col] += flags[first + k] << (16 * k)
            table[:, 2] = flags[T_UNLIKE]
            table[:, 3] = flags[T_OCCUPIED]
            out = self._cache.setdefault(key, _readonly(table))
        return out

    def neighbour_deltas(self, n_A: int, n_B: int) -> np.ndarray:
        """``delta[dir, state, col] = F[next[dir, state], col] - F[state, col]`` for the packed
        columns of :meth:`counters` (what a neighbour's change adds; read-only, cached)."""
        key = ("delta", min(n_A, self.n + 1), min(n_B, self.n + 1))
        out = self._cache.get(key)
        if out is None:
            F = self.counters(n_A, n_B)
            delta = np.zeros((4, self.n_states, 2), dtype=np.int64)
            for d in range(4):
                delta[d] = F[self.next[d], :2] - F[:, :2]
            out = self._cache.setdefault(key, _readonly(delta))
        return out

    def _acceptable_to_some(self, n_A: int, n_B: int) -> np.ndarray:
        """Every agent may leave: a vacancy is acceptable to some X agent iff one not next to it
        would take it (one exists iff its n_X < N_X) or one next to it would (n_X >= 1)."""
        out = np.zeros((2, self.n_states), dtype=np.int64)
        for c, (N, mine) in enumerate(((n_A, self.n_A_of), (n_B, self.n_B_of))):
            if N == 0:
                continue
            ok = (self.d0[c] & (mine < N)) | self.d1[c] if self.uses_like else self.d0[c]
            out[c] = ok
        return out

    def encode(self, grid: np.ndarray, n_A: np.ndarray, n_B: np.ndarray) -> np.ndarray:
        """The states of sites of types ``grid`` with ``n_A``, ``n_B`` neighbours (NumPy)."""
        return (3 * self.index[n_A, n_B] + grid).astype(self.dtype)


def _factor_grids(rule: _rules.Rule, n: int) -> tuple[np.ndarray, np.ndarray]:
    """origin[c, like, unlike], destination[c, like, unlike] from the rule's scalar factors, for
    neighbourhoods too large for a pair table (the same numbers as
    ``rule.neighbourhood_tables(n)``)."""
    rule.check_size("the number of neighbours", n)
    origin = np.zeros((2, n + 1, n + 1))
    destination = np.zeros((2, n + 1, n + 1))
    for c in (0, 1):
        for like in range(n + 1):
            for unlike in range(n + 1 - like):
                origin[c, like, unlike] = rule.origin_factor(c, like, unlike)
                destination[c, like, unlike] = rule.destination_factor(c, like, unlike)
    if not (np.all((origin >= 0) & (origin <= 1)) and np.all((destination >= 0)
                                                             & (destination <= 1))):
        raise SchellingError(f"{rule} gives probabilities outside [0, 1]")
    return origin, destination


def _contentment(rule: _rules.Rule, n: int) -> tuple[np.ndarray, bool]:
    try:
        crit = rule.contentment()
    except SchellingError:
        return np.ones((2, n + 1, n + 1), dtype=np.uint8), False
    out = np.ones((2, n + 1, n + 1), dtype=np.uint8)
    for c in (0, 1):  # every pair of counts up to n, possible or not (as rules' tables)
        for like in range(n + 1):
            for unlike in range(n + 1):
                out[c, like, unlike] = crit.satisfied(c, like, unlike)
    return out, True


def _rule_grids(rule: _rules.Rule, n: int) -> tuple:
    """The rule's origin, destination and pair tables over ``n`` neighbours, with its flags."""
    n_comp = (n + 1) * (n + 2) // 2
    if n_comp <= MAX_PAIR_COMPOSITIONS:
        st = rule.neighbourhood_tables(n)
        origin, destination, pair = st.origin, st.destination, st.pair
        index, factorised = st.index, st.factorises
        uses_like, binary, can_refuse = st.destination_uses_like, st.binary, st.can_refuse
        origin_one = st.origin_trivial
    elif rule.factorises:
        origin, destination = _factor_grids(rule, n)
        pair, index, factorised = np.zeros((2, 1, 1)), None, True
        valid = np.add.outer(np.arange(n + 1), np.arange(n + 1)) <= n
        uses_like = bool(np.any(destination != destination[:, :1, :]))
        probs = np.concatenate([origin[:, valid].ravel(), destination[:, valid].ravel()])
        binary = bool(np.all((probs == 0) | (probs == 1)))
        can_refuse = bool(np.any(origin[:, valid] == 0) or np.any(destination[:, valid] == 0))
        origin_one = bool(np.all(origin[:, valid] == 1))
    else:
        raise SchellingError(
            f"{rule} does not factorise into origin times destination: on the lattice it needs "
            f"a table over pairs of neighbourhoods, too large for {n} neighbours (at most 50: "
            f"a smaller radius)")
    return (origin, destination, pair, index, factorised, uses_like, binary, can_refuse,
            origin_one)


def _state_space(n: int) -> tuple:
    """The site states ``3 k + type`` over the compositions k = (n_A, n_B), and the state
    each one becomes when a neighbour arrives or leaves."""
    # the states: 3 k + type over the compositions k = (n_A, n_B)
    counts = np.array([(a, b) for a in range(n + 1) for b in range(n + 1 - a)], dtype=np.int64)
    kidx = -np.ones((n + 1, n + 1), dtype=np.int64)
    kidx[counts[:, 0], counts[:, 1]] = np.arange(len(counts))
    n_states = 3 * len(counts)
    state = np.arange(n_states, dtype=np.int64)
    t = state % 3
    nA = counts[state // 3, 0]
    nB = counts[state // 3, 1]
    nxt = np.empty((4, n_states), dtype=np.int64)
    for d, (da, db) in enumerate(((1, 0), (-1, 0), (0, 1), (0, -1))):
        a2, b2 = nA + da, nB + db
        ok = (a2 >= 0) & (b2 >= 0) & (a2 + b2 <= n)
        nxt[d] = np.where(ok, 3 * kidx[np.clip(a2, 0, n), np.clip(b2, 0, n)] + t, state)
    return kidx, n_states, t, nA, nB, nxt


@lru_cache(maxsize=128)
def kernel_tables(rule: _rules.Rule, n: int) -> KernelTables:
    """The kernel tables of ``rule`` on a lattice with ``n`` neighbours (cached)."""
    (origin, destination, pair, index, factorised, uses_like, binary, can_refuse,
     origin_one) = _rule_grids(rule, n)
    kidx, n_states, t, nA, nB, nxt = _state_space(n)
    isA, isB, vac = t == 1, t == 2, t == 0
    # (like, unlike) of an agent's state, as origin; of a vacancy, for a mover of type c
    like_o = np.where(isA, nA, nB)
    unlike_o = np.where(isA, nB, nA)
    agent = isA | isB
    like_d = np.stack([nA, nB])
    unlike_d = np.stack([nB, nA])

    orig = np.where(agent, origin[np.where(isA, 0, 1), like_o, unlike_o], 0.0)
    dest = np.where(vac, destination[np.arange(2)[:, None], like_d, unlike_d], 0.0)
    if factorised:
        comp = np.zeros(n_states, dtype=np.int64)
        dcomp = np.zeros((2, n_states), dtype=np.int64)
        opos_grid = origin > 0
        dpos_grid = destination > 0
        pair = np.zeros((2, 1, 1))
        mode_factorises = True
    else:
        comp = np.where(agent, index[like_o, unlike_o], 0)
        dcomp = np.where(vac, index[like_d, unlike_d], 0)
        positive = pair > 0
        o_any, d_any = positive.any(axis=2), positive.any(axis=1)
        mode_factorises = bool(np.all(positive == (o_any[:, :, None] & d_any[:, None, :])))
        comps = np.flatnonzero(index.ravel() >= 0)
        opos_grid = np.zeros((2, n + 1, n + 1), dtype=bool)
        dpos_grid = np.zeros((2, n + 1, n + 1), dtype=bool)
        for c in (0, 1):
            opos_grid[c].ravel()[comps] = o_any[c, index.ravel()[comps]]
            dpos_grid[c].ravel()[comps] = d_any[c, index.ravel()[comps]]
    opos = agent & opos_grid[np.where(isA, 0, 1), like_o, unlike_o]
    d0 = vac[None, :] & dpos_grid[np.arange(2)[:, None], like_d, unlike_d]
    d1 = (vac[None, :] & (like_d >= 1)
          & dpos_grid[np.arange(2)[:, None], np.maximum(like_d - 1, 0), unlike_d])
    valid_comp = np.add.outer(np.arange(n + 1), np.arange(n + 1)) <= n
    if not mode_factorises:
        mode = GENERAL
        if uses_like:
            raise SchellingError(
                f"{rule}: the lattice cannot use a rule whose positive moves do not factorise "
                f"into origin times destination and that looks at the destination's like "
                f"neighbours")
    elif np.all(opos_grid[:, valid_comp]):
        mode = ORIGIN_FREE
    else:
        mode = MOVERS

    content, has_content = _contentment(rule, n)
    bad = 1 - content.astype(np.int64)
    base = np.zeros((N_TOTALS, n_states), dtype=np.int64)
    if mode == MOVERS:
        base[T_W:T_W + 2] = d0
        base[T_M] = opos & isA
        base[T_M + 1] = opos & isB
        if uses_like:
            base[T_C1:T_C1 + 2] = d1
    base[T_U] = np.where(isA, bad[0, nA, nB], 0)
    base[T_U + 1] = np.where(isB, bad[1, nB, nA], 0)
    base[T_UNLIKE] = np.where(agent, unlike_o, 0)
    base[T_OCCUPIED] = np.where(agent, nA + nB, 0)
    ro = _readonly
    return KernelTables(
        n=n, factorised=bool(factorised), origin_one=bool(origin_one),
        uses_like=bool(uses_like), binary=bool(binary), can_refuse=bool(can_refuse), mode=mode,
        has_contentment=has_content, index=ro(kidx), type_of=ro(t), n_A_of=ro(nA),
        n_B_of=ro(nB), next=ro(nxt),
        dest=ro(np.ascontiguousarray(dest, dtype=np.float64)),
        orig=ro(np.ascontiguousarray(orig, dtype=np.float64)),
        comp=ro(np.ascontiguousarray(comp, dtype=np.int64)),
        dcomp=ro(np.ascontiguousarray(dcomp, dtype=np.int64)),
        pair=ro(np.ascontiguousarray(pair, dtype=np.float64)),
        opos=ro(opos.astype(np.uint8)), d0=ro(d0), d1=ro(d1),
        content=ro(content), _base=ro(base))
