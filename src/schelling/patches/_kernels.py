"""numba kernel of Model B on a graph: the exact rejection-free engine (private; see
stochastic.py).

One step moves an A agent from ``i`` to a neighbour ``j`` with probability
``(a_i / sum K) (1/d_i) (v_j / K_j) Theta_kappa(tau - b_j/K_j) = w / (sum K * K)`` with the
channel weight ``w = (1/d_i) a_i [v_j Theta (K/K_j)]``. The number of steps to the next
accepted hop is geometric with ``p = W / (sum K * K)`` (``W`` the sum of all weights) and
the hop is channel ``c`` with probability ``w_c / W``. A patch's channels (A to each
neighbour in CSR order, then B to each) sit under one leaf of a binary sum tree; a hop
``i -> j`` changes the leaves of ``i``, ``j`` and their neighbours.

Draws: two uniforms per event, (skip, channel), in that order. On the cycle with unit
capacities (``d_i = 2``, ``K_j = K``) every weight and partial sum is exactly half the ring
engine's (a power of two, so every comparison falls the same way) and the kernel draws the
same numbers as :func:`schelling.ring._kernels.simulate_ring`: the same seed gives the same
counts.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def _theta(x, kappa):
    # (1 + tanh(2x/kappa))/2 as a logistic: keeps acceptance probabilities down to 1e-308
    return 1.0 / (1.0 + math.exp(-4.0 * x / kappa))


@njit(cache=True, inline="always")
def _leaf(k, indptr, indices, inv_deg, a, b, accA, accB):
    s = 0.0
    for e in range(indptr[k], indptr[k + 1]):
        s += a[k] * accA[indices[e]]
    for e in range(indptr[k], indptr[k + 1]):
        s += b[k] * accB[indices[e]]
    return s * inv_deg[k]


@njit(cache=True, inline="always")
def _set_leaf(tree, M, k, value):
    node = M + k
    tree[node] = value
    node //= 2
    while node >= 1:
        tree[node] = tree[2 * node] + tree[2 * node + 1]
        node //= 2


@njit(cache=True, inline="always")
def _refresh_pair(k, m, indptr, indices, inv_deg, a, b, accA, accB, tree, M):
    # the leaves that changed: every neighbour of k (m among them) and of m (k among them),
    # each once
    for e in range(indptr[k], indptr[k + 1]):
        j = indices[e]
        _set_leaf(tree, M, j, _leaf(j, indptr, indices, inv_deg, a, b, accA, accB))
    for e in range(indptr[m], indptr[m + 1]):
        j = indices[e]
        seen = False
        for f in range(indptr[k], indptr[k + 1]):
            if indices[f] == j:
                seen = True
                break
        if not seen:
            _set_leaf(tree, M, j, _leaf(j, indptr, indices, inv_deg, a, b, accA, accB))


@njit(cache=True, inline="always")
def _update_patch(k, kind, Kcap, ratio, a, b, thA, thB, accA, accB, tau, kappa):
    # kind 0: a[k] changed (so may a B enter?), 1: b[k] changed, 2: both (set-up)
    if kind != 0:
        thA[k] = _theta(tau - b[k] / Kcap[k], kappa)
    if kind != 1:
        thB[k] = _theta(tau - a[k] / Kcap[k], kappa)
    v = Kcap[k] - a[k] - b[k]
    accA[k] = (v * thA[k]) * ratio[k]
    accB[k] = (v * thB[k]) * ratio[k]


@njit(cache=True, inline="always")
def _record(r, a, b, events, out_a, out_b, out_events):
    for k in range(a.shape[0]):
        out_a[r, k] = a[k]
        out_b[r, k] = b[k]
    out_events[r] = events


@njit(cache=True, inline="always")
def _pick_channel(k, x, indptr, indices, inv_deg, a, b, accA, accB):
    """The channel of patch k that the remainder x falls in: (type 0=A/1=B, destination)."""
    start, stop = indptr[k], indptr[k + 1]
    deg = stop - start
    n_ch = 2 * deg
    cum = 0.0
    ch = n_ch - 1
    for e in range(start, stop):
        cum += a[k] * accA[indices[e]]
        if x < cum * inv_deg[k]:
            ch = e - start
            break
    if ch == n_ch - 1:
        for e in range(start, stop - 1):
            cum += b[k] * accB[indices[e]]
            if x < cum * inv_deg[k]:
                ch = deg + e - start
                break
    # rounding guard: never take a channel of weight zero (step back cyclically)
    for _ in range(n_ch):
        j = indices[start + (ch % deg)]
        w = (a[k] * accA[j]) if ch < deg else (b[k] * accB[j])
        if w > 0.0:
            break
        ch = (ch + n_ch - 1) % n_ch
    return ch // deg, indices[start + (ch % deg)]


@njit(cache=True)
def simulate_graph(indptr, indices, Kcap, K, a, b, tau, kappa, record_steps, rng,
                   out_a, out_b, out_events):
    """Run one replicate in place; return the number of accepted hops.

    ``indptr``/``indices``: the CSR graph; ``Kcap``: residences per patch (int64); ``K``:
    the reference size (``K_i = c_i K``); ``a``, ``b``: int64 counts (modified);
    ``record_steps``: sorted step indices at which the state is written (the state after all
    hops of steps <= that index); ``out_events`` gets the running hop count.
    """
    N = a.shape[0]
    M = 1
    while M < N:
        M *= 2
    tree = np.zeros(2 * M)
    inv_deg = np.empty(N)
    ratio = np.empty(N)
    thA = np.empty(N)  # Theta(tau - b/K_i): may an A agent enter?
    thB = np.empty(N)
    accA = np.empty(N)  # v Theta K/K_i
    accB = np.empty(N)
    total = 0
    for k in range(N):
        inv_deg[k] = 1.0 / (indptr[k + 1] - indptr[k])
        ratio[k] = K / Kcap[k]
        total += Kcap[k]
        _update_patch(k, 2, Kcap, ratio, a, b, thA, thB, accA, accB, tau, kappa)
    for k in range(N):
        _set_leaf(tree, M, k, _leaf(k, indptr, indices, inv_deg, a, b, accA, accB))
    inv_norm = 1.0 / (float(total) * float(K))
    n_rec = record_steps.shape[0]
    end = record_steps[n_rec - 1]
    step = 0
    r = 0
    events = 0
    while True:
        W = tree[1]
        if W <= 0.0:
            break  # frozen: no hop can ever be accepted
        p = W * inv_norm
        u = 1.0 - rng.random()  # in (0, 1]
        if p >= 1.0:  # rounding guard
            if step >= end:
                break
            skip = 1
        else:
            denom = math.log1p(-p)
            if denom == 0.0:
                break  # p below 1e-308: no hop in any run of feasible length
            X = math.log(u) / denom
            if not X < end - step:
                break  # the next hop comes after the end of the run
            skip = np.int64(X) + 1
        next_step = step + skip
        while record_steps[r] < next_step:
            _record(r, a, b, events, out_a, out_b, out_events)
            r += 1
        step = next_step
        x = rng.random() * W
        node = 1
        while node < M:
            left = 2 * node
            if x < tree[left] or tree[left + 1] <= 0.0:
                node = left
            else:
                x -= tree[left]
                node = left + 1
        k = node - M
        kind, m = _pick_channel(k, x, indptr, indices, inv_deg, a, b, accA, accB)
        if kind == 0:
            a[k] -= 1
            a[m] += 1
        else:
            b[k] -= 1
            b[m] += 1
        _update_patch(k, kind, Kcap, ratio, a, b, thA, thB, accA, accB, tau, kappa)
        _update_patch(m, kind, Kcap, ratio, a, b, thA, thB, accA, accB, tau, kappa)
        events += 1
        _refresh_pair(k, m, indptr, indices, inv_deg, a, b, accA, accB, tree, M)
    while r < n_rec:
        _record(r, a, b, events, out_a, out_b, out_events)
        r += 1
    return events
