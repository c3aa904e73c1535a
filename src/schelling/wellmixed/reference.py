"""Slow, readable pure-Python versions of the two engines of Model A.

They exist to be read and to check the numba kernels of
:mod:`schelling.wellmixed._kernels` against: fed the same random numbers (the
same :class:`numpy.random.Generator`, in the same state), each gives the same
trajectory as its kernel, number for number. They draw their numbers one at a
time, exactly in the order the kernels consume them; the module docstring of
``_kernels`` describes that order. Use them on small cities only.

The process (docs/conventions.md, "Model A"): one step draws two residences uniformly and
independently from all ``N*K``; if the first holds an agent and the second is
vacant, the agent moves there with the probability the model's rule gives
(:meth:`schelling.rules.Rule.acceptance`; the paper's rule: iff the destination patch
holds strictly fewer than ``T`` agents of the other type). One unit of time is ``N``
steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .definition import WellMixedParams
from .observables import patch_interface_weights

VACANT, TYPE_A, TYPE_B = 0, 1, 2


@dataclass
class ReferenceRun:
    """What a reference engine returns (the same things the kernels produce)."""

    counts: np.ndarray  # (n_records, n_states): patches per state at each record step
    unjam_step: int  # first step after which sum_s n_s w_s < threshold * N; -1 if never
    moves: int  # moves that changed the counts
    final_counts: np.ndarray


def uniform_residence(rng: np.random.Generator, NK: int) -> tuple[int, int] | None:
    """Two residences from one 64-bit word (Lemire's method), or None to redraw.

    Each 32-bit half ``u`` gives ``r = (u * NK) // 2**32``; the pair is rejected when
    ``(u * NK) % 2**32 < (2**32 - NK) % NK`` for either half, which leaves both
    residences exactly uniform and independent.
    """
    word = int(rng.bit_generator.random_raw())
    limit = (2**32 - NK) % NK
    halves = (word & 0xFFFFFFFF, word >> 32)
    products = [u * NK for u in halves]
    if any(m % 2**32 < limit for m in products):
        return None
    return products[0] // 2**32, products[1] // 2**32


def uniform_from_word(rng: np.random.Generator) -> float:
    """A uniform in [0, 1) from the next 64-bit word: its top 53 bits times 2**-53."""
    return (int(rng.bit_generator.random_raw()) >> 11) * 2.0**-53


def micro(model: WellMixedParams, occupancy: np.ndarray, rec_steps: np.ndarray,
          rng: np.random.Generator, threshold: float) -> ReferenceRun:
    """The microscopic rule, step by step, on the residences ``occupancy`` (0, 1 A, 2 B).

    Residence ``r`` lies in patch ``r // K``. Records the counts of patches per state
    after each number of steps in ``rec_steps`` (sorted; the last one ends the run).
    The move's probability p is the rule's for the mover's surroundings, counted here
    from the residences: its origin patch without itself, the destination patch as it
    stands; a further word decides only when 0 < p < 1.
    """
    K = model.K
    rule = model.rule
    occ = [int(c) for c in occupancy]
    NK = len(occ)
    N = NK // K
    w = patch_interface_weights(model)

    def counts_now() -> np.ndarray:
        counts = np.zeros(model.n_states, dtype=np.int64)
        for p in range(N):
            patch = occ[p * K:(p + 1) * K]
            counts[model.states.index[patch.count(TYPE_A), patch.count(TYPE_B)]] += 1
        return counts

    def x_sum() -> float:
        return float(counts_now() @ w)

    records = []
    unjam = 0 if x_sum() < threshold * N else -1
    moves = 0
    step = 0
    for target in rec_steps:
        while step < target:
            pair = uniform_residence(rng, NK)
            if pair is None:
                continue
            first, second = pair
            step += 1
            agent = occ[first]
            if agent == VACANT or occ[second] != VACANT:
                continue
            origin = occ[(first // K) * K:(first // K + 1) * K]
            dest = occ[(second // K) * K:(second // K + 1) * K]
            other = TYPE_B if agent == TYPE_A else TYPE_A
            p = rule.acceptance(agent - 1, (origin.count(agent) - 1, origin.count(other)),
                                (dest.count(agent), dest.count(other)))
            if p <= 0.0 or (p < 1.0 and not uniform_from_word(rng) < p):
                continue
            occ[second], occ[first] = agent, VACANT
            if first // K != second // K:
                moves += 1
                if unjam < 0 and x_sum() < threshold * N:
                    unjam = step
        records.append(counts_now())
    return ReferenceRun(counts=np.array(records), unjam_step=unjam, moves=moves,
                        final_counts=records[-1])


def _envelope(model: WellMixedParams, n: list[int], NK: int) -> tuple:
    """The envelope quanta and the per-state weights, draws and acceptances of
    :func:`rejection_free` over the (live, mutated in place) counts ``n``."""
    from .stochastic import envelope_quantum

    st = model.states
    tab = model.tables

    def is_binary(values) -> bool:
        return all(float(p) in (0.0, 1.0) for p in np.ravel(values))

    Q_o = 1 if is_binary(tab.origin) else envelope_quantum(NK)
    Q_d = 1 if is_binary(tab.destination) else envelope_quantum(NK)

    def c_of(kind: int) -> int:
        return 0 if kind == TYPE_A else 1

    def agents(kind: int, s: int) -> int:  # agents of `kind` that may leave s, by envelope
        mine = st.a[s] if kind == TYPE_A else st.b[s]
        return int(mine) * math.ceil(float(tab.origin[c_of(kind), s]) * Q_o)

    def open_vacancies(kind: int, s: int) -> int:  # vacancies of s that `kind` may accept
        return int(st.v[s]) * math.ceil(float(tab.destination[c_of(kind), s]) * Q_d)

    def happens(kind: int, s: int, d: int) -> float:
        c = c_of(kind)
        env = (math.ceil(float(tab.origin[c, s]) * Q_o)
               * math.ceil(float(tab.destination[c, d]) * Q_d))
        if tab.factorises:
            return (float(tab.origin[c, s]) * Q_o / math.ceil(float(tab.origin[c, s]) * Q_o)
                    * (float(tab.destination[c, d]) * Q_d
                       / math.ceil(float(tab.destination[c, d]) * Q_d)))
        return float(tab.pair[c, s, d]) * (Q_o * Q_d) / env

    # the order in which each draw scans the states: by (a, b) for A origins and
    # B destinations, by (b, a) for B origins and A destinations
    by_ab = sorted(range(len(n)), key=lambda s: (st.a[s], st.b[s]))
    by_ba = sorted(range(len(n)), key=lambda s: (st.b[s], st.a[s]))

    def pick(weight, order: list[int], total: int, u: float) -> int:
        """The first state (in ``order``) whose cumulative weight exceeds floor(u total)."""
        r = min(int(u * total), total - 1)
        cumulative = 0
        for s in order:
            cumulative += n[s] * weight(s)
            if cumulative > r:
                return s
        raise AssertionError("weights do not add up to total")

    return Q_o, Q_d, agents, open_vacancies, happens, by_ab, by_ba, pick


def rejection_free(model: WellMixedParams, counts: np.ndarray, rec_steps: np.ndarray,
                   rng: np.random.Generator, threshold: float) -> ReferenceRun:
    """The rejection-free engine on the counts of patches per state, move by move.

    The probability that one step moves an A agent from a patch in state s to a
    different patch in state s' is ``n_s (n_s' - [s = s']) a_s v_s' P_A(s, s') / (NK)^2``
    (B alike). Moves are proposed with the integer envelope ``o^_A(s) d^_A(s') / (Q_o
    Q_d) >= P_A(s, s')`` (``o^ = ceil(o Q_o)``, ``d^ = ceil(d Q_d)``, the rule's origin and
    destination factors or their envelopes; for the paper's rule ``o^ = 1``, ``d^ = [b_s'
    < T]``, ``Q = 1``): between two proposals lie a geometric number of steps that
    change nothing; a proposal is drawn in proportion to the envelope, and happens with
    probability ``P Q_o Q_d / (o^ d^)`` (one more uniform only when that is strictly
    between 0 and 1).
    """
    st = model.states
    K = model.K
    n = [int(c) for c in counts]
    N = sum(n)
    NK = N * K
    w = patch_interface_weights(model)
    Q_o, Q_d, agents, open_vacancies, happens, by_ab, by_ba, pick = _envelope(model, n, NK)
    kinds = (TYPE_A, TYPE_B)

    records = []
    x = float(np.dot(n, w))
    unjam = 0 if x < threshold * N else -1
    moves = 0
    step = 0
    S_end = int(rec_steps[-1])
    k = 0
    while True:
        O = {kind: sum(n[s] * agents(kind, s) for s in range(len(n))) for kind in kinds}
        W = {kind: sum(n[s] * open_vacancies(kind, s) for s in range(len(n))) for kind in kinds}
        D = {kind: sum(n[s] * agents(kind, s) * open_vacancies(kind, s) for s in range(len(n)))
             for kind in kinds}
        P = {kind: O[kind] * W[kind] - D[kind] for kind in kinds}
        total = P[TYPE_A] + P[TYPE_B]
        if total == 0:
            break  # absorbing
        p = total / (float(NK) * float(NK) * Q_o * Q_d)
        ratio = math.log(1.0 - rng.random()) / math.log1p(-p)
        if ratio >= S_end - step:
            break  # the next move would come after the end
        step += int(ratio) + 1
        u = rng.random()
        a_moves = P[TYPE_B] == 0 or (P[TYPE_A] > 0 and int(u * total) < P[TYPE_A])
        kind = TYPE_A if a_moves else TYPE_B
        while True:
            s = pick(lambda q, kind=kind: agents(kind, q),
                     by_ab if kind == TYPE_A else by_ba, O[kind], rng.random())
            d = pick(lambda q, kind=kind: open_vacancies(kind, q),
                     by_ba if kind == TYPE_A else by_ab, W[kind], rng.random())
            if d != s:
                break
            if not rng.random() * n[s] < 1.0:  # with probability 1/n_s: the same patch
                break
        r = happens(kind, s, d)
        if r <= 0.0 or (r < 1.0 and not rng.random() < r):
            continue  # a proposal refused: its steps went by, nothing changed
        while k < len(rec_steps) and rec_steps[k] < step:
            records.append(np.array(n))
            k += 1
        da, db = (1, 0) if kind == TYPE_A else (0, 1)
        s_after = int(st.index[st.a[s] - da, st.b[s] - db])
        d_after = int(st.index[st.a[d] + da, st.b[d] + db])
        for state, change in ((s, -1), (s_after, 1), (d, -1), (d_after, 1)):
            n[state] += change
        moves += 1
        x = float(np.dot(n, w))
        if unjam < 0 and x < threshold * N:
            unjam = step
    while k < len(rec_steps):
        records.append(np.array(n))
        k += 1
    return ReferenceRun(counts=np.array(records), unjam_step=unjam, moves=moves,
                        final_counts=records[-1])
