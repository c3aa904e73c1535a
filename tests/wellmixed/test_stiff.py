"""The stiff integrators of eq. (2): CVODE's BDF (``method="stiff"``) and RODAS4
(``method="rodas4"``, its linear algebra and its order): their agreement with Dormand-Prince,
and the jamming points they certify (brackets that overlap those of Dormand-Prince, for
several K, the edge T = (K-1)/2, T_A != T_B, phi != 1/2, push)."""

from __future__ import annotations

import numpy as np
import pytest

from schelling import WellMixed, rules
from schelling.errors import SchellingError
from schelling.figures.phase import stored_points
from schelling.wellmixed import _stiff_kernels as sk
from schelling.wellmixed import meanfield as mf
from schelling.wellmixed._meanfield_kernels import rhs
from schelling.wellmixed.jamming import jamming_point

STORED = {(p["K"], p["T"]): p["bracket"] for p in stored_points()}


def _system_at(model: WellMixed, rho: float, t: float, symmetric: bool):
    """The kernel arguments of eq. (2) and the state y (F and the quadrature) at time t."""
    F0 = mf.well_mixed_state(model, rho)
    run = mf._Integrator.start(model, F0, symmetric, "adaptive", 0.01, 1e-12, 1e-30)
    while run.t < t:
        run.advance(t)
    return run, run.system.args, run.y.copy()


def _dense_jacobian(args, y: np.ndarray) -> np.ndarray:
    """d(dy/dt)/dy by central differences of the compiled right-hand side (F and quadrature)."""
    m = len(y)
    J = np.zeros((m, m))
    fp, fm = np.empty(m), np.empty(m)
    for j in range(m):
        e = np.zeros(m)
        e[j] = 1e-7
        rhs(y + e, *args, fp)
        rhs(y - e, *args, fm)
        J[:, j] = (fp - fm) / 2e-7
    J[:, -1] = 0.0  # nothing depends on the quadrature
    return J


def _stage_solve(args, y, h, rows, r) -> np.ndarray:
    """Solve (1/(h gamma) I - J) x = r with the kernels (rank-1 terms of J for ``rows``)."""
    m = len(y) - 1
    bl, bu = sk.band_width(m, args[2], args[3])
    ab, U = np.empty((m, bl + bu + 1)), np.empty((m, 4))
    Z, Minv, Mw = np.empty((4, m)).T, np.empty((4, 4)), np.empty((4, 4))
    inv_hg = sk._factor(y, h, *args[:6], rows, bl, bu, ab, U, Z, Minv, Mw)
    x = np.empty(m + 1)
    sk._solve(ab, bl, bu, Z, Minv, args[0], rows, args[6], inv_hg, r, x, np.empty(8))
    return x


ALL = np.arange(4)
NONE = np.zeros(0, dtype=np.int64)
H = 7.0


@pytest.mark.parametrize("make, symmetric", [
    (lambda: WellMixed(9, 3), True),
    (lambda: WellMixed(9, rule=rules.threshold(3, T_B=4)), False),
    (lambda: WellMixed(9, rule=rules.from_options(T=3, push=True)), True),
])
def test_the_band_and_woodbury_solve_is_the_dense_solve(make, symmetric):
    """The stage equations solved by band LU + Woodbury (rank 4) equal a dense solve with the
    full Jacobian. Wrong variant: the band part alone (no rank-4 correction)."""
    model = make()
    _, args, y = _system_at(model, 0.08, 20.0, symmetric)
    G = np.eye(len(y)) / (H * sk._GAMMA) - _dense_jacobian(args, y)
    r = np.linspace(-1.0, 1.0, len(y))
    assert np.allclose(G @ _stage_solve(args, y, H, ALL, r), r, rtol=0, atol=1e-7)
    assert not np.allclose(G @ _stage_solve(args, y, H, NONE, r), r, rtol=0, atol=1e-3)


def test_conserved_scalars_may_be_left_out():
    """For the paper's rule every agent may leave, so m_A, m_B are conserved sums and the
    package keeps rank 2 (W_A, W_B): exact on a right-hand side that keeps the conserved
    sums (every stage of RODAS4 does), not on one that does not (the condition matters)."""
    model = WellMixed(9, rule=rules.threshold(3, T_B=4))  # no mirror reduction: F itself
    _, args, y = _system_at(model, 0.08, 20.0, False)
    rows = mf._rank_rows(model)
    assert rows.tolist() == [2, 3]
    assert mf._rank_rows(WellMixed(9, rule=rules.from_options(T=3, push=True))).tolist() == \
        [0, 1, 2, 3]
    G = np.eye(len(y)) / (H * sk._GAMMA) - _dense_jacobian(args, y)
    Q = mf.operators(model).conserved_basis
    raw = np.linspace(-1.0, 1.0, len(y))
    keeps = raw.copy()
    keeps[:-1] = Q @ (Q.T @ raw[:-1])
    assert np.allclose(G @ _stage_solve(args, y, H, rows, keeps), keeps, rtol=0, atol=1e-7)
    assert not np.allclose(G @ _stage_solve(args, y, H, rows, raw), raw, rtol=0, atol=1e-4)


def _one_step(args, y, h, rows):
    out = y.copy()
    t, _, steps, _, _ = sk.rodas4_advance(out, 0.0, h, h, 1e6, 1e6, 1, rows, *args)
    assert (steps, t) == (1, h)
    return out


def test_rodas4_has_local_order_five():
    """One step of size h has error ~ h^5 (order 4): halving h divides it by about 32.
    Wrong variant: the Jacobian without its rank-2 part (a plausible slip: the band part
    alone), with which a Rosenbrock method loses its order (ratio well below 20)."""
    model = WellMixed(9, 3)
    run, args, y = _system_at(model, 0.1, 5.0, True)
    rows = mf._rank_rows(model)

    def error(h, rows):
        ref = mf._Integrator(model, run.system, "adaptive", 0.01, 1e-14, 1e-40, y.copy(), 0.0,
                             1e-3)
        while ref.t < h:
            ref.advance(h)
        return np.max(np.abs(_one_step(args, y, h, rows) - ref.y))

    right = [error(h, rows) / error(h / 2, rows) for h in (0.4, 0.2)]
    assert all(20 < r < 50 for r in right), right
    wrong = [error(h, NONE) / error(h / 2, NONE) for h in (0.4, 0.2)]
    assert all(r < 12 for r in wrong), wrong


@pytest.mark.parametrize("method, err", [("stiff", (1e-7, 1e-6)), ("rodas4", (1e-8, 1e-8))])
def test_stiff_agrees_with_dormand_prince(method, err):
    """From the well-mixed start to t = 300, every component above 1e-6 within ``err[0]``
    (relative) of Dormand-Prince, every one above 1e-20 within ``err[1]``, for the paper's
    rule, an asymmetric one (no A/B-mirror reduction) and push moves (rank 4). CVODE's BDF
    is the least accurate at the same rtol (measured: 2e-8 on the bulk, 1e-7 on a small
    component for T_A = 3, T_B = 4; 1e-9 for the others): it weighs the error in the root mean
    square over the components, and its local errors accumulate."""
    for model in (WellMixed(9, 3), WellMixed(9, rule=rules.threshold(3, T_B=4)),
                  WellMixed(9, rule=rules.from_options(T=3, push=True))):
        a = mf.integrate(model, 0.1, t_max=300.0, method="adaptive", record=False)
        s = mf.integrate(model, 0.1, t_max=300.0, method=method, record=False)
        rel = np.abs(s.F_end / np.where(a.F_end > 0, a.F_end, 1.0) - 1)
        assert np.max(rel[a.F_end > 1e-6]) < err[0]
        assert np.max(rel[a.F_end > 1e-20]) < err[1]
        assert s.conservation_error < 1e-12
        assert s.method == method and s.rtol == 1e-10 and s.t_end == 300.0


def test_stiff_takes_long_steps_in_the_bottleneck():
    """Just below rho_c (K = 9, T = 3) the run lingers near the saddle-node for t ~ 1e6:
    Dormand-Prince is held to h ~ 3 by stability there, CVODE's BDF is not: at least 20 times
    fewer evaluations of eq. (2) (Dormand-Prince: 6 per step; CVODE's ``steps`` counts them,
    measured 4865 against 94000 x 6), and both end jammed."""
    model = WellMixed(9, 3)
    rho = STORED[(9, 3)][0] - 1e-7
    a = mf.integrate(model, rho, method="adaptive", record=False, t_limit=2e7)
    s = mf.integrate(model, rho, method="stiff", record=False, t_limit=2e7)
    assert a.outcome == s.outcome == "jammed"
    assert s.steps * 20 < a.steps * 6
    assert abs(s.x_inf - a.x_inf) < 1e-8


@pytest.mark.parametrize("method", ["stiff", "rodas4"])
def test_stiff_needs_a_rule_that_factorises(method):
    logit = WellMixed(9, rule=rules.from_options(T=3, temperature=0.5, compare="origin"))
    with pytest.raises(SchellingError, match="factorises"):
        mf.integrate(logit, 0.1, t_max=1.0, method=method)
    assert mf.resolve_method(logit, method) == "adaptive"
    assert mf.resolve_method(WellMixed(9, 3), method) == method
    with pytest.raises(SchellingError, match="method must be one of"):
        mf.integrate(WellMixed(9, 3), 0.1, t_max=1.0, method="rodas")


# (model, stored (K, T) whose 1e-6 bracket seeds the search, tol)
OVERLAP = [
    pytest.param(lambda: WellMixed(3, 1), (3, 1), 1e-9, id="K3-T1-edge"),
    pytest.param(lambda: WellMixed(9, 3), (9, 3), 1e-8, id="K9-T3"),
    pytest.param(lambda: WellMixed(9, 4), (9, 4), 1e-8, id="K9-T4-edge"),
    pytest.param(lambda: WellMixed(9, rule=rules.threshold(3, T_B=4)), None, 1e-7,
                 id="K9-TA3-TB4"),
    pytest.param(lambda: WellMixed(9, 3, phi=0.4), None, 1e-7, id="K9-T3-phi0.4"),
    pytest.param(lambda: WellMixed(9, rule=rules.from_options(T=3, push=True)), (9, 3), 1e-8,
                 id="K9-push-T3"),
    pytest.param(lambda: WellMixed(9, 3), (9, 3), 1e-9, id="K9-T3-1e-9",
                 marks=pytest.mark.slow),
    pytest.param(lambda: WellMixed(9, rule=rules.threshold(3, T_B=4)), None, 1e-8,
                 id="K9-TA3-TB4-1e-8", marks=pytest.mark.slow),
    pytest.param(lambda: WellMixed(12, rule=rules.threshold(5, T_B=3), phi=0.6), None, 1e-7,
                 id="K12-TA5-TB3-phi0.6", marks=pytest.mark.slow),
    pytest.param(lambda: WellMixed(15, 7), (15, 7), 1e-8, id="K15-T7-edge",
                 marks=pytest.mark.slow),
]


def _seed_bracket(key) -> tuple[float, float] | None:
    if key is None:
        return None
    lo, hi = STORED[key]
    return lo - 1e-6, hi + 1e-6


def _brackets_overlap(model, key, tol, method):
    found = {m: jamming_point(model, tol=tol, method=m, eigen=False, progress=False,
                              bracket=_seed_bracket(key)) for m in ("adaptive", method)}
    (a_lo, a_hi), (s_lo, s_hi) = found["adaptive"].bracket, found[method].bracket
    assert a_hi - a_lo <= tol and s_hi - s_lo <= tol
    assert found[method].method == method
    return max(a_lo, s_lo) < min(a_hi, s_hi)


@pytest.mark.parametrize("make, key, tol", OVERLAP)
def test_stiff_and_dormand_prince_brackets_overlap(make, key, tol):
    """rho_c certified by the outcomes of each integrator: the two brackets (jammed below,
    segregated above, each of width <= tol) overlap, so the values agree within tol."""
    assert _brackets_overlap(make(), key, tol, "stiff")


def _dopri_points() -> dict[tuple[int, int], dict]:
    """The (K, T) diagram Dormand-Prince found at 1e-6 (0.2.0's shipped one, kept as test
    data)."""
    import json
    from pathlib import Path

    path = Path(__file__).parents[1] / "data" / "phase-diagram-K30-tol1e-6-dopri.jsonl"
    return {(p["K"], p["T"]): p for p in map(json.loads, path.read_text().splitlines())}


@pytest.mark.slow
@pytest.mark.parametrize("T", [10, 14])
def test_stiff_at_K30_lies_inside_dormand_princes_bracket(T):
    """At K = 30 a live Dormand-Prince search near rho_c takes minutes; the stiff search (to
    1e-8, from a start 1e-6 outside Dormand-Prince's 1e-6 bracket) must land inside that
    bracket, the edge T = (K - 2)/2 = 14 included."""
    dp = _dopri_points()[(30, T)]
    assert dp["method"] == "adaptive"
    lo_dp, hi_dp = dp["bracket"]
    jp = jamming_point(WellMixed(30, T), tol=1e-8, method="stiff", eigen=False,
                       progress=False, bracket=(lo_dp - 1e-6, hi_dp + 1e-6))
    lo, hi = jp.bracket
    assert 0 < hi - lo <= 1e-8 and lo_dp <= lo < hi <= hi_dp


@pytest.mark.slow
@pytest.mark.parametrize("make, key, tol", [OVERLAP[0], OVERLAP[3]])
def test_rodas4_and_dormand_prince_brackets_overlap(make, key, tol):
    assert _brackets_overlap(make(), key, tol, "rodas4")


def test_the_stored_diagram_agrees_with_dormand_prince_at_1e6():
    """The stored phase diagram (tol 1e-9, the stiff integrator: every 3 <= K <= 30,
    1 <= T <= K/2) against the one computed with Dormand-Prince at tol 1e-6 (kept as
    tests/data/phase-diagram-K30-tol1e-6-dopri.jsonl): the same (K, T) have a transition, and
    every 1e-9 bracket lies inside the corresponding 1e-6 one. Each point records its
    tolerance, integrator and version."""

    coarse = _dopri_points()
    fine = stored_points()
    assert sorted((p["K"], p["T"]) for p in fine) == sorted(coarse)
    assert len(fine) == sum(K // 2 for K in range(3, 31))
    for p in fine:
        q = coarse[(p["K"], p["T"])]
        assert (p["tol"], p["method"], p["strategy"]) == (1e-9, "stiff", "guided")
        assert q["method"] == "adaptive" and q["tol"] == 1e-6
        assert p["schelling_version"] and p["has_transition"] == q["has_transition"]
        if p["has_transition"]:
            (lo, hi), (qlo, qhi) = p["bracket"], q["bracket"]
            assert 0 < hi - lo <= 1e-9 and qlo <= lo < hi <= qhi
