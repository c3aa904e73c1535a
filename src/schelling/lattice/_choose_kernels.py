"""numba kernel of the ``destination="choose"`` reading of Gauvin et al.'s rule (private).

Gauvin, Vannimenus & Nadal, EPJB 70, 293 (2009), section 2: a randomly chosen agent moves to
"a vacancy where it would be satisfied". This kernel reads it as: a step draws an agent
uniformly; let M be the set of vacancies where it would be satisfied (its neighbours counted
after the move, so its old site is vacant: a vacancy next to it has one like neighbour fewer
for it); if M is not empty the agent moves to a vacancy drawn uniformly from M, else it stays.
One unit of time is N_agents steps (one attempt per agent on average: their Monte Carlo step).

Exact and O(1) a step. For each type X the kernel keeps the set S_X of vacancies that satisfy
an X agent *not* standing next to them (``d0[X, state]``), as an indexable set (``members[X,
:size[X]]``, ``where[X, site]`` its index or -1): insertion, deletion (swap with the last) and a
uniform draw are O(1). A move changes the neighbour counts of the mover's old and new sites and
of their <= 2 x 8 neighbours, and only those, so only their membership is re-evaluated, in the
order old site, its neighbours (in the order of the offsets), new site, its neighbours, each site
once (the order of the set's entries is part of what the reference reproduces). The mover's
own set is then exactly

    M = B + (S_X minus the vacancies next to it),

where B (in the order of the neighbour offsets) are the <= 8 vacancies next to it that satisfy
it once it is discounted (``d1[X, state]``). With b = |B| and m0 = |S_X| minus the number of
S_X's entries next to it, one draw k = int(u (b + m0)) picks B[k] if k < b, else the
(k - b)-th entry of S_X that is not next to it: the index is shifted past the (sorted) indices
of the excluded entries, so the choice is uniform over M with one draw and no rejection.

Frozen: no agent has a non-empty M. For the gauvin rule a discounted vacancy that satisfies the
mover also satisfies an agent not next to it (``d1 <= d0``, checked by the caller), so M is
empty for every X agent if S_X is empty; it is not empty for any X agent if |S_X| exceeds the
number of neighbours n (at most n of its entries stand next to the agent); otherwise every X
agent not next to S_X's first entry can move there, and the <= n agents next to it are checked
one by one (b + m0 > 0). Exact, and checked after every
move. Random numbers: ``rng.random()`` only, the agent ``int(u N)`` then (if M is not empty) the
destination; ``tests/lattice/test_choose.py`` has a pure-Python step drawing the same numbers.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._kernels import _move, _site


@njit(cache=True)
def build_sets(cell, d0, members, where, size):
    """Fill the sets S_0, S_1 from scratch: the vacancies satisfying type X, in site order."""
    n = cell.shape[0]
    size[0] = 0
    size[1] = 0
    for s in range(n):
        where[0, s] = -1
        where[1, s] = -1
    for X in range(2):
        for s in range(n):
            c = cell[s]
            if c % 3 == 0 and d0[X, c]:
                members[X, size[X]] = s
                where[X, s] = size[X]
                size[X] += 1


@njit(cache=True, inline="always")
def _neighbours(c, L, periodic, dy, dx, doff, radius, out):
    """The neighbour sites of c into ``out`` (offset order, none beyond a free edge); returns
    how many."""
    y0 = c // L
    x0 = c - y0 * L
    m = 0
    if radius <= y0 and y0 < L - radius and radius <= x0 and x0 < L - radius:
        for k in range(dy.shape[0]):
            out[m] = c + doff[k]
            m += 1
        return m
    for k in range(dy.shape[0]):
        u = _site(y0 + dy[k], x0 + dx[k], L, periodic)
        if u >= 0:
            out[m] = u
            m += 1
    return m


@njit(cache=True, inline="always")
def _options(cell, i, X, L, periodic, dy, dx, doff, radius, d1, where, bsites, excl, nb):
    """The mover at site i (type X) and its vacancies: fills ``bsites[:b]`` (neighbouring
    vacancies satisfying it, discounted) and ``excl[:e]`` (the set indices of S_X's entries
    next to it); returns (b, e). Its options number b + size[X] - e."""
    b = 0
    e = 0
    for k in range(_neighbours(i, L, periodic, dy, dx, doff, radius, nb)):
        u = nb[k]
        cu = cell[u]
        if cu % 3 != 0:
            continue
        if where[X, u] >= 0:
            excl[e] = where[X, u]
            e += 1
        if d1[X, cu]:
            bsites[b] = u
            b += 1
    return b, e


@njit(cache=True, inline="always")
def _update_site(cell, d0, members, where, size, u):
    """Re-evaluate the membership of site u in both sets (remove: swap in the last entry;
    insert: append)."""
    c = cell[u]
    for X in range(2):
        now = c % 3 == 0 and d0[X, c]
        idx = where[X, u]
        if idx >= 0 and not now:
            last = members[X, size[X] - 1]
            members[X, idx] = last
            where[X, last] = idx
            where[X, u] = -1
            size[X] -= 1
        elif idx < 0 and now:
            members[X, size[X]] = u
            where[X, u] = size[X]
            size[X] += 1


@njit(cache=True)
def can_move(cell, n_of_type, L, periodic, dy, dx, radius, d1, members, where, size):
    """Is there an agent with a satisfying vacancy (a non-empty M)? Exact (module docstring;
    assumes d1 <= d0)."""
    nk = dy.shape[0]
    return _can_move(cell, n_of_type, L, periodic, dy, dx, dy * L + dx, radius, d1, members,
                     where, size, np.empty(nk, dtype=np.int64), np.empty(nk, dtype=np.int64),
                     np.empty(nk, dtype=np.int64), np.empty(nk, dtype=np.int64))


@njit(cache=True)
def _can_move(cell, n_of_type, L, periodic, dy, dx, doff, radius, d1, members, where, size,
              bsites, excl, nb, nb2):
    nk = dy.shape[0]
    for X in range(2):
        s = size[X]
        if n_of_type[X] == 0 or s == 0:
            continue
        if s > nk:
            return True
        m = _neighbours(members[X, 0], L, periodic, dy, dx, doff, radius, nb2)
        near = 0
        for k in range(m):
            if cell[nb2[k]] % 3 == X + 1:
                near += 1
        if n_of_type[X] > near:
            return True
        for k in range(m):
            u = nb2[k]
            if cell[u] % 3 == X + 1:
                b, e = _options(cell, u, X, L, periodic, dy, dx, doff, radius, d1, where,
                                bsites, excl, nb)
                if b + s - e > 0:
                    return True
    return False


@njit(cache=True)
def run_choose(cell, tot, pos, members, where, size, n_of_type, stamp, L, periodic, dy, dx,
               radius, nxt, F, dF, d0, d1, track_movers, n_steps, rng):
    """``n_steps`` steps of the choose reading (module docstring).

    ``pos[a]``: the site of agent a (updated as it moves); ``cell``, ``tot`` as in
    :mod:`._kernels` (kept by its ``_move``); ``stamp``: int64 per site, scratch (marks the
    sites already re-evaluated after a move; reset here). Returns ``(accepted, steps_done,
    frozen)``: the run stops at the move after which no agent has a satisfying vacancy
    (``steps_done`` counts the steps up to it); ``steps_done < n_steps`` only if frozen.
    """
    nk = dy.shape[0]
    n_agents = pos.shape[0]
    doff = dy * L + dx
    bsites = np.empty(nk, dtype=np.int64)
    excl = np.empty(nk, dtype=np.int64)
    nb = np.empty(nk, dtype=np.int64)
    nb2 = np.empty(nk, dtype=np.int64)
    accepted = 0
    stamp[:] = 0
    for step in range(n_steps):
        a = int(rng.random() * n_agents)
        i = pos[a]
        t = cell[i] % 3
        X = t - 1
        b, e = _options(cell, i, X, L, periodic, dy, dx, doff, radius, d1, where, bsites, excl,
                        nb)
        total = b + size[X] - e
        if total == 0:
            continue
        k = int(rng.random() * total)
        if k < b:
            j = bsites[k]
        else:
            idx = k - b
            for p in range(1, e):  # sort the excluded indices (at most 8)
                v = excl[p]
                q = p - 1
                while q >= 0 and excl[q] > v:
                    excl[q + 1] = excl[q]
                    q -= 1
                excl[q + 1] = v
            for p in range(e):
                if excl[p] <= idx:
                    idx += 1
                else:
                    break
            j = members[X, idx]
        _move(cell, tot, i, j, t, L, periodic, dy, dx, doff, radius, nxt, F, dF, track_movers)
        pos[a] = j
        accepted += 1
        # the sites whose counts changed: i, its neighbours, j, its neighbours, each once
        mark = accepted  # a fresh mark per move
        for c in (i, j):
            if stamp[c] != mark:
                stamp[c] = mark
                _update_site(cell, d0, members, where, size, c)
            for kk in range(_neighbours(c, L, periodic, dy, dx, doff, radius, nb)):
                u = nb[kk]
                if stamp[u] != mark:
                    stamp[u] = mark
                    _update_site(cell, d0, members, where, size, u)
        if (size[0] > nk and n_of_type[0] > 0) or (size[1] > nk and n_of_type[1] > 0):
            continue  # some agent has an option (the first test of _can_move, without a call)
        if not _can_move(cell, n_of_type, L, periodic, dy, dx, doff, radius, d1, members,
                         where, size, bsites, excl, nb, nb2):
            return accepted, step + 1, True
    return accepted, n_steps, False
