"""The jamming transition: rho_c two ways, Euler's shift, R and its exponent, x_inf(rho)."""

import numpy as np
import pytest

from schelling import SchellingError, WellMixed
from schelling.wellmixed.jamming import jamming_point, relaxation_times, x_inf_curve

MODEL = WellMixed(9, 3)
CONVERGED_RHO_C = 0.0796145  # converged integrator, K = 9, T = 3
PAPER_RHO_C = 0.079615  # the paper: forward Euler


@pytest.fixture(scope="module")
def rho_c_point():
    return jamming_point(MODEL, tol=1e-9)


def test_rho_c_by_bisection(rho_c_point):
    jp = rho_c_point
    assert jp.has_transition
    lo, hi = jp.bracket
    assert 0 < hi - lo <= 1e-9
    assert abs(jp.rho_c - CONVERGED_RHO_C) < 1e-7


def test_eigenvalue_extrapolation_agrees_with_bisection(rho_c_point):
    est = rho_c_point.eigenvalue
    assert est is not None
    assert abs(est.rho_c - rho_c_point.rho_c) < 5e-9
    lam = np.array(est.growth_rate)
    assert np.all(lam < 0)
    # saddle-node: lambda^2 / (rho_c - rho) tends to a constant
    ratio = lam**2 / (rho_c_point.rho_c - np.array(est.rho))
    assert np.ptp(ratio) / ratio.mean() < 0.2


def test_outcome_flips_across_the_bracket(rho_c_point):
    from schelling.wellmixed.jamming import outcome

    lo, hi = rho_c_point.bracket
    assert outcome(MODEL, lo).outcome == "jammed"
    assert outcome(MODEL, hi).outcome == "segregated"


def test_euler_shifts_rho_c_linearly_in_dt(rho_c_point):
    shifts = []
    for dt in (0.2, 0.1):
        jp = jamming_point(MODEL, tol=2e-7, method="euler", dt=dt, bracket=(0.0796, 0.0798),
                           eigen=False)
        shifts.append((jp.rho_c - rho_c_point.rho_c) / dt)
    # Euler shifts rho_c by about +7.8e-5 dt
    for s in shifts:
        assert s == pytest.approx(7.8e-5, rel=0.06)


@pytest.mark.slow
def test_euler_with_dt_001_gives_the_papers_rho_c():
    jp = jamming_point(MODEL, tol=1e-6, method="euler", dt=0.01, bracket=(0.07961, 0.07962),
                       eigen=False)
    assert round(jp.rho_c, 6) == PAPER_RHO_C
    assert jp.rho_c > CONVERGED_RHO_C


def test_relaxation_time_exponent_is_minus_one_half(rho_c_point):
    fit = relaxation_times(MODEL, np.geomspace(1e-6, 1e-2, 9), rho_c=rho_c_point.bracket[1])
    assert fit.exponent == pytest.approx(-0.5, abs=0.02)
    assert np.all(np.diff(fit.R) < 0)  # R grows as rho -> rho_c
    assert fit.R[0] > 1e4


def test_x_inf_curve_jams_below_and_segregates_above(rho_c_point):
    rho = np.array([0.03, 0.06, 0.079, 0.081, 0.1, 0.2])
    ds = x_inf_curve(MODEL, rho)
    out = ds["outcome"].values
    below = rho < rho_c_point.rho_c
    assert np.all(out[below] == "jammed")
    assert np.all(out[~below] == "segregated")
    assert np.all((ds["x_inf"].values[below] > 0.44) & (ds["x_inf"].values[below] < 0.5))
    assert np.all(ds["x_inf"].values[~below] < 0.01)


def test_no_transition_is_reported_not_invented():
    jp = jamming_point(WellMixed(4, 2), tol=1e-4, eigen=False)
    assert not jp.has_transition
    assert jp.rho_c is None
    assert "no jammed phase" in jp.note


@pytest.mark.parametrize(("kwargs", "fragment"), [
    ({"tol": 1e-14}, "cannot be met"),
    ({"tol": -1.0}, "positive"),
    ({"bracket": (0.1, 0.05)}, "first smaller"),
    ({"bracket": (0.09, 0.1)}, "does not jam"),
])
def test_bad_jamming_requests(kwargs, fragment):
    with pytest.raises(SchellingError, match=fragment):
        jamming_point(MODEL, eigen=False, **kwargs)


# ----------------------------------------------------------------------------------------
# the guided search: probes placed by extrapolating lambda_PF, the bracket still certified
# ----------------------------------------------------------------------------------------
from schelling import rules  # noqa: E402
from schelling.wellmixed import jamming  # noqa: E402

ASYMMETRIC = WellMixed(9, rule=rules.threshold(3, T_B=4))  # rho_c ~ 0.03726
GUIDED_CASES = [(MODEL, (0.07, 0.09)), (ASYMMETRIC, (0.03, 0.045))]


def _certified(model, bracket, tol):
    """Both ends of the bracket are what they claim: jammed below, segregated above."""
    lo, hi = bracket
    choice = jamming.IntegratorChoice()
    return (0 < hi - lo <= tol and choice.decide(model, lo).outcome == "jammed"
            and choice.decide(model, hi).outcome == "segregated")


@pytest.fixture(scope="module")
def guided_and_bisection():
    out = {}
    for model, br in GUIDED_CASES:
        out[model.label] = tuple(jamming_point(model, tol=1e-6, bracket=br, eigen=False,
                                               strategy=s) for s in ("guided", "bisection"))
    return out


@pytest.mark.parametrize(("model", "br"), GUIDED_CASES, ids=["K9T3", "asymmetric"])
def test_guided_bracket_is_certified_and_agrees_with_bisection(guided_and_bisection, model, br):
    guided, plain = guided_and_bisection[model.label]
    assert guided.strategy == "guided" and plain.strategy == "bisection"
    assert _certified(model, guided.bracket, 1e-6)
    # both brackets hold rho_c: they overlap, and their midpoints agree within tol
    assert max(guided.bracket[0], plain.bracket[0]) < min(guided.bracket[1], plain.bracket[1])
    assert abs(guided.rho_c - plain.rho_c) <= 1e-6


def test_guided_search_takes_fewer_runs(guided_and_bisection):
    for guided, plain in guided_and_bisection.values():
        assert guided.integrations <= plain.integrations - 5


def _uncertified_guided(model, choice, br, tol, tick):
    """WRONG: takes the first extrapolated rho_c as the answer, without deciding the outcome
    at the ends of the bracket it reports."""
    while (fit := jamming._extrapolate(br.jammed, br.lo)) is None:
        jamming._probe(model, choice, br, 0.5 * (br.lo + br.hi), tol, tick)
    br.lo, br.hi = fit[0] - tol / 2, fit[0] + tol / 2


def test_an_uncertified_estimate_fails_the_certificate(monkeypatch):
    monkeypatch.setattr(jamming, "_guided", _uncertified_guided)
    jp = jamming_point(MODEL, tol=1e-6, bracket=(0.07, 0.09), eigen=False)
    assert not _certified(MODEL, jp.bracket, 1e-6)


def test_a_sign_flip_in_the_extrapolation_falls_back_to_bisection(monkeypatch,
                                                                  guided_and_bisection):
    _, plain = guided_and_bisection[MODEL.label]
    extrapolate = jamming._extrapolate

    def flipped(jammed, lo):  # WRONG: the estimate on the wrong side of the last jammed run
        fit = extrapolate(jammed, lo)
        return None if fit is None else (2 * lo - fit[0], fit[1])

    monkeypatch.setattr(jamming, "_extrapolate", flipped)
    wrong = jamming_point(MODEL, tol=1e-6, bracket=(0.07, 0.09), eigen=False)
    assert _certified(MODEL, wrong.bracket, 1e-6)  # still right: every probe is certified ...
    # ... but it fails test_guided_search_takes_fewer_runs: no faster than bisection
    assert not wrong.integrations <= plain.integrations - 5


def _saddle_node(rho_c, lam, c2=-100.0, c3=-3e3):
    return [(rho_c + c2 * g * g + c3 * abs(g) ** 3, g) for g in lam]


def test_extrapolation_recovers_rho_c_of_a_saddle_node():
    lam = [-1e-3, -3e-4, -1e-4]
    jammed = _saddle_node(0.08, lam)
    rho_hat, err = jamming._extrapolate(jammed, lo=jammed[-1][0])
    assert rho_hat == pytest.approx(0.08, abs=1e-13)
    # the error scale is that of the two-point estimate (c3 = 0) from the nearest two runs
    two = np.polyfit([g * g for g in lam[1:]], [r for r, _ in jammed[1:]], 1)[1]
    assert err == pytest.approx(abs(two - 0.08), rel=1e-6)
    # a wrong model (rho linear in lambda, not lambda^2) misses rho_c by far more than err
    lin = np.polyfit(lam[1:], [r for r, _ in jammed[1:]], 1)[1]
    assert abs(lin - 0.08) > 10 * err
    assert jamming._extrapolate(jammed[:1], lo=jammed[0][0]) is None


def test_bad_strategy_is_refused():
    with pytest.raises(SchellingError, match="strategy must be one of"):
        jamming_point(MODEL, strategy="newton")


# K = 25, T = 1: the jammed states just below rho_c relax on a time of order 1/|lambda| ~ 1e6
SLOW_MODEL = WellMixed(25, 1)
SLOW_RHO = 0.6903650041145607  # a probe of the search, about 2e-7 below rho_c


def test_a_slowly_relaxing_jammed_state_needs_the_stiff_time_limit():
    from schelling.wellmixed.jamming import BISECTION_T_LIMIT, STIFF_T_LIMIT, outcome

    short = outcome(SLOW_MODEL, SLOW_RHO, method="stiff", t_limit=BISECTION_T_LIMIT)
    assert short.outcome == "undecided"  # the explicit integrators' limit is too short here
    full = outcome(SLOW_MODEL, SLOW_RHO)  # default: the stiff integrator and its limit
    assert full.outcome == "jammed"
    assert BISECTION_T_LIMIT < full.t_settle < STIFF_T_LIMIT
    assert -1e-6 < full.growth_rate < 0


def test_the_slow_point_is_bracketed_to_1e_9():
    from schelling.figures.phase import stored_points

    stored = next(p["bracket"] for p in stored_points() if (p["K"], p["T"]) == (25, 1))
    jp = jamming_point(SLOW_MODEL, tol=1e-9, eigen=False, bracket=(0.6903, 0.69037))
    lo, hi = jp.bracket
    assert 0 < hi - lo <= 1e-9
    assert max(lo, stored[0]) < min(hi, stored[1])  # overlaps the stored diagram's bracket
