"""numba kernels of the lattice model (private: the public API never shows numba).

A city is one flat array ``cell`` over the L*L sites (site s = y*L + x), each entry the site's
*state* (:mod:`._tables`): ``3 k + type`` (type 0 vacant, 1 A, 2 B; k the number of the
composition ``(n_A, n_B)`` of its neighbours), kept up to date move by move, so an attempt
costs one read per site drawn, and a move a read-modify-write per neighbour. ``tot``
(int64[10]) holds the counters of :mod:`._tables` (acceptable vacancies, unhappy agents, agents
that may leave, neighbour pairs), kept up to date by table look-ups as the cells change.

Random numbers: every draw is ``rng.random()`` (a double in [0, 1)), an index below n is
``int(u * n)``; a move whose probability p is strictly between 0 and 1 draws one more and is
made iff it is below p. :mod:`.reference` makes the same calls in the same order, so the two
agree number for number when fed generators in the same state.
"""

from __future__ import annotations

import numpy as np
from numba import njit

ORIGIN_FREE, MOVERS, GENERAL = 0, 1, 2
ALIVE, FROZEN, UNKNOWN = 0, 1, 2
MASK32 = (1 << 32) - 1

# ---- geometry --------------------------------------------------------------------------


@njit(cache=True, inline="always")
def _site(y, x, L, periodic):
    """Site (y, x), wrapped if periodic (|offset| < L), or -1 beyond a free edge."""
    if periodic:
        if y < 0:
            y += L
        elif y >= L:
            y -= L
        if x < 0:
            x += L
        elif x >= L:
            x -= L
    elif y < 0 or y >= L or x < 0 or x >= L:
        return -1
    return y * L + x


@njit(cache=True, inline="always")
def _adjacent(i, j, L, periodic, radius, moore):
    """Is site i a neighbour of site j?"""
    ddy = abs(i // L - j // L)
    ddx = abs(i % L - j % L)
    if periodic:
        if 2 * ddy > L:
            ddy = L - ddy
        if 2 * ddx > L:
            ddx = L - ddx
    if moore:
        return max(ddy, ddx) <= radius
    return ddy + ddx <= radius


@njit(cache=True)
def encode(grid, L, periodic, dy, dx, index, cell):
    """Fill ``cell`` from ``grid`` (0 vacant, 1 A, 2 B): each site's state ``3 index[n_A, n_B]
    + type``."""
    n = L * L
    nA = np.zeros(n, dtype=np.int64)
    nB = np.zeros(n, dtype=np.int64)
    for s in range(n):
        t = grid[s]
        if t == 0:
            continue
        y0 = s // L
        x0 = s - y0 * L
        for k in range(dy.shape[0]):
            u = _site(y0 + dy[k], x0 + dx[k], L, periodic)
            if u >= 0:
                if t == 1:
                    nA[u] += 1
                else:
                    nB[u] += 1
    for s in range(n):
        cell[s] = 3 * index[nA[s], nB[s]] + grid[s]


@njit(cache=True)
def totals(cell, F):
    """The counters from scratch: the sums over the sites of the fields of ``F[cell]``."""
    tot = np.zeros(10, dtype=np.int64)
    for s in range(cell.shape[0]):
        c = cell[s]
        for col in range(2):
            v = F[c, col]
            for k in range(4):
                tot[4 * col + k] += (v >> (16 * k)) & 0xFFFF
        tot[8] += F[c, 2]
        tot[9] += F[c, 3]
    return tot


@njit(cache=True, inline="always")
def _unpack_add(tot, first, D):
    """Add the four signed 16-bit fields of the per-move sum D to tot[first:first + 4]."""
    for k in range(4):
        f = ((D + 0x8000) & 0xFFFF) - 0x8000
        tot[first + k] += f
        D = (D - f) >> 16


# ---- frozen cities ------------------------------------------------------------------------


@njit(cache=True)
def _verdict(mode, uses_like, n_nb, w_A, w_B, c1_A, c1_B, m_A, m_B):
    """ALIVE, FROZEN or UNKNOWN, from the counters alone (see :mod:`._tables`)."""
    if mode == GENERAL:
        return UNKNOWN
    if mode == ORIGIN_FREE:
        return FROZEN if w_A == 0 and w_B == 0 else ALIVE
    out = FROZEN
    for X in range(2):
        m = m_A if X == 0 else m_B
        if m == 0:
            continue
        w = w_A if X == 0 else w_B
        if not uses_like:
            if w > 0:
                return ALIVE
            continue
        if w > 0 and m > n_nb:
            return ALIVE
        if w == 0 and (c1_A if X == 0 else c1_B) == 0:
            continue
        out = UNKNOWN
    return out


@njit(cache=True)
def verdict(tot, mode, uses_like, n_nb):
    """:func:`_verdict` of the counters ``tot``."""
    return _verdict(mode, uses_like, n_nb, tot[0], tot[1], tot[4], tot[5], tot[6], tot[7])


@njit(cache=True)
def acceptable_exact(cell, L, periodic, dy, dx, opos, d0, d1, comp, dcomp, pair, mode,
                     uses_like):
    """(W_A, W_B) counted from scratch: the vacancies to which some A (B) agent that may leave
    would move with a positive probability. The city is frozen iff both are 0."""
    n = L * L
    nk = dy.shape[0]
    W = np.zeros(2, dtype=np.int64)
    movers = np.zeros(2, dtype=np.int64)
    if mode == GENERAL:
        nc = pair.shape[1]
        present = np.zeros((2, nc), dtype=np.bool_)
        for s in range(n):
            t = cell[s] % 3
            if t != 0:
                present[t - 1, comp[cell[s]]] = True
        ok = np.zeros((2, nc), dtype=np.bool_)
        for X in range(2):
            for k in range(nc):
                if present[X, k]:
                    for k2 in range(nc):
                        if pair[X, k, k2] > 0.0:
                            ok[X, k2] = True
        for s in range(n):
            c = cell[s]
            if c % 3 == 0:
                for X in range(2):
                    if ok[X, dcomp[X, c]]:
                        W[X] += 1
        return W
    for s in range(n):
        c = cell[s]
        if opos[c]:
            movers[(c % 3) - 1] += 1
    for s in range(n):
        c = cell[s]
        if c % 3 != 0:
            continue
        near0 = 0
        near1 = 0
        if uses_like:
            y0 = s // L
            x0 = s - y0 * L
            for k in range(nk):
                u = _site(y0 + dy[k], x0 + dx[k], L, periodic)
                if u >= 0 and opos[cell[u]]:
                    if cell[u] % 3 == 1:
                        near0 += 1
                    else:
                        near1 += 1
        for X in range(2):
            near = near0 if X == 0 else near1
            if (d0[X, c] and movers[X] > near) or (uses_like and d1[X, c] and near > 0):
                W[X] += 1
    return W


# ---- moves ------------------------------------------------------------------------------


@njit(cache=True, inline="always")
def _move(cell, tot, i, j, t, L, periodic, dy, dx, doff, radius, nxt, F, dF, track_movers):
    """The agent of type t at site i moves to the vacancy j: update the states of i, j and
    their neighbours, and the counters ``tot`` (:func:`run_pairs` has the same code written
    out, for speed)."""
    D0 = 0  # per-move sums of F[new] - F[old], packed (see _tables)
    D1 = 0
    ci = np.int64(cell[i])
    nk = dy.shape[0]
    for side in range(2):
        if side == 0:
            c = j
            d = 0 if t == 1 else 2  # next[d]: one more agent of type t
            old = np.int64(cell[j])
            new = old + t
        else:
            c = i
            d = 1 if t == 1 else 3  # one fewer
            old = np.int64(cell[i])
            new = old - t
        cell[c] = new
        D0 += F[new, 0] - F[old, 0]
        if track_movers:
            D1 += F[new, 1] - F[old, 1]
        y0 = c // L
        x0 = c - y0 * L
        interior = radius <= y0 and y0 < L - radius and radius <= x0 and x0 < L - radius
        for k in range(nk):
            if interior:
                u = c + doff[k]
            else:
                u = _site(y0 + dy[k], x0 + dx[k], L, periodic)
                if u < 0:
                    continue
            old = np.int64(cell[u])
            cell[u] = nxt[d, old]
            D0 += dF[d, old, 0]
            if track_movers:
                D1 += dF[d, old, 1]
    _unpack_add(tot, 0, D0)
    if track_movers:
        _unpack_add(tot, 4, D1)
    # the mover's pairs: its neighbours' entries change by as much as its own
    cj = np.int64(cell[j])
    tot[8] += 2 * (F[cj, 2] - F[ci, 2])
    tot[9] += 2 * (F[cj, 3] - F[ci, 3])


@njit(cache=True, inline="always")
def _probability(ci, cj, t, adjacent, nxt, dest, orig, comp, dcomp, pair, factorised,
                 origin_one):
    """The probability that the agent of state ci (type t) moves to the vacancy of state cj
    (``adjacent``: it stands next to it, so it has one like neighbour fewer there)."""
    if adjacent:
        cj = nxt[1 if t == 1 else 3, cj]
    if factorised:
        p = dest[t - 1, cj]
        if not origin_one:
            p *= orig[ci]
        return p
    return pair[t - 1, comp[ci], dcomp[t - 1, cj]]


@njit(cache=True)
def move_probability(cell, i, j, L, periodic, radius, moore, nxt, dest, orig, comp, dcomp,
                     pair, factorised, origin_one, uses_like):
    """The engine's probability of the move i -> j (0 unless i holds an agent and j is
    vacant): what :func:`run_pairs` and :func:`run_sweeps` decide with, for the tests."""
    ci = np.int64(cell[i])
    cj = np.int64(cell[j])
    t = ci % 3
    if t == 0 or cj % 3 != 0:
        return 0.0
    adjacent = uses_like and _adjacent(i, j, L, periodic, radius, moore)
    return _probability(ci, cj, t, adjacent, nxt, dest, orig, comp, dcomp, pair, factorised,
                        origin_one)


@njit(cache=True)
def run_pairs(cell, tot, L, periodic, dy, dx, radius, moore, nxt, dest, orig, comp, dcomp,
              pair, F, dF, opos, d0, d1, factorised, origin_one, uses_like, binary, mode,
              n_attempts, rng, gate):
    """``n_attempts`` steps of the random-pair schedule; docs/conventions.md, "Lattice rules".

    A step draws site i then site j, uniformly; if i holds an agent of type t and j is vacant,
    the agent moves with probability p (the rule's, with the counts the mover would
    have at j: one like neighbour fewer if it stands next to j and the rule looks at like
    neighbours); p strictly between 0 and 1 draws one more number. The run stops at the move
    that freezes the city (no move left with p > 0): at once where the counters decide it, else
    (:data:`UNKNOWN`) by a scan of the city (:func:`acceptable_exact`) after ``L*L`` idle
    attempts, then twice as many, ..., and at the end; the attempts after the freezing move are
    then not counted, as if it had stopped there.

    ``gate[type of i, state of j]`` (``KernelTables.pair_gate``) is 0 wherever the attempt
    cannot move, so one well-predicted branch drops most attempts (the rest are decided as
    before).

    Returns ``(accepted, attempts_done, frozen)``; ``attempts_done < n_attempts`` only if frozen.
    """
    n = L * L
    nk = dy.shape[0]
    doff = dy * L + dx  # neighbour offsets in the flat index, away from the edges
    track_movers = mode == MOVERS
    # The counters live in registers, and the move is written out below instead of calling
    # _move (which the sweeps use): calling it here, inlined by numba or not, costs 20-40% of
    # the speed (measured with benchmarks/bench_lattice.py).
    w_A, w_B, u_A, u_B = tot[0], tot[1], tot[2], tot[3]
    c1_A, c1_B, m_A, m_B = tot[4], tot[5], tot[6], tot[7]
    unlike_sum, occupied_sum = tot[8], tot[9]
    accepted = 0
    last = -1
    unknown = False
    idle_limit = n
    frozen = False
    done = n_attempts
    # Binary rules (every p is 0 or 1) draw nothing but the sites, so the sites of the next
    # attempt can be drawn and read before this one is decided: its unpredictable branches then
    # no longer hold up the memory reads (1.3-1.7x). Other rules draw in attempt order.
    lookahead = binary
    i_next = j_next = 0
    ci_next = cj_next = np.int64(0)
    if lookahead and n_attempts > 0:
        i_next = int(rng.random() * n)
        j_next = int(rng.random() * n)
        ci_next = np.int64(cell[i_next])
        cj_next = np.int64(cell[j_next])
    for att in range(n_attempts):
        if unknown and att - last > idle_limit:
            _store(tot, w_A, w_B, u_A, u_B, c1_A, c1_B, m_A, m_B, unlike_sum, occupied_sum)
            W = acceptable_exact(cell, L, periodic, dy, dx, opos, d0, d1, comp, dcomp, pair,
                                 mode, uses_like)
            if W[0] == 0 and W[1] == 0:
                return accepted, last + 1, True
            idle_limit *= 2
        if lookahead:
            i = i_next
            j = j_next
            ci = ci_next
            cj = cj_next
            if att + 1 < n_attempts:
                i_next = int(rng.random() * n)
                j_next = int(rng.random() * n)
                ci_next = np.int64(cell[i_next])
                cj_next = np.int64(cell[j_next])
        else:
            i = int(rng.random() * n)
            j = int(rng.random() * n)
            ci = np.int64(cell[i])
            cj = np.int64(cell[j])
        t = ci % 3
        # one branch instead of three (mover? vacancy? p > 0?): taken by most attempts, so well
        # predicted; the three, each taken at random, cost a mispredicted branch an attempt
        if gate[t, cj] <= 0.0:
            continue
        if uses_like and _adjacent(i, j, L, periodic, radius, moore):
            cj = nxt[1 if t == 1 else 3, cj]  # one like neighbour fewer: the mover's old site
        # the probability, written out (as in _probability: numba's inlining costs a third)
        if factorised:
            p = dest[t - 1, cj]
            if not origin_one:
                p *= orig[ci]
        else:
            p = pair[t - 1, comp[ci], dcomp[t - 1, cj]]
        if p <= 0.0:
            continue
        if p < 1.0 and rng.random() >= p:
            continue
        # the move i -> j: every change of a cell adds F[new] - F[old] (packed, see _tables)
        accepted += 1
        D0 = 0
        D1 = 0
        for side in range(2):
            if side == 0:
                c = j
                d = 0 if t == 1 else 2  # nxt[d]: one more agent of type t
                old = np.int64(cell[j])
                new = old + t
            else:
                c = i
                d = 1 if t == 1 else 3  # one fewer
                old = np.int64(cell[i])
                new = old - t
            cell[c] = new
            D0 += F[new, 0] - F[old, 0]
            if track_movers:
                D1 += F[new, 1] - F[old, 1]
            y0 = c // L
            x0 = c - y0 * L
            interior = radius <= y0 and y0 < L - radius and radius <= x0 and x0 < L - radius
            for k in range(nk):
                if interior:
                    u = c + doff[k]
                else:
                    yy = y0 + dy[k]
                    xx = x0 + dx[k]
                    if periodic:
                        if yy < 0:
                            yy += L
                        elif yy >= L:
                            yy -= L
                        if xx < 0:
                            xx += L
                        elif xx >= L:
                            xx -= L
                    elif yy < 0 or yy >= L or xx < 0 or xx >= L:
                        continue
                    u = yy * L + xx
                old = np.int64(cell[u])
                cell[u] = nxt[d, old]
                D0 += dF[d, old, 0]
                if track_movers:
                    D1 += dF[d, old, 1]
        f = ((D0 + 0x8000) & 0xFFFF) - 0x8000
        w_A += f
        D0 = (D0 - f) >> 16
        f = ((D0 + 0x8000) & 0xFFFF) - 0x8000
        w_B += f
        D0 = (D0 - f) >> 16
        f = ((D0 + 0x8000) & 0xFFFF) - 0x8000
        u_A += f
        u_B += (D0 - f) >> 16
        if track_movers:
            f = ((D1 + 0x8000) & 0xFFFF) - 0x8000
            c1_A += f
            D1 = (D1 - f) >> 16
            f = ((D1 + 0x8000) & 0xFFFF) - 0x8000
            c1_B += f
            D1 = (D1 - f) >> 16
            f = ((D1 + 0x8000) & 0xFFFF) - 0x8000
            m_A += f
            m_B += (D1 - f) >> 16
        cn = np.int64(cell[j])  # the mover's pairs: its neighbours' change as much as its own
        unlike_sum += 2 * (F[cn, 2] - F[ci, 2])
        occupied_sum += 2 * (F[cn, 3] - F[ci, 3])
        last = att
        if lookahead:  # the move may have changed the next attempt's sites
            ci_next = np.int64(cell[i_next])
            cj_next = np.int64(cell[j_next])
        if mode == ORIGIN_FREE:
            if w_A == 0 and w_B == 0:
                frozen = True
                done = att + 1
                break
        else:
            v = _verdict(mode, uses_like, nk, w_A, w_B, c1_A, c1_B, m_A, m_B)
            if v == FROZEN:
                frozen = True
                done = att + 1
                break
            unknown = v == UNKNOWN
            idle_limit = n
    _store(tot, w_A, w_B, u_A, u_B, c1_A, c1_B, m_A, m_B, unlike_sum, occupied_sum)
    if unknown and not frozen:
        W = acceptable_exact(cell, L, periodic, dy, dx, opos, d0, d1, comp, dcomp, pair, mode,
                             uses_like)
        if W[0] == 0 and W[1] == 0:
            return accepted, last + 1, True
    return accepted, done, frozen


@njit(cache=True)
def _store(tot, w_A, w_B, u_A, u_B, c1_A, c1_B, m_A, m_B, unlike_sum, occupied_sum):
    tot[0] = w_A
    tot[1] = w_B
    tot[2] = u_A
    tot[3] = u_B
    tot[4] = c1_A
    tot[5] = c1_B
    tot[6] = m_A
    tot[7] = m_B
    tot[8] = unlike_sum
    tot[9] = occupied_sum


@njit(cache=True)
def run_sweeps(cell, tot, pos, order, empties, L, periodic, dy, dx, radius, moore, nxt, dest,
               orig, comp, dcomp, pair, F, dF, opos, d0, d1, factorised, origin_one, uses_like,
               mode, n_sweeps, rng, moves):
    """``n_sweeps`` sweeps of the sweep schedule.

    ``pos[a]``: site of agent a; ``order``: the activation order (shuffled in place, Fisher-
    Yates, at the start of each sweep); ``empties``: the vacant sites (any order). In a sweep
    every agent is activated once; one that may leave (``orig[cell] > 0``) draws the vacancy
    ``empties[int(u * n_empty)]`` and moves there with the rule's probability (p strictly
    between 0 and 1 draws one more number); the slot then holds its old site. ``moves[k]``
    gets the moves of sweep k.

    Returns ``(sweeps_done, frozen)``: the city is checked at the start and at the end of every
    sweep (from the counters, or by a scan where they cannot tell) and the run stops at the end
    of the sweep after which no move is possible.
    """
    n_agents = pos.shape[0]
    n_empty = empties.shape[0]
    doff = dy * L + dx
    track_movers = mode == MOVERS
    n_nb = dy.shape[0]
    for sw in range(-1, n_sweeps):
        if sw >= 0:
            for k in range(n_agents - 1, 0, -1):
                r = int(rng.random() * (k + 1))
                tmp = order[k]
                order[k] = order[r]
                order[r] = tmp
            m = 0
            for q in range(n_agents):
                agent = order[q]
                s = pos[agent]
                ci = np.int64(cell[s])
                if orig[ci] <= 0.0:
                    continue
                t = ci % 3
                e_idx = int(rng.random() * n_empty)
                e = empties[e_idx]
                cj = np.int64(cell[e])
                adjacent = uses_like and _adjacent(s, e, L, periodic, radius, moore)
                p = _probability(ci, cj, t, adjacent, nxt, dest, orig, comp, dcomp, pair,
                                 factorised, origin_one)
                if p <= 0.0:
                    continue
                if p < 1.0 and rng.random() >= p:
                    continue
                _move(cell, tot, s, e, t, L, periodic, dy, dx, doff, radius, nxt, F, dF,
                      track_movers)
                empties[e_idx] = s
                pos[agent] = e
                m += 1
            moves[sw] = m
        v = verdict(tot, mode, uses_like, n_nb)
        if v == UNKNOWN:
            W = acceptable_exact(cell, L, periodic, dy, dx, opos, d0, d1, comp, dcomp, pair,
                                 mode, uses_like)
            v = FROZEN if W[0] == 0 and W[1] == 0 else ALIVE
        if v == FROZEN:
            return sw + 1, True
    return n_sweeps, False


# ---- observables ------------------------------------------------------------------------


@njit(cache=True)
def cluster_sum_squares(cell, L, periodic):
    """sum over like-type 4-connected clusters c of n_c^2.

    One scan in row order gives each agent a provisional label: its left like neighbour's, else
    its upper like neighbour's, else a new one; the sites of each label are counted, and two
    labels that meet are joined (union-find, path halving). Periodic edges then join the first
    and last column and row, and the counts are summed per root. Written with few branches: on
    a random city they are unpredictable.
    """
    n = L * L
    label = np.empty(n, dtype=np.int32)
    parent = np.empty(n + 1, dtype=np.int32)
    count = np.zeros(n + 1, dtype=np.int32)
    up = np.zeros(L, dtype=np.int8)  # the types of the row above (0: none)
    cur = np.zeros(L, dtype=np.int8)
    n_labels = 0
    for y in range(L):
        row = y * L
        for x in range(L):
            cur[x] = cell[row + x] % 3
        t_left = 0
        lab_left = 0
        for x in range(L):
            s = row + x
            t = cur[x]
            occ = t != 0
            same_left = occ and t_left == t
            same_up = occ and up[x] == t
            lab_up = label[s - L] if y > 0 else 0
            lab = lab_left if same_left else (lab_up if same_up else n_labels)
            parent[n_labels] = n_labels
            n_labels += occ and not same_left and not same_up
            label[s] = lab
            count[lab] += occ
            if same_left and same_up and lab_up != lab:
                _join(parent, lab, lab_up)
            t_left = t
            lab_left = lab
        up, cur = cur, up
    if periodic:
        for y in range(L):
            s = y * L
            t = cell[s] % 3
            if t != 0 and cell[s + L - 1] % 3 == t:
                _join(parent, label[s], label[s + L - 1])
        for x in range(L):
            t = cell[x] % 3
            if t != 0 and cell[n - L + x] % 3 == t:
                _join(parent, label[x], label[n - L + x])
    size = np.zeros(n_labels, dtype=np.int64)
    for k in range(n_labels):
        size[_find(parent, k)] += count[k]
    total = 0
    for k in range(n_labels):
        total += size[k] * size[k]
    return total


@njit(cache=True, inline="always")
def _find(parent, a):
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@njit(cache=True, inline="always")
def _join(parent, a, b):
    """Join the sets of labels a and b (the smaller root becomes the parent)."""
    ra = _find(parent, a)
    rb = _find(parent, b)
    if ra < rb:
        parent[rb] = ra
    elif rb < ra:
        parent[ra] = rb
