"""The settling criterion of eq. (2): injectable, and its outcomes robust to a factor 10 in each
constant (measured in benchmarks/measure_settling.py; evidence in schelling.wellmixed.settling),
with either integrator that decides outcomes (Dormand-Prince and the stiff RODAS4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from schelling import WellMixed, rules
from schelling.errors import SchellingError
from schelling.figures.phase import stored_points
from schelling.wellmixed import meanfield as mf
from schelling.wellmixed.jamming import jamming_point, outcome
from schelling.wellmixed.settling import DEFAULT, SettlingCriterion, decisions

STORED = {(p["K"], p["T"]): p["bracket"] for p in stored_points()}


def _factor_ten() -> list[SettlingCriterion]:
    """Each constant x10 and /10 (NOISE_CHECKS: 200 and 2 checks)."""
    return [DEFAULT.scaled(name, f) for name in DEFAULT.names() for f in (0.1, 10.0)]


@pytest.fixture(scope="module")
def asym_bracket() -> tuple[float, float]:
    """rho_c of an asymmetric rule (T_A = 3, T_B = 4), by a short bisection."""
    jp = jamming_point(WellMixed(9, rule=rules.threshold(3, T_B=4)), tol=1e-5, eigen=False,
                       bracket=(0.02, 0.06), progress=False)
    return jp.bracket


# (model, (K, T) of the stored rho_c or "asym", side and distance from the bracket, early)
CASES = [
    (lambda: WellMixed(3, 1), (3, 1), -1e-5, False),  # T = K/2 - 1/2, near
    (lambda: WellMixed(3, 1), (3, 1), +1e-5, False),
    (lambda: WellMixed(3, 1), (3, 1), +0.3, False),  # settles on the round-off plateau
    (lambda: WellMixed(9, 3), (9, 3), -1e-5, False),
    (lambda: WellMixed(9, 3), (9, 3), +1e-4, False),
    (lambda: WellMixed(9, 3), (9, 3), -0.03, False),  # far
    (lambda: WellMixed(9, 3), (9, 3), +0.1, False),
    (lambda: WellMixed(9, 4), (9, 4), -1e-4, False),  # T = K/2 - 1/2
    (lambda: WellMixed(9, 4), (9, 4), +1e-4, True),
    (lambda: WellMixed(9, rule=rules.threshold(3, T_B=4)), "asym", -1e-4, False),
    (lambda: WellMixed(9, rule=rules.threshold(3, T_B=4)), "asym", +1e-3, True),
    (lambda: WellMixed(9, rule=rules.threshold(3, T_B=4)), "asym", +0.1, False),
]


def _rho(key, offset: float, asym_bracket) -> float:
    lo, hi = asym_bracket if key == "asym" else STORED[key]
    return lo + offset if offset < 0 else hi + offset


@pytest.mark.parametrize("method", ["adaptive", "stiff"])
@pytest.mark.parametrize("make, key, offset, early", CASES)
def test_a_factor_ten_in_any_constant_keeps_the_outcome(make, key, offset, early, method,
                                                        asym_bracket):
    model = make()
    rho = _rho(key, offset, asym_bracket)
    ref, *moved = decisions(model, rho, [DEFAULT, *_factor_ten()], early=early, method=method)
    assert ref.outcome == ("jammed" if offset < 0 else "segregated")
    assert [d.outcome for d in moved] == [ref.outcome] * len(moved)


@pytest.mark.parametrize("method", ["adaptive", "stiff"])
def test_decisions_are_those_of_the_integrator(method):
    model = WellMixed(9, 3)
    later = DEFAULT.scaled("JAM_W_TOL", 0.01)
    for rho, expected in ((0.0795, "jammed"), (0.0797, "segregated")):
        got = decisions(model, rho, [DEFAULT, later], method=method)
        for d, crit in zip(got, (DEFAULT, later), strict=True):
            tr = outcome(model, rho, settling=crit, method=method)
            assert (d.outcome, d.t_settle) == (expected, tr.t_settle)
            assert tr.outcome == expected
    # the stricter jam threshold decided the jammed run at a later check
    jammed = decisions(model, 0.0795, [DEFAULT, later], method=method)
    assert jammed[1].t_settle > jammed[0].t_settle


def test_the_mobility_guard_is_needed():
    """Wrong variant: settle on a small max |dF/dt| alone (no W >= SEG_W_MIN guard). A run
    approaching its jammed state moves ever more slowly, and is called 'mixed'."""
    wrong = SettlingCriterion(seg_w_min=1e-300)
    for rho in (0.05, STORED[(9, 3)][0] - 1e-5):
        right, bad = decisions(WellMixed(9, 3), rho, [DEFAULT, wrong])
        assert right.outcome == "jammed"
        assert bad.outcome == "mixed"


def _unstable_absorbing_state(model: WellMixed, eps: float = 1e-25) -> np.ndarray:
    """Every patch (3, 3, 3) (K = 9, T = 3: nobody accepts a vacancy, W = 0) with eps moved
    to (4, 2, 3) and (2, 4, 3): W ~ 1e-25, and the absorbing state is unstable (lambda > 0).
    W grows like exp(lambda t) and is still below JAM_W_TOL at the first check."""
    S = model.states
    F = np.zeros(model.n_states)
    F[S.index[3, 3]] = 1.0 - 2 * eps
    F[S.index[4, 2]] = F[S.index[2, 4]] = eps
    return F


def test_small_mobility_alone_does_not_make_a_jam(monkeypatch):
    """An absorbing state with lambda > 0 unjams; deciding 'jammed' on W <= JAM_W_TOL alone
    (the wrong variant: every lambda taken as stable) calls it jammed at the first check."""
    model = WellMixed(9, 3)
    F0 = _unstable_absorbing_state(model)
    rho = float(model.states.v @ F0 / model.K)
    assert mf.mobility(model, F0) < DEFAULT.jam_w_tol
    assert mf.jammed_growth_rate(model, F0) > 0
    right = mf.integrate(model, rho, initial=F0)  # checked at every recorded time
    assert right.outcome == "segregated"
    monkeypatch.setattr(mf, "jammed_growth_rate", lambda model, F: -math.inf)
    wrong = mf.integrate(model, rho, initial=F0)
    assert wrong.outcome == "jammed"


class _CountedPlateau(mf._Settling):
    """Wrong variant (the criterion without the age condition): a plateau is NOISE_CHECKS
    checks without halving max |dF/dt|, however young the run."""

    def plateau(self, t: float) -> bool:
        return self.stalled >= self.criterion.noise_checks


def _first_plateau(settling: mf._Settling, times: np.ndarray, rates: np.ndarray,
                   below: float) -> float:
    for t, r in zip(times, rates, strict=True):
        settling.observe(float(t), float(r))
        if settling.plateau(float(t)) and r < below:
            return float(t)
    return math.inf


def test_a_slow_relaxation_is_not_a_round_off_plateau():
    """max |dF/dt| of K = 9, T_A = 3, T_B = 4 just above rho_c falls like t^-2.1 (2.3e-10 at
    t = 2e7, checks every ~6000; benchmarks/measure_settling.py): never a plateau. With
    NOISE_RATE_TOL x 10 the counted plateau declared it settled at rate < 1e-9 (t ~ 1.2e7),
    where the package's criterion leaves it undecided at t_limit: a factor 10 changed the
    outcome. A true round-off floor (flat) is a plateau for both."""
    times = np.arange(6000.0, 2e7, 6000.0)
    decaying = 2.3e-10 * (2e7 / times) ** 2.1
    crit = DEFAULT.scaled("NOISE_RATE_TOL", 10)
    assert _first_plateau(mf._Settling(criterion=crit), times, decaying, 1e-9) == math.inf
    assert _first_plateau(_CountedPlateau(criterion=crit), times, decaying, 1e-9) < 2e7
    flat = np.where(times < 1e5, 1e-8 * (1e5 / times), 1e-12)
    for settling in (mf._Settling(), _CountedPlateau()):
        assert _first_plateau(settling, times, flat, DEFAULT.noise_rate_tol) <= 2.5e5


def test_scaled_moves_one_constant():
    moved = DEFAULT.scaled("JAM_ETA", 10)
    assert moved.jam_eta == pytest.approx(10 * DEFAULT.jam_eta)
    assert [getattr(moved, n) for n in DEFAULT.names() if n != "jam_eta"] == \
        [getattr(DEFAULT, n) for n in DEFAULT.names() if n != "jam_eta"]
    assert DEFAULT.scaled("noise_checks", 0.1).noise_checks == 2
    assert DEFAULT.scaled("noise_checks", 1e-6).noise_checks == 1
    assert (mf.JAM_ETA, mf.JAM_W_TOL, mf.SEG_W_MIN, mf.SETTLE_RATE_TOL, mf.NOISE_RATE_TOL,
            mf.NOISE_CHECKS) == tuple(getattr(DEFAULT, n) for n in DEFAULT.names())


@pytest.mark.parametrize("bad", [
    lambda: DEFAULT.scaled("JAM_TOL", 2), lambda: DEFAULT.scaled("jam_eta", 0),
    lambda: SettlingCriterion(jam_eta=-1), lambda: SettlingCriterion(seg_w_min=math.inf),
    lambda: SettlingCriterion(noise_checks=2.5), lambda: SettlingCriterion(noise_checks=0),
    lambda: mf.integrate(WellMixed(9, 3), 0.1, settling={"jam_eta": 1}),
    lambda: decisions(WellMixed(9, 3), 0.1, []),
    lambda: decisions(WellMixed(9, 3), 0.1, [DEFAULT], method="euler"),
])
def test_bad_criteria_are_refused(bad):
    with pytest.raises(SchellingError):
        bad()
