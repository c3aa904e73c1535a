"""The deterministic N -> infinity theory of Model A: the master equation, eq. (2).

``dF[a,b,v]/dt = sum' F' (R_A^+ + R_B^+ + R_A^- + R_B^-)`` with time in units of N
steps, for any move rule (:mod:`schelling.rules`). An A agent moves from a patch in
state s to one in state s' at rate ``F_s (a_s/K) P_A(s, s') (v_s'/K) F_s'``.

When the rule factorises, ``P_A(s, s') = o_A(s) d_A(s')`` (the paper's rule: ``o = 1``,
``d_A = Theta(T - b')``), the sums over the primed (partner) states reduce to four
scalars (docs/conventions.md, "Model A"):

- ``m_A = sum F (a/K) o_A`` and ``m_B``: the chance that the first residence drawn
  holds an A (B) agent that may leave (``(1-rho) phi`` for the paper's rule, conserved);
- ``W_A = sum F (v/K) d_A`` and ``W_B``: the chance that the second residence drawn is
  a vacancy an A (B) agent accepts.

Then, per state ``s = (a, b, v)``,

- ``R_A^+``: A agents arrive at rate ``m_A (v/K) d_A(s)``: ``s -> (a+1, b, v-1)``;
- ``R_B^+``: B agents arrive at rate ``m_B (v/K) d_B(s)``: ``s -> (a, b+1, v-1)``;
- ``R_A^-``: A agents leave at rate ``W_A (a/K) o_A(s)``: ``s -> (a-1, b, v+1)``;
- ``R_B^-``: B agents leave at rate ``W_B (b/K) o_B(s)``: ``s -> (a, b-1, v+1)``;

so each evaluation costs O(number of states). A rule that does not factorise (logit
moves comparing the destination with the origin) replaces the four scalars by two
matrix-vector products per type, O(n^2). The right-hand side is quadratic in F and
conserves ``sum F``, ``sum a F`` and ``sum b F`` identically.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import TYPE_CHECKING, Literal

import numpy as np
from scipy.linalg import null_space
from scipy.special import gammaln

from .. import rules as _rules
from ..errors import SchellingError
from ..progress import bar
from ..results import provenance, save
from ..validation import check_rho
from . import _meanfield_kernels as kern
from . import _stiff_kernels as stiff_kern
from .definition import WellMixedParams as WellMixed  # the parameters, not the facade
from .observables import interface_density, patch_interface_weights
from .params import METHODS as _METHODS
from .settling import DEFAULT as DEFAULT_SETTLING
from .settling import SettlingCriterion

if TYPE_CHECKING:
    import xarray as xr

Method = Literal["adaptive", "stiff", "rodas4", "euler"]
#: The integrators of eq. (2), by name: Dormand-Prince 5(4) ("adaptive"); SUNDIALS' CVODE, BDF
#: with the analytic Jacobian ("stiff", :mod:`._stiff_cvode`); the Rosenbrock method RODAS4
#: with the analytic Jacobian, banded LU and Woodbury ("rodas4", :mod:`._stiff_kernels`);
#: forward Euler ("euler", the paper's scheme).
METHODS: tuple[str, ...] = _METHODS  # declared once, with the other parameters
#: The integrators with an error control (rtol, atol).
ADAPTIVE_METHODS: tuple[str, ...] = ("adaptive", "stiff", "rodas4")
#: The integrators that need the Jacobian of a rule that factorises.
JACOBIAN_METHODS: tuple[str, ...] = ("stiff", "rodas4")
Outcome = Literal["jammed", "segregated", "mixed", "undecided"]

#: Settling criteria (documented in :func:`integrate`). Their values, and the evidence for them,
#: live in :mod:`.settling` (:class:`~.settling.SettlingCriterion`); re-exported here.
JAM_ETA = DEFAULT_SETTLING.jam_eta
JAM_W_TOL = DEFAULT_SETTLING.jam_w_tol
SEG_W_MIN = DEFAULT_SETTLING.seg_w_min
SETTLE_RATE_TOL = DEFAULT_SETTLING.settle_rate_tol
NOISE_RATE_TOL = DEFAULT_SETTLING.noise_rate_tol  # a plateau of max|dF/dt| below this: settled
NOISE_CHECKS = DEFAULT_SETTLING.noise_checks  # checks without halving max|dF/dt|: a plateau
MIXED_X = 0.25  # a flowing equilibrium with x above this is "mixed", not segregated
DECIDED_X = 0.05  # stop_when_segregated: x below this while agents move decides the outcome
DEFAULT_T_LIMIT = 1e8


# ----------------------------------------------------------------------------------------
# operators
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Operators:
    """Index maps and weights of eq. (2) for one model, shared by kernels and NumPy code."""

    aK: np.ndarray  # a/K: the conserved densities of agents
    bK: np.ndarray
    vK: np.ndarray
    moA: np.ndarray  # (a/K) o_A: mobile A agents (origin factor; an envelope if dense)
    moB: np.ndarray
    accA: np.ndarray  # (v/K) d_A: vacancies an A accepts (destination factor; envelope if dense)
    accB: np.ndarray
    upA: np.ndarray  # state after an A arrives (or the state itself where impossible)
    upB: np.ndarray
    dnA: np.ndarray  # state after an A leaves
    dnB: np.ndarray
    wx: np.ndarray  # interface weights 2ab/((a+b)(a+b-1))
    active: np.ndarray  # states holding a vacancy that some agent accepts
    pair: np.ndarray | None  # (2, n, n) acceptance of each move, for a rule that does not factorise
    trivial_origin: tuple[bool, bool]  # every agent of the type may leave (o = 1; envelope)
    can_refuse: bool  # some move has probability 0: absorbing ("jammed") states may exist
    conserved_basis: np.ndarray = field(repr=False)  # orthonormal basis of the conserved subspace

    @property
    def dense(self) -> bool:
        return self.pair is not None


@lru_cache(maxsize=64)
def operators(model: WellMixed) -> _Operators:
    S = model.states
    K = model.K
    n = len(S)
    own = np.arange(n)
    tab = model.tables

    def shifted(da: int, db: int) -> np.ndarray:
        a, b = S.a + da, S.b + db
        ok = (a >= 0) & (b >= 0) & (a + b <= K)
        out = own.copy()
        out[ok] = S.index[a[ok], b[ok]]
        return out

    aK, bK = S.a / K, S.b / K
    accA = (S.v / K) * tab.destination[0]
    accB = (S.v / K) * tab.destination[1]
    trivial = tuple(bool(np.all(tab.origin[c][mine > 0] == 1.0))
                    for c, mine in ((0, S.a), (1, S.b)))
    constraints = np.vstack([np.ones(n), S.a, S.b]).astype(float)
    return _Operators(
        aK=aK, bK=bK, vK=S.v / K, moA=aK * tab.origin[0], moB=bK * tab.origin[1],
        accA=accA, accB=accB,
        upA=shifted(1, 0), upB=shifted(0, 1), dnA=shifted(-1, 0), dnB=shifted(0, -1),
        wx=patch_interface_weights(model), active=np.flatnonzero((accA > 0) | (accB > 0)),
        pair=None if tab.factorises else np.ascontiguousarray(tab.pair),
        trivial_origin=trivial, can_refuse=tab.can_refuse,
        conserved_basis=null_space(constraints),
    )


@dataclass(frozen=True)
class _System:
    """Eq. (2) as the compiled kernels take it, on the states or on their A/B orbits.

    The dynamics of an A/B-symmetric rule maps an A/B-symmetric F (F[a,b,v] = F[b,a,v])
    to a symmetric F, so from a symmetric start it is integrated exactly on the orbits
    {(a,b), (b,a)}: about half the components, half the cost. ``args`` are the arguments
    of the O(n) kernel ``rhs``; ``kernel_args`` those of the integrators (``args`` and the
    arguments of ``rhs_pairs``, or None: a rule that does not factorise is integrated on
    the states with ``rhs_pairs``).
    """

    symmetric: bool
    rep_state: np.ndarray  # component -> its representative state (a >= b when symmetric)
    comp_of_state: np.ndarray  # state -> component
    args: tuple
    kernel_args: tuple

    def reduce(self, F: np.ndarray) -> np.ndarray:
        return F[self.rep_state]

    def expand(self, G: np.ndarray) -> np.ndarray:
        return G[self.comp_of_state]


def mirror(model: WellMixed) -> np.ndarray:
    """The state index of (b, a, v) for each state (a, b, v)."""
    S = model.states
    return S.index[S.b, S.a]


def is_symmetric(model: WellMixed, F: np.ndarray) -> bool:
    """Exactly A/B symmetric: F[a,b,v] == F[b,a,v] for every state."""
    return bool(np.array_equal(F, F[mirror(model)]))


def _orbits(model: WellMixed, symmetric: bool) -> tuple[np.ndarray, np.ndarray]:
    S = model.states
    n = len(S)
    if not symmetric:
        return np.arange(n), np.arange(n)
    rep = np.flatnonzero(S.a >= S.b)
    comp_of_rep = {int(s): i for i, s in enumerate(rep)}
    sw = mirror(model)
    comp = np.array([comp_of_rep[s] if S.a[s] >= S.b[s] else comp_of_rep[int(sw[s])]
                     for s in range(n)], dtype=np.int64)
    return rep, comp


def _factorised_args(model: WellMixed, rep: np.ndarray, comp: np.ndarray) -> tuple:
    """The arguments of the O(n) kernel: the four scalars' weights, exits and inflows."""
    S = model.states
    op = operators(model)
    n = len(S)
    m = len(rep)
    per_state = (op.moA, op.moB, op.accA, op.accB)
    scal_w = np.zeros((4, m))
    wxc = np.zeros(m)
    for s in range(n):
        for j in range(4):
            scal_w[j, comp[s]] += per_state[j][s]
        wxc[comp[s]] += op.wx[s]
    exit_w = np.array([[op.accA[r], op.accB[r], op.moA[r], op.moB[r]] for r in rep]).T.copy()
    ptr, src, typ, w = [0], [], [], []
    for r in rep:
        a, b = int(S.a[r]), int(S.b[r])
        v = model.K - a - b
        inflows = []
        if a >= 1:  # an A arrived in (a-1, b, v+1)
            inflows.append((S.index[a - 1, b], 0, op.accA))
        if b >= 1:  # a B arrived in (a, b-1, v+1)
            inflows.append((S.index[a, b - 1], 1, op.accB))
        if v >= 1:  # an A left (a+1, b, v-1); a B left (a, b+1, v-1)
            inflows.append((S.index[a + 1, b], 2, op.moA))
            inflows.append((S.index[a, b + 1], 3, op.moB))
        for s_from, kind, weights in inflows:
            if weights[s_from] > 0:
                src.append(comp[s_from])
                typ.append(kind)
                w.append(weights[s_from])
        ptr.append(len(src))
    return (scal_w, exit_w, np.array(ptr, dtype=np.int64), np.array(src, dtype=np.int64),
            np.array(typ, dtype=np.int64), np.array(w, dtype=float), wxc)


def _pair_args(model: WellMixed) -> tuple | None:
    """The arguments of the O(n^2) kernel (None for a rule that factorises)."""
    op = operators(model)
    if not op.dense:
        return None
    return (np.ascontiguousarray(op.pair[0]), np.ascontiguousarray(op.pair[1]), op.aK, op.bK,
            op.vK, op.upA, op.upB, op.dnA, op.dnB, op.wx)


@lru_cache(maxsize=64)
def _system(model: WellMixed, symmetric: bool) -> _System:
    op = operators(model)
    if symmetric and (op.dense or not model.rule.symmetric):
        raise SchellingError("the A/B-mirror reduction needs an A/B-symmetric rule that "
                             "factorises")
    rep, comp = _orbits(model, symmetric)
    if op.dense:  # the O(n) kernel is not used: zero-size arguments of the right types
        empty_i = np.zeros(0, dtype=np.int64)
        args = (np.zeros((4, 0)), np.zeros((4, 0)), np.zeros(1, dtype=np.int64), empty_i,
                empty_i, np.zeros(0), np.zeros(0))
    else:
        args = _factorised_args(model, rep, comp)
    kernel_args = (*args, _pair_args(model))
    return _System(symmetric=symmetric, rep_state=rep, comp_of_state=comp, args=args,
                   kernel_args=kernel_args)


def _generator(n: int, source: np.ndarray, target: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """Dense generator M with M @ F = flow out of each source into its target."""
    M = np.zeros((n, n))
    idx = np.flatnonzero(rate > 0)
    M[source[idx], source[idx]] -= rate[idx]
    np.add.at(M, (target[idx], source[idx]), rate[idx])
    return M


@lru_cache(maxsize=64)
def _generators(model: WellMixed) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    op = operators(model)
    n = model.n_states
    src = np.arange(n)
    return (
        _generator(n, src, op.upA, op.accA),  # arrivals of A, per unit m_A
        _generator(n, src, op.upB, op.accB),  # arrivals of B, per unit m_B
        _generator(n, src, op.dnA, op.moA),  # departures of A, per unit W_A
        _generator(n, src, op.dnB, op.moB),  # departures of B, per unit W_B
    )


@lru_cache(maxsize=64)
def _unit_generators(model: WellMixed) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    """Per type, (departure, arrival) generators with unit rate where the move is possible."""
    op = operators(model)
    n = model.n_states
    src = np.arange(n)
    has_v = (op.vK > 0).astype(float)
    return tuple((_generator(n, src, dn, (cK > 0).astype(float)), _generator(n, src, up, has_v))
                 for cK, dn, up in ((op.aK, op.dnA, op.upA), (op.bK, op.dnB, op.upB)))


def _pair_rates(op: _Operators, F: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per type (a rule that does not factorise): the departure rate per agent of each origin
    state, ``g = P (vK F)``, and the arrival rate per vacancy of each destination, ``h = P^T
    (cK F)``."""
    assert op.pair is not None
    return [(op.pair[c] @ (op.vK * F), op.pair[c].T @ (cK * F))
            for c, cK in ((0, op.aK), (1, op.bK))]


# ----------------------------------------------------------------------------------------
# the equations
# ----------------------------------------------------------------------------------------
def _check_F(model: WellMixed, F: np.ndarray) -> np.ndarray:
    F = np.asarray(F, dtype=float)
    if F.shape != (model.n_states,):
        raise SchellingError(
            f"F must be a vector of {model.n_states} patch-state fractions for K={model.K}; "
            f"got shape {F.shape}"
        )
    return F


def evolution_rate(model: WellMixed, F: np.ndarray) -> np.ndarray:
    """dF/dt of the master equation, eq. (2), in readable NumPy (O(n) per call for a rule that
    factorises, O(n^2) otherwise)."""
    F = _check_F(model, F)
    op = operators(model)
    out = np.zeros_like(F)
    if op.dense:
        flows = []
        for (g, h), cK, dn, up in zip(_pair_rates(op, F), (op.aK, op.bK), (op.dnA, op.dnB),
                                      (op.upA, op.upB), strict=True):
            flows += [(cK * F * g, dn), (op.vK * F * h, up)]
    else:
        mA, mB = op.moA @ F, op.moB @ F
        WA, WB = op.accA @ F, op.accB @ F
        flows = [(mA * op.accA * F, op.upA), (mB * op.accB * F, op.upB),
                 (WA * op.moA * F, op.dnA), (WB * op.moB * F, op.dnB)]
    for rate, target in flows:
        out -= rate
        np.add.at(out, target, rate)
    return out


def jacobian(model: WellMixed, F: np.ndarray) -> np.ndarray:
    """The analytic Jacobian d(dF/dt)/dF of eq. (2).

    Factorising rule: with generators G_A^+, G_B^+, G_A^-, G_B^- (arrivals and departures
    per unit of m_A, m_B, W_A, W_B), ``dF/dt = m_A G_A^+ F + m_B G_B^+ F + W_A G_A^- F +
    W_B G_B^- F`` and so ``J = sum_k c_k G_k + (G_k F) (dc_k/dF)^T``. Otherwise, per type,
    the departure flux ``r_s = (a_s/K) F_s g_s`` with ``g = P (vK F)`` has ``dr/dF =
    diag((a/K) g) + diag((a/K) F) P diag(v/K)`` (arrivals alike with P^T), mapped by the
    unit departure (arrival) generator.
    """
    F = _check_F(model, F)
    op = operators(model)
    n = model.n_states
    J = np.zeros((n, n))
    if op.dense:
        for (g, h), (G_dep, G_arr), c, cK in zip(_pair_rates(op, F), _unit_generators(model),
                                                 (0, 1), (op.aK, op.bK), strict=True):
            P = op.pair[c]
            J += G_dep @ (np.diag(cK * g) + (cK * F)[:, None] * P * op.vK[None, :])
            J += G_arr @ (np.diag(op.vK * h) + (op.vK * F)[:, None] * P.T * cK[None, :])
        return J
    GA_in, GB_in, GA_out, GB_out = _generators(model)
    for G, weights in ((GA_in, op.moA), (GB_in, op.moB), (GA_out, op.accA), (GB_out, op.accB)):
        J += (weights @ F) * G + np.outer(G @ F, weights)
    return J


@lru_cache(maxsize=64)
def _sparse_generators(model: WellMixed):
    from scipy.sparse import csr_matrix

    return tuple(csr_matrix(G) for G in _generators(model))


def jacobian_operator(model: WellMixed, F: np.ndarray):
    """The Jacobian of eq. (2) as a :class:`scipy.sparse.linalg.LinearOperator`.

    For a factorising rule ``J = S + U V^T`` with S sparse (at most 5 non-zeros per column)
    and U, V of rank 4 (:func:`jacobian`), so a product ``J @ x`` costs O(number of states)
    where the dense matrix costs O(n^2): the form to use with Krylov methods for large K.
    (For a rule that does not factorise, the dense Jacobian, wrapped.)
    """
    from scipy.sparse.linalg import LinearOperator, aslinearoperator

    F = _check_F(model, F)
    op = operators(model)
    if op.dense:
        return aslinearoperator(jacobian(model, F))
    gens = _sparse_generators(model)
    weights = (op.moA, op.moB, op.accA, op.accB)
    S = sum((w @ F) * G for G, w in zip(gens, weights, strict=True))
    U = np.column_stack([G @ F for G in gens])
    V = np.column_stack(weights)
    n = model.n_states
    return LinearOperator((n, n), matvec=lambda x: S @ x + U @ (V.T @ x),
                          rmatvec=lambda x: S.T @ x + V @ (U.T @ x), dtype=float)


def conserved_eigenvalues(model: WellMixed, F: np.ndarray) -> np.ndarray:
    """Eigenvalues of the Jacobian on the subspace that keeps sum F, sum aF, sum bF fixed.

    The three conservation laws give three left null vectors of J; stability is
    decided by the remaining n - 3 eigenvalues, returned sorted by real part
    (largest first).
    """
    Q = operators(model).conserved_basis
    eig = np.linalg.eigvals(Q.T @ jacobian(model, F) @ Q)
    return eig[np.argsort(-eig.real)]


def move_rates(model: WellMixed, F: np.ndarray) -> tuple[float, float]:
    """(R_A, R_B): the probability per step (per unit time, per patch) that an A (B) agent
    moves: ``sum_{s,s'} F_s (a_s/K) P_A(s, s') (v_s'/K) F_s'`` (``m_A W_A`` when the rule
    factorises)."""
    F = _check_F(model, F)
    op = operators(model)
    if op.dense:
        return tuple(float((cK * F) @ g) for (g, _), cK in zip(_pair_rates(op, F),
                                                               (op.aK, op.bK), strict=True))
    return float((op.moA @ F) * (op.accA @ F)), float((op.moB @ F) * (op.accB @ F))


def acceptable_vacancies(model: WellMixed, F: np.ndarray) -> tuple[float, float]:
    """(W_A, W_B): the density of vacancies an A (B) agent accepts, ``sum F (v/K) d``; for a
    rule that does not factorise, the rate per agent ``R_A / sum F a/K`` (B alike)."""
    F = _check_F(model, F)
    op = operators(model)
    if not op.dense:
        return float(op.accA @ F), float(op.accB @ F)
    R = move_rates(model, F)
    return tuple(r / max(float(cK @ F), 1e-300) for r, cK in zip(R, (op.aK, op.bK),
                                                                 strict=True))


def mobility(model: WellMixed, F: np.ndarray) -> float:
    """How far F is from an absorbing state, on the scale of acceptable vacancies.

    Per type the move rate is ``m W`` (mobile agents times acceptable vacancies); it
    vanishes when either factor does, so the mobility is ``sum_types min(m, W)``: for the
    paper's rule (every agent mobile) exactly ``W_A + W_B``, with push moves also small when
    every agent is content. For a rule that does not factorise, ``R / max(m, W)`` per type
    with the envelopes m, W of mobile agents and acceptable vacancies.
    """
    F = _check_F(model, F)
    op = operators(model)
    m = (op.moA @ F, op.moB @ F)
    W = (op.accA @ F, op.accB @ F)
    if not op.dense:
        return min(m[0], W[0]) + min(m[1], W[1])
    return sum(r / max(mc, Wc, 1e-300) for r, mc, Wc in zip(move_rates(model, F), m, W,
                                                             strict=True))


def _absorbing_active(model: WellMixed, F: np.ndarray) -> np.ndarray:
    """The states an absorbing state near F leaves empty: those that would take part in a move.

    Per type with every agent mobile (the paper's rule), the vacancies it accepts must be gone
    (W = 0): the states with a vacancy it accepts. Otherwise the smaller of the two factors
    is the one that vanishes: the states holding an agent that may leave (m = 0), or those
    with a vacancy it accepts (W = 0). For a rule that does not factorise, the same with the
    envelopes of its factors.
    """
    op = operators(model)
    if all(op.trivial_origin):
        return op.active
    mask = np.zeros(model.n_states, dtype=bool)
    for mo, acc, trivial in ((op.moA, op.accA, op.trivial_origin[0]),
                             (op.moB, op.accB, op.trivial_origin[1])):
        mask |= (acc > 0) if trivial or acc @ F <= mo @ F else (mo > 0)
    return np.flatnonzero(mask)


def jammed_growth_rate(model: WellMixed, F: np.ndarray) -> float:
    """The slowest non-zero eigenvalue of a jammed (absorbing) state, lambda_PF.

    On the manifold of absorbing states (no move has a positive rate: for the paper's
    rule every vacancy sits where nobody accepts to move, W_A = W_B = 0), the Jacobian's
    columns of the *passive* states vanish, so its non-zero spectrum is that of its
    block on the *active* states (those that would take part in a move: holding a vacancy
    some agent accepts, or, with push moves, an agent that wants to leave;
    :func:`_absorbing_active`). That block is a Metzler matrix, so its leading eigenvalue is
    real (Perron-Frobenius): negative means the absorbing state is stable against
    re-mobilisation, positive means the city unjams. For a state near the manifold, F is
    first projected onto it (active entries set to 0).
    """
    F = _check_F(model, F).copy()
    active = _absorbing_active(model, F)
    if active.size == 0:
        return -math.inf
    F[active] = 0.0
    return float(np.max(np.linalg.eigvals(_jacobian_block(model, F, active)).real))


def _jacobian_block(model: WellMixed, F: np.ndarray, states: np.ndarray) -> np.ndarray:
    """``jacobian(model, F)[np.ix_(states, states)]``, the same numbers, without the rest of
    the matrix when the rule factorises (the terms of :func:`jacobian`, restricted)."""
    op = operators(model)
    if op.dense:
        return jacobian(model, F)[np.ix_(states, states)]
    J = np.zeros((states.size, states.size))
    for G, G_block, weights in zip(_generators(model), _generator_blocks(model, states.tobytes()),
                                   (op.moA, op.moB, op.accA, op.accB), strict=True):
        J += (weights @ F) * G_block + np.outer((G @ F)[states], weights[states])
    return J


@lru_cache(maxsize=64)
def _generator_blocks(model: WellMixed, states: bytes) -> tuple[np.ndarray, ...]:
    idx = np.frombuffer(states, dtype=np.intp)
    return tuple(G[np.ix_(idx, idx)] for G in _generators(model))


# ----------------------------------------------------------------------------------------
# initial states
# ----------------------------------------------------------------------------------------
def well_mixed_state(model: WellMixed, rho: float) -> np.ndarray:
    """Multinomial ``K!/(a! b! v!) p_A^a p_B^b rho^v`` with ``p_A = phi (1-rho)``, ``p_B =
    (1-phi)(1-rho)`` (docs/conventions.md, "Initial city"; the paper: phi = 1/2).

    The N -> infinity limit of a random city: x = 1/2 exactly (for phi = 1/2)... up to
    patches with fewer than two agents.
    """
    rho = check_rho(rho)
    S = model.states
    log_f = gammaln(model.K + 1) - gammaln(S.a + 1) - gammaln(S.b + 1) - gammaln(S.v + 1)
    if model.phi == _rules.DEFAULT_PHI:
        log_f = log_f + (S.a + S.b) * math.log((1.0 - rho) / 2.0) + S.v * math.log(rho)
    else:
        log_f = (log_f + S.a * math.log((1.0 - rho) * model.phi)
                 + S.b * math.log((1.0 - rho) * (1.0 - model.phi)) + S.v * math.log(rho))
    F = np.exp(log_f)
    if model.phi == _rules.DEFAULT_PHI:
        F = 0.5 * (F + F[mirror(model)])  # exactly A/B symmetric despite rounding
    return F / F.sum()


def segregated_state(model: WellMixed, rho: float) -> np.ndarray:
    """A fraction phi of the patches hold only A agents, the rest only B; each residence
    vacant w.p. rho.

    ``F[a,0,K-a] = phi Binomial(K, 1-rho)(a)``, ``F[0,a,K-a] = (1-phi) Binomial(K,
    1-rho)(a)`` (the empty patch gets both). Same conserved quantities as
    :func:`well_mixed_state`.
    """
    rho = check_rho(rho)
    S = model.states
    K = model.K
    k = np.arange(K + 1)
    binom = np.exp(gammaln(K + 1) - gammaln(k + 1) - gammaln(K - k + 1)
                   + k * math.log1p(-rho) + (K - k) * math.log(rho))
    F = np.zeros(model.n_states)
    if model.phi == _rules.DEFAULT_PHI:
        np.add.at(F, S.index[k, 0], binom / 2)
        np.add.at(F, S.index[0, k], binom / 2)
    else:
        np.add.at(F, S.index[k, 0], model.phi * binom)
        np.add.at(F, S.index[0, k], (1.0 - model.phi) * binom)
    return F


def initial_state(model: WellMixed, rho: float, initial: str | np.ndarray) -> np.ndarray:
    if isinstance(initial, str):
        if initial == "well-mixed":
            return well_mixed_state(model, rho)
        if initial == "segregated":
            return segregated_state(model, rho)
        raise SchellingError(
            f"initial must be 'well-mixed', 'segregated' or an array of fractions; got {initial!r}"
        )
    F = _check_F(model, initial)
    if np.any(F < 0) or not np.isfinite(F).all():
        raise SchellingError("an initial state F must be finite and non-negative")
    if abs(F.sum() - 1.0) > 1e-9:
        raise SchellingError(f"an initial state F must sum to 1; got sum F = {F.sum():.12g}")
    return F / F.sum()


# ----------------------------------------------------------------------------------------
# integration
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Trajectory:
    """A solution of eq. (2): recorded times, F(t) and its observables, and how it ended.

    ``outcome`` is ``"jammed"`` (settled on an absorbing state: no move has a positive
    rate; for the paper's rule W_A = W_B -> 0),
    ``"segregated"`` (settled on an isolated equilibrium where agents still move),
    ``"mixed"`` (such a flowing equilibrium that stays well mixed, x >= 0.25)
    or ``"undecided"`` (the time ran out first). ``t_settle`` is the time at which
    the settling criterion was met (NaN if it was not); ``R_partial`` is
    ``integral_0^t_end (x - x_end) dt``, the relaxation time R of eq. (3) when the run
    settled.
    """

    model: WellMixed
    rho: float
    method: str
    t: np.ndarray
    F: np.ndarray
    x: np.ndarray
    x_pairs: np.ndarray
    W_A: np.ndarray
    W_B: np.ndarray
    outcome: Outcome
    t_settle: float
    t_end: float
    F_end: np.ndarray
    x_integral: float
    growth_rate: float  # lambda_PF at the end state (meaningful when jammed)
    conservation_error: float
    steps: int  # integrator steps ("stiff": evaluations of eq. (2), about one per step)
    dt: float | None = None
    rtol: float | None = None
    atol: float | None = None

    @property
    def x_inf(self) -> float:
        """x at the end of the run (the equilibrium value when the run settled)."""
        return float(self.x[-1])

    @property
    def R(self) -> float:
        """integral_0^t_end (x(t) - x_inf) dt: the relaxation time of eq. (3)."""
        return float(self.x_integral - self.x_inf * self.t_end)

    def to_xarray(self) -> xr.Dataset:
        """t, x, x_pairs, W_A, W_B and F(t) as a Dataset with provenance in attrs."""
        S = self.model.states
        import xarray as xr

        ds = xr.Dataset(
            {
                "x": ("t", self.x, {"long_name": "interface density (patch average)"}),
                "x_pairs": ("t", self.x_pairs, {"long_name": "interface density (pair weighted)"}),
                "W_A": ("t", self.W_A, {"long_name": "vacancies acceptable to A"}),
                "W_B": ("t", self.W_B, {"long_name": "vacancies acceptable to B"}),
                "F": (("t", "state"), self.F, {"long_name": "fraction of patches per state"}),
            },
            coords={"t": self.t, "state": np.arange(len(S)), "a": ("state", S.a),
                    "b": ("state", S.b), "v": ("state", S.v)},
        )
        ds.attrs.update(provenance(
            model="wellmixed.meanfield",
            parameters={"K": self.model.K, "T": self.model.T, "rho": self.rho},
            engine=self.method, dt=self.dt, rtol=self.rtol, atol=self.atol,
            outcome=self.outcome, t_settle=self.t_settle, x_inf=self.x_inf,
            conservation_error=self.conservation_error, **self.model.rule_provenance,
        ))
        return ds

    def save(self, path: str) -> None:
        save(self.to_xarray(), path)

    def _repr_html_(self) -> str:  # a notebook shows it so
        from ..display import trajectory_html
        return trajectory_html(self)

    def __repr__(self) -> str:  # short: the arrays are in to_xarray()
        from ..display import short_repr
        return short_repr(self, ('model', 'rho', 'method', 'outcome', 'x_inf', 't_end'))


def _settled(model: WellMixed, F: np.ndarray, rate_norm: float, plateau: bool = False,
             early: bool = False, criterion: SettlingCriterion = DEFAULT_SETTLING
             ) -> tuple[Outcome | None, float]:
    """The documented settling criterion (see :func:`integrate`), with the constants of
    ``criterion`` (:class:`~schelling.wellmixed.settling.SettlingCriterion`).

    Returns the verdict (None: not settled) and lambda_PF of F where it was needed
    (NaN otherwise), so that the caller need not compute it again.
    """
    c = criterion
    op = operators(model)
    W = math.nan
    if op.can_refuse:
        W = mobility(model, F)
        if W < c.seg_w_min:
            if W > c.jam_w_tol:
                return None, math.nan
            lam = jammed_growth_rate(model, F)
            if lam < 0 and W <= c.jam_eta * lam * lam:
                if all(op.trivial_origin) or op.wx @ F >= MIXED_X:
                    return "jammed", lam
                return "segregated", lam  # push moves: a segregated city of content agents
            return None, lam
    if early:
        W = mobility(model, F) if math.isnan(W) else W
        if W >= c.seg_w_min and op.wx @ F < DECIDED_X:
            return "segregated", math.nan
    if rate_norm < c.settle_rate_tol or (plateau and rate_norm < c.noise_rate_tol):
        return ("segregated" if op.wx @ F < MIXED_X else "mixed"), math.nan
    return None, math.nan


def _check_settling(settling: SettlingCriterion | None) -> SettlingCriterion:
    if settling is None:
        return DEFAULT_SETTLING
    if not isinstance(settling, SettlingCriterion):
        raise SchellingError(f"settling must be a SettlingCriterion "
                             f"(schelling.wellmixed.settling) or None; got {settling!r}")
    return settling


def _default_record_times(t_max: float, t_first: float = 1e-2, per_decade: int = 40) -> np.ndarray:
    n = max(2, int(per_decade * max(1.0, math.log10(t_max / t_first))) + 1)
    return np.concatenate([[0.0], np.geomspace(t_first, t_max, n)])


def resolve_method(model: WellMixed, method: str) -> str:
    """The integrator that runs ``method`` for ``model``: ``"stiff"`` and ``"rodas4"`` need a
    rule that factorises (its Jacobian is then banded plus rank 4); for one that does not
    (logit moves comparing destination and origin) Dormand-Prince (``"adaptive"``)
    integrates instead, to the same rtol and atol. Every other method is itself."""
    if method in JACOBIAN_METHODS and not model.tables.factorises:
        return "adaptive"
    return method


def _check_integrator(method: str, dt: float, rtol: float, atol: float, t_max: float | None
                      ) -> None:
    if method not in METHODS:
        raise SchellingError(f"method must be one of {', '.join(METHODS)}; got {method!r}")
    if t_max is not None and not (t_max > 0 and math.isfinite(t_max)):
        raise SchellingError(f"t_max must be a positive number; got {t_max}")
    if method == "euler":
        if not (dt > 0 and math.isfinite(dt)):
            raise SchellingError(f"the Euler step dt must be a positive number; got dt={dt}")
    else:
        if not 0 < rtol < 1 or rtol < 1e-14:
            raise SchellingError(f"rtol must lie in [1e-14, 1); got rtol={rtol}")
        if not atol > 0:
            raise SchellingError(f"atol must be positive; got atol={atol}")


def _record_times(t_eval: np.ndarray | None, horizon: float, record: bool) -> np.ndarray:
    if t_eval is None:
        return _default_record_times(horizon) if record else np.array([0.0, horizon])
    times = np.asarray(t_eval, dtype=float)
    if times.ndim != 1 or times.size == 0 or np.any(np.diff(times) <= 0) or times[0] < 0:
        raise SchellingError("t_eval must be an increasing 1-D array of times >= 0")
    if times[-1] > horizon:
        raise SchellingError(f"t_eval reaches t={times[-1]} beyond t_max={horizon}")
    return times


def _use_mirror(model: WellMixed, F0: np.ndarray, symmetric: bool | None) -> bool:
    can = model.rule.symmetric and model.tables.factorises
    if symmetric is None:
        return can and is_symmetric(model, F0)
    if symmetric and not (can and is_symmetric(model, F0)):
        raise SchellingError("symmetric=True needs an A/B-symmetric initial state and an "
                             "A/B-symmetric rule that factorises")
    return bool(symmetric)


#: Steps of the integrator between two settling checks, per method: Dormand-Prince's steps
#: are limited by stability (h ~ 3 at K = 9), the stiff integrators' by accuracy alone (h of
#: hundreds in the bottleneck near rho_c), so they are checked more often, for a comparable
#: time between checks.
_CHECK_EVERY = {"adaptive": 2000, "rodas4": 50, "euler": 2000}
#: CVODE ("stiff") runs without returning to Python between checks, for a span of time:
#: max(_CVODE_SPAN_MIN, _CVODE_SPAN t), so about 50 checks per e-fold of t (Dormand-Prince's
#: 2000 steps are ~6000 of time in the bottleneck near rho_c, where t ~ 1e6: 0.6%).
_CVODE_SPAN = 0.02
_CVODE_SPAN_MIN = 1.0


@lru_cache(maxsize=64)
def _rank_rows(model: WellMixed) -> np.ndarray:
    """The scalars (m_A, m_B, W_A, W_B) whose rank-1 terms of the Jacobian the stiff
    integrator keeps: m_A (m_B) is conserved, and left out, when every A (B) agent may
    leave (:func:`._stiff_kernels.rodas4_advance`)."""
    op = operators(model)
    keep = [j for j, conserved in enumerate((*op.trivial_origin, False, False)) if not conserved]
    return np.array(keep, dtype=np.int64)


@dataclass
class _Integrator:
    """One integration of eq. (2) under way: the components y (and the integral of x in
    ``y[n]``), the time reached, the step size and the steps taken."""

    model: WellMixed
    system: _System
    method: str
    dt: float
    rtol: float
    atol: float
    y: np.ndarray
    t: float = 0.0
    h: float = 1e-3
    steps: int = 0  # for "stiff", evaluations of eq. (2) (CVODE's steps are not reported)
    cvode: object = None  # the CVODE run of method "stiff", started at the first advance

    @classmethod
    def start(cls, model: WellMixed, F0: np.ndarray, symmetric: bool, method: str, dt: float,
              rtol: float, atol: float) -> _Integrator:
        if method in JACOBIAN_METHODS and operators(model).dense:
            raise SchellingError(f"method {method!r} needs a rule that factorises (its "
                                 "Jacobian is then banded plus rank 4); use method 'adaptive' "
                                 f"for {model.rule.describe()}")
        system = _system(model, symmetric)
        n = len(system.rep_state)
        y = np.zeros(n + 1)
        y[:n] = system.reduce(F0)
        return cls(model, system, method, dt, rtol, atol, y)

    @property
    def n(self) -> int:
        return len(self.system.rep_state)

    def F(self) -> np.ndarray:
        return self.system.expand(self.y[:self.n])

    def reached(self, target: float) -> bool:
        if self.method == "euler":
            return round(target / self.dt) <= self.steps
        return target <= self.t

    def advance(self, target: float) -> None:
        """At most :data:`_CHECK_EVERY` steps towards ``target`` (CVODE: a span of time)."""
        args = self.system.kernel_args
        if self.method == "stiff":
            self._advance_cvode(target)
            return
        every = _CHECK_EVERY[self.method]
        if self.method in ADAPTIVE_METHODS:
            if self.method == "rodas4":
                self.t, self.h, taken, _, status = stiff_kern.rodas4_advance(
                    self.y, self.t, target, self.h, self.rtol, self.atol, every,
                    _rank_rows(self.model), *self.system.args)
            else:
                self.t, self.h, taken, _, status = kern.dp5_advance(
                    self.y, self.t, target, self.h, self.rtol, self.atol, every, *args)
            self.steps += taken
            if status < 0:
                raise SchellingError(
                    f"the adaptive integrator's step size underflowed at t={self.t:.6g}: "
                    f"rtol={self.rtol} cannot be met; loosen rtol"
                )
            return
        todo = min(every, round(target / self.dt) - self.steps)
        self.steps += kern.euler_advance(self.y, self.t, todo, self.dt, *args)
        self.t = self.steps * self.dt  # no drift: Euler times are exact multiples of dt
        if np.any(self.y[:self.n] < 0):  # the kernel stopped at the first negative F
            raise SchellingError(
                f"the Euler step dt={self.dt} is too large: F went negative at t={self.t:.6g}; "
                f"use a smaller dt (dt <= 0.1 is safe for K={self.model.K})"
            )

    def _advance_cvode(self, target: float) -> None:
        from ._stiff_cvode import CvodeRun

        if self.cvode is None:
            self.cvode = CvodeRun(self.system.args, self.y, self.t, self.rtol, self.atol)

        def failed(t: float, message: str) -> SchellingError:
            return SchellingError(f"the stiff integrator (CVODE) failed at t={t:.6g}: "
                                  f"{message}; loosen rtol or use method 'adaptive'")

        self.t = self.cvode.advance(self.y, target, max(_CVODE_SPAN_MIN, _CVODE_SPAN * self.t),
                                    failed)
        self.steps = self.cvode.steps()

    def rate_norm(self) -> float:
        """max |dF/dt| now."""
        k = np.empty_like(self.y)
        kern.rate(self.y, *self.system.kernel_args, k)
        return float(np.max(np.abs(k[:self.n])))


@dataclass
class _Settling:
    """The settling checks of one run: the verdict, and the plateau of max |dF/dt|.

    A plateau is round-off: max |dF/dt| has not halved for ``noise_checks`` checks *and* not
    since half the run's age (``t >= 2 t_halved``). Counting checks alone mistook a slow
    relaxation for round-off (a rate falling like t^-2 halves only every ~1000 checks at
    t ~ 1e7): see :mod:`.settling`, "plateau".
    """

    best_rate: float = math.inf
    stalled: int = 0
    t_halved: float = 0.0  # when max |dF/dt| last halved
    lam: float = math.nan  # lambda_PF of the state at the last check, if computed

    early: bool = False  # stop as soon as the run is clearly segregated
    criterion: SettlingCriterion = DEFAULT_SETTLING

    def plateau(self, t: float) -> bool:
        return self.stalled >= self.criterion.noise_checks and t >= 2.0 * self.t_halved

    def observe(self, t: float, rate_norm: float) -> None:
        """Record max |dF/dt| at time t: a new halving, or one more check without."""
        if rate_norm < 0.5 * self.best_rate:
            self.best_rate, self.stalled, self.t_halved = rate_norm, 0, t
        else:
            self.stalled += 1

    def check(self, model: WellMixed, run: _Integrator) -> tuple[Outcome | None, np.ndarray]:
        rate_norm = run.rate_norm()
        self.observe(run.t, rate_norm)
        F_now = run.F()
        verdict, self.lam = _settled(model, F_now, rate_norm, plateau=self.plateau(run.t),
                                     early=self.early, criterion=self.criterion)
        return verdict, F_now


@dataclass
class _Record:
    """What a run recorded, and how it ended."""

    t: list[float] = field(default_factory=list)
    F: list[np.ndarray] = field(default_factory=list)
    outcome: Outcome = "undecided"
    t_settle: float = math.nan
    lam: float = math.nan

    def add(self, t: float, F: np.ndarray) -> None:
        self.t.append(t)
        self.F.append(F)


def _march(model: WellMixed, run: _Integrator, times: np.ndarray, horizon: float,
           stop_when_settled: bool, progress: bool | None, desc: str, early: bool = False,
           criterion: SettlingCriterion = DEFAULT_SETTLING) -> _Record:
    """Integrate through the record times (and on to ``horizon``), checking for settling."""
    rec = _Record()
    settling = _Settling(early=early, criterion=criterion)
    targets = list(times)
    if targets[-1] < horizon:
        targets.append(horizon)
    record_set = set(times.tolist())
    ti = 0
    pbar = bar(total=None, desc=desc, enabled=progress, unit="t")
    while ti < len(targets):
        pbar.set_postfix_str(f"t={run.t:.4g}", refresh=False)
        pbar.update(0)
        target = targets[ti]
        if run.reached(target):
            if target in record_set:
                rec.add(run.t, run.F())
            ti += 1
            continue
        run.advance(target)
        if stop_when_settled:
            verdict, F_now = settling.check(model, run)
            if verdict is not None:
                rec.outcome, rec.t_settle = verdict, run.t
                rec.add(run.t, F_now)
                break
    pbar.close()
    F_end = run.F()
    if not rec.t or rec.t[-1] != run.t:
        rec.add(run.t, F_end.copy())
    rec.lam = settling.lam
    if rec.outcome == "undecided" and not stop_when_settled:
        verdict, rec.lam = _settled(model, F_end, run.rate_norm(), criterion=criterion)
        rec.outcome = verdict or "undecided"
    return rec


def _trajectory(model: WellMixed, rho: float, F0: np.ndarray, run: _Integrator, rec: _Record,
                criterion: SettlingCriterion = DEFAULT_SETTLING) -> Trajectory:
    """The result of a run: recorded states, observables, end state and its growth rate."""
    op = operators(model)
    F_end = run.F()
    F_rec = np.array(rec.F)
    conserved0 = np.array([F0.sum(), op.aK @ F0, op.bK @ F0])
    conserved = np.array([F_end.sum(), op.aK @ F_end, op.bK @ F_end])
    near_jam = op.can_refuse and mobility(model, F_end) < criterion.seg_w_min
    lam = rec.lam
    if math.isnan(lam) and near_jam:
        lam = jammed_growth_rate(model, F_end)
    if op.dense:
        W = np.array([acceptable_vacancies(model, F) for F in F_rec]).reshape(-1, 2)
        W_A, W_B = W[:, 0], W[:, 1]
    else:
        W_A, W_B = F_rec @ op.accA, F_rec @ op.accB
    method = run.method
    return Trajectory(
        model=model, rho=rho, method=method, t=np.array(rec.t), F=F_rec,
        x=F_rec @ op.wx, x_pairs=np.asarray(interface_density(model, F_rec, kind="pairs")),
        W_A=W_A, W_B=W_B, outcome=rec.outcome, t_settle=rec.t_settle,
        t_end=run.t, F_end=F_end, x_integral=float(run.y[run.n]),
        growth_rate=lam if near_jam else math.nan,
        conservation_error=float(np.max(np.abs(conserved - conserved0))), steps=run.steps,
        dt=run.dt if method == "euler" else None,
        rtol=run.rtol if method in ADAPTIVE_METHODS else None,
        atol=run.atol if method in ADAPTIVE_METHODS else None,
    )


def _integrate(model: WellMixed, rho: float, t_max: float | None, t_eval: np.ndarray | None,
               method: Method, dt: float, initial: str | np.ndarray, rtol: float, atol: float,
               stop_when_settled: bool | None, t_limit: float, record: bool,
               symmetric: bool | None, progress: bool | None, stop_when_segregated: bool,
               settling: SettlingCriterion | None) -> Trajectory:
    """The body of :func:`integrate`: check, start the integrator, march, collect."""
    rho = check_rho(rho)
    F0 = initial_state(model, rho, initial)
    _check_integrator(method, dt, rtol, atol, t_max)
    settling = _check_settling(settling)
    if stop_when_settled is None:
        stop_when_settled = t_max is None
    horizon = float(t_limit if t_max is None else t_max)
    times = _record_times(t_eval, horizon, record)
    run = _Integrator.start(model, F0, _use_mirror(model, F0, symmetric), method, dt, rtol,
                            atol)
    rec = _march(model, run, times, horizon, stop_when_settled, progress,
                 desc=f"eq. (2) rho={rho:g}", early=stop_when_segregated, criterion=settling)
    return _trajectory(model, rho, F0, run, rec, settling)


def integrate(
    model: WellMixed,
    rho: float,
    *,
    t_max: float | None = None,
    t_eval: np.ndarray | None = None,
    method: Method = "adaptive",
    dt: float = 0.01,
    initial: str | np.ndarray = "well-mixed",
    rtol: float = 1e-10,
    atol: float = 1e-30,
    stop_when_settled: bool | None = None,
    t_limit: float = DEFAULT_T_LIMIT,
    record: bool = True,
    symmetric: bool | None = None,
    progress: bool | None = False,
    stop_when_segregated: bool = False,
    settling: SettlingCriterion | None = None,
) -> Trajectory:
    """Integrate the master equation (eq. 2) of Model A, for the model's rule and phi.

    Parameters
    ----------
    rho : vacancy density, 0 < rho < 1.
    t_max : run to this time. ``None`` (default) runs *to equilibrium*, up to
        ``t_limit``.
    t_eval : times at which to record F(t) (default: 0 and 40 log-spaced points per
        decade from 0.01). Recording stops where the run stops.
    method : ``"adaptive"`` (default): Dormand-Prince 5(4), every component of F integrated to
        relative accuracy ``rtol`` (``atol`` is an absolute floor, 1e-30 by default: the components
        that decide escape from the jammed state are 1e-14 and smaller, docs/conventions.md,
        "Jammed state"). ``"euler"``: forward Euler with step ``dt``, the paper's scheme; a ``dt``
        so large that F goes negative is an error. Euler records at the step nearest each requested
        time (``t`` holds the step's time).
    initial : ``"well-mixed"`` (multinomial, the paper's start), ``"segregated"``, or
        an array of fractions.
    stop_when_settled : stop at equilibrium (default: when ``t_max`` is None).
    progress : show a progress bar of the time reached (``None``: when stderr is a
        terminal).
    symmetric : integrate on the A/B orbits (exact for an A/B-symmetric start and rule that
        factorises, twice as fast); ``None`` (default) does so whenever it is exact.
    stop_when_segregated : with ``stop_when_settled``, also stop as soon as the city is
        clearly segregated (``x < 0.05`` while agents still move, ``W >= 1e-6``): the
        outcome is then decided ("segregated", at ``t_settle``), the equilibrium not yet
        reached (with unequal groups the last rebalancing takes ~1e6). For bisections.
    settling : the constants of the settling criterion below
        (:class:`~schelling.wellmixed.settling.SettlingCriterion`; ``None``: the package's,
        whose values are measured in :mod:`schelling.wellmixed.settling`).

    Notes
    -----
    Settling criterion (checked after every recorded point and every 2000 steps):
    with the mobility ``W`` (:func:`mobility`: ``W_A + W_B``, the density of acceptable
    vacancies, for the paper's rule; per type the smaller of mobile agents and acceptable
    vacancies in general),

    - *jammed*: ``W <= 1e-11`` and the Perron-Frobenius rate of re-mobilisation
      ``lambda`` of the projected absorbing state (:func:`jammed_growth_rate`) is
      negative with ``W <= 0.05 lambda^2``: near a saddle-node the margin to escape
      shrinks like lambda^2 (runs that do escape keep ``W / lambda^2 >= 35`` while
      ``lambda < 0`` over the (K, T) measured, jams are decided at ``W / lambda^2 <= 3.5e-3``);
    - *segregated*: ``W >= 1e-6`` (agents still move) and ``max |dF/dt| < 1e-13``, or
      ``max |dF/dt| < 1e-10`` has stopped falling (20 checks without halving, and none since
      half the run's age: the round-off floor); *mixed* instead of segregated when such a
      flowing equilibrium keeps ``x >= 0.25`` (large rho with T near K/2, where the threshold
      rarely binds). The constants and the margins measured for each:
      :mod:`schelling.wellmixed.settling`.

    With push moves a segregated city whose agents are all content is absorbing too: such
    an absorbing state with ``x < 0.25`` is *segregated*, not jammed.

    A rule under which every move has a positive probability (logit moves at a positive
    temperature) has no absorbing state: a run never ends "jammed", it settles when
    ``max |dF/dt|`` falls below those bounds, as *mixed* or *segregated* by its x. At small
    temperatures the city then stays near the threshold rule's jammed state, thawing at a
    rate the bound does not resolve: "mixed" means no change faster than 1e-13 per unit time.
    """
    return _integrate(model, rho, t_max, t_eval, method, dt, initial, rtol, atol,
                      stop_when_settled, t_limit, record, symmetric, progress,
                      stop_when_segregated, settling)
