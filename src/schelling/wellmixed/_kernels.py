"""numba kernels of the exact engines of Model A (private: see ``stochastic.py``).

Both kernels are fed pre-drawn random numbers, so that the slow pure-Python
versions in :mod:`schelling.wellmixed.reference` can be fed the very same numbers
and must give the same trajectory, number for number.

Microscopic engine (:func:`micro_advance`)
    One step (docs/conventions.md, "Model A") consumes one 64-bit word ``w``: its low and
    high 32-bit halves give the two residences by Lemire's multiply-shift,
    ``r = (u * NK) >> 32``. The pair is redrawn from the next word (and the step is
    not counted) when either low product ``(u * NK) mod 2**32`` falls below
    ``(2**32 - NK) mod NK``: on the remaining product set both residences are
    exactly uniform and independent. If the first holds an agent and the second is
    vacant, the rule's probability p of the move decides: p = 1 moves, p = 0 does
    not, and only for 0 < p < 1 is one more word ``w'`` consumed, the move happening
    iff ``(w' >> 11) 2**-53 < p``. (The paper's rule never needs it: its stream is one
    word a step.) A step whose second word lies beyond the buffer is undone and
    redone from its first word after a refill, so the stream consumed does not
    depend on how it was cut into chunks.

Rejection-free engine (:func:`rejection_free_advance`)
    Works on ``counts[s]``, the number of patches in state s. The probability that
    one step moves an A agent from a patch in state s to a *different* patch in
    state s' is ``n_s (n_s' - delta_ss') a_s v_s' [b_s' < T] / (NK)^2``, whose sum is
    ``P_A / (NK)^2`` with ``P_A = n_A W_A - D_A``, ``W_A = sum n_s v_s [b_s < T]`` (the
    acceptable vacancies) and ``D_A = sum n_s a_s v_s [b_s < T]`` (the pairs inside one
    patch, whose moves change nothing); likewise for B. One effective move consumes:
    one uniform ``U`` for the number of steps ``G = 1 + floor(log(1 - U) / log(1 - p))``
    (geometric, ``p = (P_A + P_B)/(NK)^2``); if the move falls within the run, one
    uniform for its type (A iff ``floor(U P) < P_A``), then rounds of two uniforms:
    the origin state ``s`` with weight ``n_s a_s`` and the destination state ``s'`` with
    weight ``n_s' v_s' [b_s' < T]``; when ``s' = s`` one more uniform, and the round is
    redrawn with probability ``1/n_s`` (origin and destination in the same patch).

    Any rule: the weights are ``n_s a_s o_A(s)`` and ``n_s' v_s' d_A(s')`` with the
    rule's origin and destination factors made integers, ``o^ = ceil(o Q_o)`` and
    ``d^ = ceil(d Q_d)`` (``Q = 1`` for factors that are all 0 or 1, as the paper's;
    otherwise a power of two, :func:`schelling.wellmixed.stochastic.envelope_quantum`),
    and ``(NK)^2`` becomes ``(NK)^2 Q_o Q_d``. These propose moves with at least the
    rule's probability; a proposed move of probability ``P`` then happens with
    probability ``r = P Q_o Q_d / (o^ d^) <= 1`` (thinning: exact). Only when
    ``0 < r < 1`` is one more uniform drawn (the move happens iff ``U < r``); a move
    refused so still took its steps. For a rule that does not factorise the factors
    are the envelopes of :class:`schelling.rules.PatchTables`.
    A uniform ``U`` picks the first state whose cumulative weight exceeds
    ``floor(U total)``, the states taken in the order (a, b) for A origins and B
    destinations, (b, a) for B origins and A destinations (the kernel skips whole
    levels of a, or of b, with their maintained sums; the reference scans flat).
    The accepted pair then has exactly the weight above. A move whose numbers run
    past the end of the buffer is abandoned unapplied and restarted from its first
    number after the caller refills the buffer, so again chunking is invisible.

Both kernels record ``counts`` into ``rec_counts[k]`` for every record step
``rec_steps[k]`` (the state after that many steps), and note the first step after
which ``sum_s counts[s] w_s < threshold * N`` (the unjamming step).

``ctl`` (int64) holds the kernel's scalar state between calls:
``[step, k (next record), unjam_step (-1: not yet), moves (changes of counts),
accepted (micro: accepted attempts incl. moves inside one patch), pos (next unused
number), status, discarded (rejection-free: the step of the move whose waiting time
crossed ``stop``, see below; -1 if none)]``; ``xsum`` (float64, length 1) holds
``sum_s counts[s] w_s``.

Two more serve ``engine="auto"`` alone: :func:`pairs_candidates` applies a number of pairs
candidates the caller has counted (binomial, for a stretch of steps after the unjamming), one
word each, and :func:`random_counts` draws the counts of a random city without laying out
its residences.

Windows (``engine="auto"``): the rejection-free kernel may be given a ``stop`` step
before the end of the run. A waiting time that would carry the next move past ``stop``
is discarded: the kernel stops at ``stop`` with status STOPPED, the state unchanged since
the last move. This is exact: the waiting time is geometric, memoryless, so the law of
what follows ``stop`` is that of a fresh start there (whichever engine takes over). The
end of the run (``rec_steps[-1]``) is the same rule, as ever.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# indices into ctl
STEP, REC, UNJAM, MOVES, ACCEPTED, POS, STATUS, DISCARDED = range(8)
N_CTL = 8
# statuses of the rejection-free kernel (STOPPED: at ``stop``, before the end of the run)
DONE, NEED_NUMBERS, PAUSED, STOPPED = 0, 1, 2, 3

_MASK32 = np.uint64(0xFFFFFFFF)
_SHIFT32 = np.uint64(32)
_SHIFT11 = np.uint64(11)
_TWO_M53 = 2.0 ** -53


@njit(cache=True)
def _record(counts, rec_steps, rec_counts, k, step):
    """Record ``counts`` for every record point with rec_steps[k] <= step; return new k."""
    n_rec = rec_steps.shape[0]
    n_states = counts.shape[0]
    while k < n_rec and rec_steps[k] <= step:
        for s in range(n_states):
            rec_counts[k, s] = counts[s]
        k += 1
    return k


@njit(cache=True)
def _store(ctl, xsum, step, k, unjam, moves, accepted, pos, status, x):
    """Write a kernel's scalar state back into ``ctl`` and ``xsum`` (module docstring)."""
    ctl[STEP] = step
    ctl[REC] = k
    ctl[UNJAM] = unjam
    ctl[MOVES] = moves
    ctl[ACCEPTED] = accepted
    ctl[POS] = pos
    ctl[STATUS] = status
    xsum[0] = x


@njit(cache=True)
def _past_end(ctl, end, S_end, discarded):
    """The next move would fall after ``end``: (step, status) to stop with. Before the end of
    the run (a window) its waiting time is discarded and its step kept in ctl[DISCARDED]
    (module docstring, "Windows")."""
    if end < S_end:
        ctl[DISCARDED] = discarded
        return end, STOPPED
    return S_end, DONE


@njit(cache=True)
def _close(counts, rec_steps, rec_counts, k, status, S_end, end):
    """Take the records due when a call ends at the end of the run or of its window."""
    if status == DONE:
        return _record(counts, rec_steps, rec_counts, k, S_end)
    if status == STOPPED:
        return _record(counts, rec_steps, rec_counts, k, end)
    return k


@njit(cache=True)
def _x_of(counts, weights):
    """sum_s counts[s] w_s, afresh (the kernels keep a running sum only until the unjamming
    step, the one thing it decides; a call ends with the exact value)."""
    x = 0.0
    for s in range(counts.shape[0]):
        x += counts[s] * weights[s]
    return x


@njit(cache=True)
def _move_agent(c, p1, p2, ps, counts, leave, arrive, weights):
    """An agent of type c moves from patch p1 to patch p2 (p1 != p2): update the two patch
    states and their counts; return the change of sum_s counts[s] w_s."""
    s1 = ps[p1]
    s2 = ps[p2]
    t1 = leave[c - 1, s1]
    t2 = arrive[c - 1, s2]
    ps[p1] = t1
    ps[p2] = t2
    counts[s1] -= 1
    counts[t1] += 1
    counts[s2] -= 1
    counts[t2] += 1
    return weights[t1] - weights[s1] + weights[t2] - weights[s2]


@njit(cache=True)
def micro_advance(words, occ, ps, counts, accepts, leave, arrive, weights, K, thresholdN,
                  rec_steps, rec_counts, ctl, xsum, o_tab=None, d_tab=None, pair_tab=None):
    """Advance the microscopic engine through the words of ``words`` (uint64).

    ``occ[r]`` is 0 (vacant), 1 (A) or 2 (B) for residence r, which lies in patch
    r // K; ``ps[p]`` is the state of patch p. For an agent of type c (1 or 2) leaving
    a patch in state s for one in state s', the probability of the move is ``pair_tab[c - 1,
    s, s']``, or (``pair_tab`` None) ``o_tab[c - 1, s] d_tab[c - 1, s']``, or (``o_tab`` None
    too) ``d_tab[c - 1, s']``, or (all three None: the paper's rule) ``accepts[c - 1, s']``
    (int8, 0 or 1). numba compiles one version per combination, pruning the others;
    ``leave[c - 1, s]`` and ``arrive[c - 1, s]`` are the states after it leaves or enters
    one. Stops when the words are used up (ctl[POS]:
    the first word not used) or the last record step has been recorded (then
    ctl[STATUS] = DONE).
    """
    NK = np.uint64(occ.shape[0])
    lim = (np.uint64(4294967296) - NK) % NK  # Lemire's rejection threshold
    K = np.int64(K)
    step = ctl[STEP]
    k = ctl[REC]
    unjam = ctl[UNJAM]
    moves = ctl[MOVES]
    accepted = ctl[ACCEPTED]
    x = xsum[0]
    n_rec = rec_steps.shape[0]
    S_end = rec_steps[n_rec - 1]
    k = _record(counts, rec_steps, rec_counts, k, step)
    next_rec = rec_steps[k] if k < n_rec else S_end + 1
    status = NEED_NUMBERS
    i = 0
    n_words = words.shape[0]
    if step >= S_end:
        status = DONE
        n_words = 0
    while i < n_words:
        w = words[i]
        i += 1
        m1 = (w & _MASK32) * NK
        m2 = (w >> _SHIFT32) * NK
        if (m1 & _MASK32) < lim or (m2 & _MASK32) < lim:
            continue  # redraw the pair (exact uniformity)
        r1 = np.int64(m1 >> _SHIFT32)
        r2 = np.int64(m2 >> _SHIFT32)
        step += 1
        c = occ[r1]
        if c != 0 and occ[r2] == 0:
            p2 = r2 // K
            s2 = ps[p2]
            if pair_tab is None:
                if d_tab is None:  # the paper's rule: a 0/1 test of the destination
                    move = accepts[c - 1, s2] != 0
                    p = 0.0  # (no further word)
                elif o_tab is None:
                    p = d_tab[c - 1, s2]
                    move = p >= 1.0
                else:
                    p = o_tab[c - 1, ps[r1 // K]] * d_tab[c - 1, s2]
                    move = p >= 1.0
            else:
                p = pair_tab[c - 1, ps[r1 // K], s2]
                move = p >= 1.0
            if not move and p > 0.0:
                if i >= n_words:  # the deciding word is not here: redo the step later
                    i -= 1
                    step -= 1
                    break
                move = np.float64(words[i] >> _SHIFT11) * _TWO_M53 < p
                i += 1
            if move:
                accepted += 1
                occ[r2] = c
                occ[r1] = 0
                p1 = r1 // K
                if p1 != p2:
                    moves += 1
                    x += _move_agent(c, p1, p2, ps, counts, leave, arrive, weights)
                    if unjam < 0 and x < thresholdN:
                        unjam = step
        if step == next_rec:
            k = _record(counts, rec_steps, rec_counts, k, step)
            x = 0.0  # recompute exactly: no drift of the running sum
            for s in range(counts.shape[0]):
                x += counts[s] * weights[s]
            if step >= S_end:
                status = DONE
                break
            next_rec = rec_steps[k]
    _store(ctl, xsum, step, k, unjam, moves, accepted, i, status, x)


@njit(cache=True, error_model="numpy")
def _pick(kind, total, u, counts, factor, members, n_members, level_sum):
    """The state chosen by ``u`` among weights ``counts[s] * factor[kind, s]``.

    The states are taken in the order of their levels ``L`` and, within a level,
    in the order ``members[kind, L, :]``; the chosen state is the first whose
    cumulative weight exceeds ``floor(u * total)``. ``level_sum[kind, L]`` (the
    weight of level L) lets whole levels be skipped: the same state as a flat scan
    in that order, in about sqrt(n_states) operations.
    """
    r = np.int64(u * total)
    if r >= total:  # u < 1, so only by rounding
        r = total - 1
    cum = np.int64(0)
    n_levels = level_sum.shape[1]
    for L in range(n_levels):
        lw = level_sum[kind, L]
        if cum + lw > r:
            for j in range(n_members[kind, L]):
                m = members[kind, L, j]
                cum += counts[m] * factor[kind, m]
                if cum > r:
                    return m
        cum += lw
    return -1  # unreachable when total is the sum of the weights


@njit(cache=True)
def _thinning(r_o, r_d, r_pair, c, s, d):
    """The probability that a proposed move happens (1 when the tables are None)."""
    if r_pair is not None:
        return r_pair[c, s, d]
    if r_o is not None:
        return r_o[c, s] * r_d[c, d]
    return 1.0


@njit(cache=True)
def _change(s, delta, counts, factor, level_of, level_sum, same, tot):
    """counts[s] += delta, keeping the level sums and D_A, D_B, W_A, W_B, O_A, O_B (tot) in
    step: the same-patch pairs, the destination totals and the origin totals."""
    counts[s] += delta
    oa = factor[0, s]
    fa = factor[1, s]
    ob = factor[2, s]
    fb = factor[3, s]
    level_sum[0, level_of[0, s]] += delta * oa
    level_sum[1, level_of[1, s]] += delta * fa
    level_sum[2, level_of[2, s]] += delta * ob
    level_sum[3, level_of[3, s]] += delta * fb
    tot[0] += delta * same[0, s]
    tot[1] += delta * same[1, s]
    tot[2] += delta * fa
    tot[3] += delta * fb
    tot[4] += delta * oa
    tot[5] += delta * ob


@njit(cache=True, error_model="numpy")
def rejection_free_advance(u, counts, factor, level_of, members, n_members, same,
                           minusA, minusB, plusA, plusB, r_o, r_d, r_pair, weights, NK2,
                           thresholdN, rec_steps, rec_counts, ctl, xsum, max_moves, stop=-1):
    """Advance the rejection-free engine with the uniforms ``u[ctl[POS]:]``.

    Four weightings of the states, ``kind`` 0: A origins ``n_s a_s o^_A(s)``; 1: A
    destinations ``n_s v_s d^_A(s)``; 2: B origins ``n_s b_s o^_B(s)``; 3: B destinations
    ``n_s v_s d^_B(s)`` (the paper's rule: ``o^ = 1``, ``d^_A = [b_s < T]``):
    ``factor[kind, s]`` is the weight per patch, states are grouped in levels
    ``level_of[kind, s]`` (a for kinds 0 and 3, b for 1 and 2) listed in
    ``members[kind, L, :n_members[kind, L]]`` (the other count ascending).
    ``same[0, s] = factor[0, s] factor[1, s]`` (B alike): the pairs inside one patch.
    ``minusA[s]`` is the state after an A leaves, ``plusA[s]`` after an A arrives.
    ``NK2 = (NK)^2 Q_o Q_d``. Thinning (module docstring): a proposed move happens with
    probability ``r_pair[c, s, s']``, or (``r_pair`` None) ``r_o[c, s] r_d[c, s']``; with all
    three None (the paper's rule) every proposal is a move (numba compiles each case apart).
    Returns with ctl[STATUS] = DONE (last record step recorded), NEED_NUMBERS (refill ``u``
    from ctl[POS] on), PAUSED (after ``max_moves`` moves, to report progress) or, given a
    ``stop`` (>= 0) before the last record step, STOPPED at ``stop`` (records up to it
    taken; the waiting time that crossed it discarded, its move's step in
    ctl[DISCARDED]: module docstring, "Windows").
    """
    n_states = counts.shape[0]
    n_levels = members.shape[1]
    step = ctl[STEP]
    k = ctl[REC]
    unjam = ctl[UNJAM]
    moves = ctl[MOVES]
    pos = ctl[POS]
    x = 0.0
    level_sum = np.zeros((4, n_levels), dtype=np.int64)
    tot = np.zeros(6, dtype=np.int64)
    for s in range(n_states):
        x += counts[s] * weights[s]
        for kind in range(4):
            level_sum[kind, level_of[kind, s]] += counts[s] * factor[kind, s]
        tot[0] += counts[s] * same[0, s]
        tot[1] += counts[s] * same[1, s]
        tot[2] += counts[s] * factor[1, s]
        tot[3] += counts[s] * factor[3, s]
        tot[4] += counts[s] * factor[0, s]
        tot[5] += counts[s] * factor[2, s]
    n_rec = rec_steps.shape[0]
    S_end = rec_steps[n_rec - 1]
    end = S_end if stop < 0 or stop >= S_end else stop  # where this call must stop
    n_u = u.shape[0]
    status = DONE
    ctl[DISCARDED] = -1
    done_moves = 0
    k = _record(counts, rec_steps, rec_counts, k, step)
    while True:
        if step >= end:
            status = DONE if end == S_end else STOPPED
            break
        if done_moves >= max_moves:
            status = PAUSED
            break
        W_A = tot[2]
        W_B = tot[3]
        P_A = tot[4] * W_A - tot[0]
        P_B = tot[5] * W_B - tot[1]
        P = P_A + P_B
        if P == 0:  # absorbing: nothing can ever change again
            step = S_end
            status = DONE
            break
        start = pos
        if pos >= n_u:
            status = NEED_NUMBERS
            break
        p = P / NK2
        ratio = np.log(1.0 - u[pos]) / np.log1p(-p)
        pos += 1
        if ratio >= float(end - step):
            # the next move falls after the end of the run (or the window): discarded
            step, status = _past_end(ctl, end, S_end, step + np.int64(min(ratio, 2.0**62)) + 1)
            break
        G = np.int64(ratio) + 1
        if pos >= n_u:
            pos = start
            status = NEED_NUMBERS
            break
        # (the guards keep a type with no possible move from being drawn when u * P
        # rounds up, which floating point allows once P exceeds 2**53)
        is_A = P_B == 0 or (P_A > 0 and np.int64(u[pos] * P) < P_A)
        pos += 1
        o_kind = 0 if is_A else 2
        d_kind = o_kind + 1
        o_total = tot[4] if is_A else tot[5]
        d_total = W_A if is_A else W_B
        short = False
        while True:  # rounds: origin, destination, and the same-patch correction
            if pos + 2 > n_u:
                short = True
                break
            s = _pick(o_kind, o_total, u[pos], counts, factor, members, n_members, level_sum)
            d = _pick(d_kind, d_total, u[pos + 1], counts, factor, members, n_members,
                      level_sum)
            pos += 2
            if d != s:
                break
            if pos >= n_u:
                short = True
                break
            reject = u[pos] * counts[s] < 1.0  # probability 1 / n_s: the same patch
            pos += 1
            if not reject:
                break
        if short:
            pos = start
            status = NEED_NUMBERS
            break
        r = _thinning(r_o, r_d, r_pair, 0 if is_A else 1, s, d)
        if r < 1.0:  # thinning: the proposed move happens with probability r
            happens = False
            if r > 0.0:
                if pos >= n_u:
                    pos = start
                    status = NEED_NUMBERS
                    break
                happens = u[pos] < r
                pos += 1
            if not happens:
                step += G  # the steps went by; nothing changed
                continue
        # the move happens at step `step + G`: first record the state before it
        step += G
        if k < n_rec and rec_steps[k] < step:
            k = _record(counts, rec_steps, rec_counts, k, step - 1)
        s_after = minusA[s] if is_A else minusB[s]
        d_after = plusA[d] if is_A else plusB[d]
        if unjam < 0:  # x matters only up to the unjamming step
            x += weights[s_after] - weights[s] + weights[d_after] - weights[d]
        _change(s, -1, counts, factor, level_of, level_sum, same, tot)
        _change(s_after, 1, counts, factor, level_of, level_sum, same, tot)
        _change(d, -1, counts, factor, level_of, level_sum, same, tot)
        _change(d_after, 1, counts, factor, level_of, level_sum, same, tot)
        moves += 1
        done_moves += 1
        if unjam < 0 and x < thresholdN:
            unjam = step
    k = _close(counts, rec_steps, rec_counts, k, status, S_end, end)
    _store(ctl, xsum, step, k, unjam, moves, moves, pos, status, _x_of(counts, weights))


@njit(cache=True, error_model="numpy")
def _geometric(U, cdf, guide):
    """The smallest g >= 1 with U < cdf[g] (cdf[-1] > U), from the guide table: guide[c]
    is the smallest g with cdf[g] > c / len(guide), so the search starts there."""
    g = guide[np.int64(U * guide.shape[0])]
    while cdf[g] <= U:
        g += 1
    return g


@njit(cache=True, error_model="numpy")
def pairs_advance(words, agent_patch, agent_type, vac_patch, ps, counts, accepts, leave,
                  arrive, weights, cdf, guide, thresholdN, rec_steps, rec_counts, ctl, xsum,
                  stop=-1, o_tab=None, d_tab=None, pair_tab=None):
    """Advance the pairs engine through the words of ``words`` (uint64).

    The micro engine's process, with only its attempts that can do anything: those whose
    first residence holds an agent and whose second is vacant. Agents and vacancies never
    change in number, so such an attempt comes with the constant probability
    ``q = n_agents V / (NK)^2`` per step, and given one, the (agent, vacancy) pair is
    uniform. A candidate consumes one word ``w`` for the steps ``G`` up to it (geometric,
    by inversion: with ``U = (w >> 11) 2**-53``, the smallest g with ``U < cdf[g]``, where
    ``cdf[g] = 1 - (1 - q)^g`` for g = 0 .. L, found from a guide table in about one
    comparison; for ``U >= cdf[L]``, L steps and a fresh word, the geometric being
    memoryless), then one word for the pair: its low and high halves give the agent
    ``i`` of ``n_agents`` and the vacancy ``j`` of ``V`` by Lemire's multiply-shift, the
    word redrawn while either low product falls below its threshold (exact uniformity, as
    in :func:`micro_advance`). A pair inside one patch changes no count (nothing to do);
    otherwise the rule decides as in :func:`micro_advance` (one more word only for
    0 < p < 1). ``agent_patch[i]``, ``agent_type[i]`` (1: A, 2: B) and ``vac_patch[j]`` are
    the patches of agent i and vacancy j (a move swaps the two). A waiting time that would
    carry the next candidate past the end of the run (or ``stop``) is discarded, as in
    :func:`rejection_free_advance`. Statuses and ``ctl`` as there; a candidate whose words
    run past the buffer is restarted from its first word after a refill.
    """
    n_ag = np.uint64(agent_patch.shape[0])
    n_vac = np.uint64(vac_patch.shape[0])
    lim_a = (np.uint64(4294967296) - n_ag) % n_ag
    lim_v = (np.uint64(4294967296) - n_vac) % n_vac
    step = ctl[STEP]
    k = ctl[REC]
    unjam = ctl[UNJAM]
    moves = ctl[MOVES]
    accepted = ctl[ACCEPTED]
    x = xsum[0]
    n_rec = rec_steps.shape[0]
    S_end = rec_steps[n_rec - 1]
    end = S_end if stop < 0 or stop >= S_end else stop
    n_words = words.shape[0]
    i = 0
    status = DONE
    ctl[DISCARDED] = -1
    k = _record(counts, rec_steps, rec_counts, k, step)
    while True:
        if step >= end:
            status = DONE if end == S_end else STOPPED
            break
        start = i
        if i >= n_words:
            status = NEED_NUMBERS
            break
        G = np.int64(0)
        L = cdf.shape[0] - 1
        short = False
        while True:  # the geometric number of steps up to the candidate
            if i >= n_words:
                short = True
                break
            U = np.float64(words[i] >> _SHIFT11) * _TWO_M53
            i += 1
            if U < cdf[L]:
                G += _geometric(U, cdf, guide)
                break
            G += L
        if short:
            i = start
            status = NEED_NUMBERS
            break
        if G > end - step:  # the next candidate falls after the end: discarded
            step, status = _past_end(ctl, end, S_end, step + G)
            break
        while True:
            if i >= n_words:
                short = True
                break
            w = words[i]
            i += 1
            m1 = (w & _MASK32) * n_ag
            m2 = (w >> _SHIFT32) * n_vac
            if (m1 & _MASK32) >= lim_a and (m2 & _MASK32) >= lim_v:
                break
        if short:
            i = start
            status = NEED_NUMBERS
            break
        a = np.int64(m1 >> _SHIFT32)
        v = np.int64(m2 >> _SHIFT32)
        p1 = agent_patch[a]
        p2 = vac_patch[v]
        c = agent_type[a]
        move = False
        s2 = ps[p2]
        if p1 != p2:
            if pair_tab is None:
                if d_tab is None:
                    move = accepts[c - 1, s2] != 0
                    p = 0.0
                elif o_tab is None:
                    p = d_tab[c - 1, s2]
                    move = p >= 1.0
                else:
                    p = o_tab[c - 1, ps[p1]] * d_tab[c - 1, s2]
                    move = p >= 1.0
            else:
                p = pair_tab[c - 1, ps[p1], s2]
                move = p >= 1.0
            if not move and p > 0.0:
                if i >= n_words:
                    i = start
                    status = NEED_NUMBERS
                    break
                move = np.float64(words[i] >> _SHIFT11) * _TWO_M53 < p
                i += 1
        step += G
        if not move:
            continue
        if k < n_rec and rec_steps[k] < step:
            k = _record(counts, rec_steps, rec_counts, k, step - 1)
        accepted += 1
        moves += 1
        s1 = ps[p1]  # (_move_agent, with the destination's state at hand)
        t1 = leave[c - 1, s1]
        t2 = arrive[c - 1, s2]
        ps[p1] = t1
        ps[p2] = t2
        counts[s1] -= 1
        counts[t1] += 1
        counts[s2] -= 1
        counts[t2] += 1
        agent_patch[a] = p2
        vac_patch[v] = p1
        if unjam < 0:  # x matters only up to the unjamming step
            x += weights[t1] - weights[s1] + weights[t2] - weights[s2]
            if x < thresholdN:
                unjam = step
    k = _close(counts, rec_steps, rec_counts, k, status, S_end, end)
    _store(ctl, xsum, step, k, unjam, moves, accepted, i, status, _x_of(counts, weights))


@njit(cache=True, error_model="numpy")
def pairs_candidates(words, n, agent_patch, agent_type, vac_patch, ps, counts, accepts, leave,
                     arrive, ctl, o_tab=None, d_tab=None, pair_tab=None):
    """Apply ``n`` candidates of the pairs engine whose steps the caller has counted: the
    number of candidates in a stretch of S steps is binomial (S, q), and given that number
    they are an i.i.d. sequence of uniform (agent, vacancy) pairs (the steps between them
    matter to nothing inside the stretch: no record, no boundary, and, once the city has
    unjammed, no unjamming step falls inside it). A candidate consumes one word ``w`` for
    its pair, redrawn as in :func:`pairs_advance`, and one more only for 0 < p < 1; it moves
    as there. The words are read from the first; ``ctl[POS]``: the first word not used,
    ``ctl[MOVES]`` and ``ctl[ACCEPTED]`` count on. Returns the number of candidates applied:
    fewer than ``n`` when the words ran out (the last one is restarted from its first word
    after the caller refills)."""
    n_ag = np.uint64(agent_patch.shape[0])
    n_vac = np.uint64(vac_patch.shape[0])
    lim_a = (np.uint64(4294967296) - n_ag) % n_ag
    lim_v = (np.uint64(4294967296) - n_vac) % n_vac
    moves = ctl[MOVES]
    n_words = words.shape[0]
    i = 0
    done = 0
    while done < n:
        start = i
        short = False
        while True:
            if i >= n_words:
                short = True
                break
            w = words[i]
            i += 1
            m1 = (w & _MASK32) * n_ag
            m2 = (w >> _SHIFT32) * n_vac
            if (m1 & _MASK32) >= lim_a and (m2 & _MASK32) >= lim_v:
                break
        if short:
            i = start
            break
        a = np.int64(m1 >> _SHIFT32)
        v = np.int64(m2 >> _SHIFT32)
        p1 = agent_patch[a]
        p2 = vac_patch[v]
        c = agent_type[a]
        s2 = ps[p2]
        move = False
        if p1 != p2:
            if pair_tab is None:
                if d_tab is None:
                    move = accepts[c - 1, s2] != 0
                    p = 0.0
                elif o_tab is None:
                    p = d_tab[c - 1, s2]
                    move = p >= 1.0
                else:
                    p = o_tab[c - 1, ps[p1]] * d_tab[c - 1, s2]
                    move = p >= 1.0
            else:
                p = pair_tab[c - 1, ps[p1], s2]
                move = p >= 1.0
            if not move and p > 0.0:
                if i >= n_words:
                    i = start
                    break
                move = np.float64(words[i] >> _SHIFT11) * _TWO_M53 < p
                i += 1
        done += 1
        if move:
            s1 = ps[p1]
            t1 = leave[c - 1, s1]
            t2 = arrive[c - 1, s2]
            ps[p1] = t1
            ps[p2] = t2
            counts[s1] -= 1
            counts[t1] += 1
            counts[s2] -= 1
            counts[t2] += 1
            agent_patch[a] = p2
            vac_patch[v] = p1
            moves += 1
    ctl[ACCEPTED] += moves - ctl[MOVES]
    ctl[MOVES] = moves
    ctl[POS] = i
    return done


@njit(cache=True)
def random_counts(words, N, K, n_A, n_B, index, counts):
    """The patches per state (into ``counts``, zeros) of a random city, ``n_A`` A's and
    ``n_B`` B's placed uniformly at random over the ``N K`` residences, without laying out
    its residences: residence after residence, patch after patch, the type of each is drawn
    from the agents and vacancies not yet placed, in proportion to their numbers (sequential
    sampling without replacement: every arrangement equally likely). A residence takes one
    32-bit half of a word of ``words`` (uint64, low half first), ``r = (u * left) >> 32`` by
    Lemire's multiply-shift, the next half taken instead while the low product falls below
    ``(2**32 - left) mod left`` (exactly uniform on the ``left`` residences not yet filled):
    an A if ``r < A left``, else a B if ``r < A left + B left``, else a vacancy.
    ``index[a, b]``: the state of a patch with a A's and b B's. Returns the number of words
    used (a word half used counts as used), or -1 if ``words`` ran out (the caller draws
    more and calls again)."""
    n_words = words.shape[0]
    i = 0
    half = 0
    a_left = np.uint64(n_A)
    b_left = np.uint64(n_B)
    left = np.uint64(N * K)
    for _patch in range(N):
        a = 0
        b = 0
        for _ in range(K):
            while True:
                if i >= n_words:
                    return -1
                if half == 0:
                    u = words[i] & _MASK32
                    half = 1
                else:
                    u = words[i] >> _SHIFT32
                    half = 0
                    i += 1
                m = u * left
                low = m & _MASK32
                # (the threshold is below left: only then worth computing)
                if low >= left or low >= (np.uint64(4294967296) - left) % left:
                    break
            r = m >> _SHIFT32
            if r < a_left:
                a += 1
                a_left -= np.uint64(1)
            elif r < a_left + b_left:
                b += 1
                b_left -= np.uint64(1)
            left -= np.uint64(1)
        counts[index[a, b]] += 1
    return i + half
