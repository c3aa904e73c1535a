"""Model A with a move rule and unequal groups: the default is today's model exactly; the
general machinery (pair kernel, thinning) agrees with the factorised one; the kernels match
their references number for number for every kind of rule; mirror symmetry; the logit limit;
bad input. (The statistical agreement with the mean field: tests/statistical.)"""

from __future__ import annotations

import itertools
import json
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest

from schelling import rules
from schelling.cli import main
from schelling.errors import SchellingError
from schelling.seeds import replicate_rng
from schelling.studies.phase_diagram import model_at, phase_diagram
from schelling.wellmixed import WellMixed, reference, stochastic
from schelling.wellmixed.jamming import jamming_point
from schelling.wellmixed.meanfield import (
    evolution_rate,
    integrate,
    jacobian,
    jammed_growth_rate,
    mirror,
    mobility,
    operators,
)
from schelling.wellmixed.stochastic import simulate

PAPER = WellMixed(9, 3)
#: threshold(3) spelled as a table: the general path, no Threshold class involved
TABLE = WellMixed(9, rule=rules.tabulated([1, 1, 1, 0, 0, 0, 0, 0, 0]))


@dataclass(frozen=True)
class PairThreshold(rules.Rule):
    """threshold(3) declared as not factorising: it takes the O(n^2) kernel and the pair
    tables of the engines."""

    name: ClassVar[str] = "pair_threshold"

    @property
    def factorises(self) -> bool:
        return False

    def _pair(self, c, lo, uo, ld, ud):
        return 1.0 if ud < 3 else 0.0

    def describe(self):
        return {"rule": self.name}


PAIRS = WellMixed(9, rule=PairThreshold())


def test_the_paper_model_is_the_threshold_rule():
    assert PAPER == WellMixed(9, rule=rules.threshold(3))
    assert hash(PAPER) == hash(WellMixed(9, rule=rules.threshold(3)))
    assert PAPER.T == 3 and PAPER.phi == 0.5 and PAPER.symmetric
    assert WellMixed(9, rule=rules.threshold(3, T_B=4)).T is None
    assert WellMixed(9, rule=rules.threshold(3, strict=False)).T is None
    assert not WellMixed(9, 3, phi=0.4).symmetric
    back = rules.from_dict(json.loads(json.dumps(PAPER.rule_provenance["rule"])))
    assert WellMixed(9, rule=back) == PAPER


def test_the_default_through_a_table_gives_today_bit_for_bit():
    a = integrate(PAPER, 0.079, t_max=3000.0)
    b = integrate(TABLE, 0.079, t_max=3000.0)
    np.testing.assert_array_equal(a.F, b.F)
    np.testing.assert_array_equal(a.x, b.x)
    assert a.outcome == b.outcome
    jp_a = jamming_point(PAPER, tol=1e-5, eigen=False)
    jp_b = jamming_point(TABLE, tol=1e-5, eigen=False)
    assert jp_a.bracket == jp_b.bracket
    assert jp_a.bracket[0] < 0.0796145 < jp_a.bracket[1]
    for engine in ("micro", "rejection-free"):
        kw = dict(N=60, rho=0.1, t_max=60, replicates=2, seed=4, engine=engine,
                  record_counts=True)
        np.testing.assert_array_equal(simulate(PAPER, **kw).data["counts"].values,
                                      simulate(TABLE, **kw).data["counts"].values)


def test_the_pair_machinery_agrees_with_the_factorised_one():
    assert operators(PAIRS).dense and not operators(PAPER).dense
    F = integrate(PAPER, 0.1, t_max=20.0).F_end
    np.testing.assert_allclose(evolution_rate(PAIRS, F), evolution_rate(PAPER, F), atol=1e-17)
    np.testing.assert_allclose(jacobian(PAIRS, F), jacobian(PAPER, F), atol=1e-15)
    assert mobility(PAIRS, F) == pytest.approx(mobility(PAPER, F), rel=1e-12)
    a = integrate(PAPER, 0.06)
    b = integrate(PAIRS, 0.06)
    assert a.outcome == b.outcome == "jammed"
    assert b.x_inf == pytest.approx(a.x_inf, abs=1e-9)
    assert b.growth_rate == pytest.approx(a.growth_rate, rel=1e-6)
    assert jammed_growth_rate(PAIRS, a.F_end) == pytest.approx(a.growth_rate, rel=1e-9)
    # the engines draw the same numbers: 0/1 probabilities need no extra draw
    for engine in ("micro", "rejection-free"):
        kw = dict(N=40, rho=0.2, t_max=40, replicates=2, seed=8, engine=engine,
                  record_counts=True)
        np.testing.assert_array_equal(simulate(PAPER, **kw).data["counts"].values,
                                      simulate(PAIRS, **kw).data["counts"].values)


RULES = {
    "asymmetric": (rules.threshold(2, T_B=4), 0.5),
    "fraction": (rules.fraction_threshold(0.4), 0.5),
    "logit": (rules.logit(0.4, 3), 0.5),
    "logit-origin": (rules.logit(0.5, compare="origin"), 0.5),
    "push": (rules.push(rules.threshold(3)), 0.5),
    "push-logit-origin": (rules.push(rules.logit(0.3, compare="origin")), 0.5),
    "unequal": (rules.threshold(3), 0.4),
}


@pytest.mark.parametrize("engine", ["micro", "rejection-free"])
@pytest.mark.parametrize("kind", list(RULES))
def test_kernels_equal_their_references_for_every_kind_of_rule(kind, engine):
    rule, phi = RULES[kind]
    model = WellMixed(9, rule=rule, phi=phi)
    N, rho, t_max, threshold = 12, 0.3, 40.0, 0.3
    runs = simulate(model, N=N, rho=rho, t_max=t_max, seed=3, engine=engine, record_every=0.5,
                    record_counts=True, jam_threshold=threshold, replicate_ids=[2])
    n_A, n_B = rules.agent_numbers(rho, phi, N, 9)
    rec = np.append(stochastic._steps_of(runs.t, N),
                    stochastic._steps_of(np.array([t_max]), N))
    rng = replicate_rng(3, 2)
    occ = stochastic.random_city(rng, N, 9, n_A, n_B)
    if engine == "micro":
        ref = reference.micro(model, occ, rec, rng, threshold)
    else:
        ref = reference.rejection_free(model, stochastic.counts_of_city(model, occ), rec, rng,
                                       threshold)
    assert ref.moves > 5
    np.testing.assert_array_equal(runs.data["counts"].values[0], ref.counts[:-1])
    assert int(runs.data["moves"].values[0]) == ref.moves
    assert runs.n_A == n_A and runs.n_B == n_B


def test_probabilistic_rules_draw_more_numbers_only_when_needed():
    """The micro engine's stream: one word a step for 0/1 rules; more for logit moves, and the
    result does not depend on how the stream is cut into buffers."""
    model = WellMixed(9, rule=rules.logit(0.4))
    N, rho = 15, 0.25
    n = stochastic.agents_per_type(N, 9, rho)
    rec = np.arange(0, 30 * N + 1, 7, dtype=np.int64)
    out = []
    for chunk in (5, 1 << 16):
        for engine in ("micro", "rejection-free"):
            rng = replicate_rng(9, 0)
            occ = stochastic.random_city(rng, N, 9, n, n)
            if engine == "micro":
                out.append(stochastic.run_micro(model, occ, rec, rng, 0.3, chunk=chunk))
            else:
                out.append(stochastic.run_rejection_free(
                    model, stochastic.counts_of_city(model, occ), rec, rng, 0.3, chunk=chunk,
                    max_moves=3 if chunk == 5 else 1 << 20))
    for a, b in ((out[0], out[2]), (out[1], out[3])):
        assert a.moves > 10
        np.testing.assert_array_equal(a.counts, b.counts)


def test_envelope_quantum_keeps_totals_exact():
    assert stochastic.envelope_quantum(9000) == 4096
    assert stochastic.envelope_quantum(2**26) == 1
    for NK in (9, 9000, 10**6, 3 * 10**7):
        Q = stochastic.envelope_quantum(NK)
        assert (NK * Q) ** 2 <= 2**52 and Q & (Q - 1) == 0


def test_swapping_A_and_B_with_phi_mirrors_the_mean_field():
    one = WellMixed(9, rule=rules.threshold(3, T_B=4), phi=0.4)
    two = WellMixed(9, rule=rules.threshold(4, T_B=3), phi=0.6)
    t = np.array([0.0, 10.0, 100.0, 1000.0])
    a = integrate(one, 0.1, t_max=1000.0, t_eval=t)
    b = integrate(two, 0.1, t_max=1000.0, t_eval=t)
    np.testing.assert_allclose(a.F[:, mirror(one)], b.F, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(a.W_A, b.W_B, rtol=1e-9)
    # and A and B do differ here: the mirror is not the identity
    assert np.abs(a.F - b.F).max() > 1e-3


def test_symmetric_reduction_only_where_it_is_exact():
    with pytest.raises(SchellingError, match="symmetric"):
        integrate(WellMixed(9, rule=rules.threshold(3, T_B=4)), 0.1, t_max=1.0, symmetric=True)
    with pytest.raises(SchellingError, match="symmetric"):
        integrate(WellMixed(9, 3, phi=0.4), 0.1, t_max=1.0, symmetric=True)
    a = integrate(WellMixed(9, rule=rules.logit(0.3)), 0.1, t_max=50.0, symmetric=True)
    b = integrate(WellMixed(9, rule=rules.logit(0.3)), 0.1, t_max=50.0, symmetric=False)
    np.testing.assert_allclose(a.F_end, b.F_end, rtol=1e-8, atol=1e-15)


def test_unequal_groups_start_and_conserve_phi():
    model = WellMixed(9, 3, phi=0.3)
    F = model.well_mixed_state(0.2)
    S = model.states
    assert F.sum() == pytest.approx(1.0)
    assert F @ S.a / 9 == pytest.approx(0.3 * 0.8)
    assert F @ S.b / 9 == pytest.approx(0.7 * 0.8)
    G = model.segregated_state(0.2)
    assert G @ S.a == pytest.approx(F @ S.a) and G @ S.b == pytest.approx(F @ S.b)
    tr = integrate(model, 0.2, t_max=100.0)
    assert tr.conservation_error < 1e-12
    runs = simulate(model, N=100, rho=0.2, t_max=5, seed=1)
    assert (runs.n_A, runs.n_B) == (216, 504)
    assert runs.rho_effective == pytest.approx(0.2)
    assert json.loads(runs.data.attrs["rule"]) == rules.threshold(3).describe()
    assert runs.data.attrs["phi"] == 0.3


def test_logit_tends_to_the_threshold_rule_as_the_temperature_goes_to_zero():
    """x_inf at zero temperature is the threshold rule's exactly; at t = 200 (the city near
    its jammed state) the logit x(t) approaches the threshold rule's x(t) as the temperature
    falls (gaps 0.046, 0.018, 0.0017, 1.2e-5, 1.5e-8 at 0.4, 0.2, 0.1, 0.05, 0.03)."""
    rho = 0.05  # jammed under the threshold rule
    jam = integrate(PAPER, rho)
    zero = integrate(WellMixed(9, rule=rules.logit(0.0)), rho)
    assert zero.outcome == "jammed" and zero.x_inf == jam.x_inf
    x_200 = integrate(PAPER, rho, t_max=200.0).x_inf
    gaps = [abs(integrate(WellMixed(9, rule=rules.logit(temp)), rho, t_max=200.0).x_inf - x_200)
            for temp in (0.4, 0.2, 0.1, 0.05, 0.03)]
    assert all(a > 2 * b for a, b in itertools.pairwise(gaps))  # ever closer
    assert gaps[-1] < 1e-7 and gaps[0] > 0.01


def test_push_moves_absorb_a_segregated_city():
    """With push moves a segregated city of content agents is absorbing: segregated, not
    jammed; below rho_c the well-mixed start still jams."""
    model = WellMixed(9, rule=rules.push(rules.threshold(3)))
    seg = integrate(model, 0.15)
    assert seg.outcome == "segregated" and seg.x_inf < 1e-3
    assert seg.W_A[-1] > 0.01  # acceptable vacancies are left: nobody wants them
    jam = integrate(model, 0.05)
    assert jam.outcome == "jammed" and jam.x_inf > 0.4


def test_a_logit_rule_never_jams():
    model = WellMixed(9, rule=rules.logit(0.3))
    assert not model.tables.can_refuse
    tr = integrate(model, 0.02)
    assert tr.outcome in ("mixed", "segregated") and np.isnan(tr.growth_rate)
    jp = jamming_point(model, tol=1e-3)
    assert jp.eigenvalue is None and jp.rule == model.rule.describe()


def test_phase_diagram_with_rule_options_is_stored_apart(tmp_path):
    store = tmp_path / "pd.jsonl"
    plain = phase_diagram(points=[(3, 1)], tol=1e-4, workers=1, store=store)
    pushed = phase_diagram(points=[(3, 1)], tol=1e-4, workers=1, store=store,
                           rule_options={"push": True})
    assert len(store.read_text().splitlines()) == 2
    assert pushed.points[0]["rule_options"] == {"push": True}
    assert "rule_options" not in plain.points[0]
    assert model_at(3, 1, {"push": True}) == WellMixed(3, rule=rules.push(rules.threshold(1)))
    again = phase_diagram(points=[(3, 1)], tol=1e-4, workers=1, store=store,
                          rule_options={"push": True})
    assert again.points == pushed.points and len(store.read_text().splitlines()) == 2
    with pytest.raises(SchellingError, match="rule options"):
        phase_diagram(points=[(3, 1)], rule_options={"share": 0.3})


@pytest.mark.parametrize(("make", "fragment"), [
    (lambda: WellMixed(9), "give T"),
    (lambda: WellMixed(9, 3, rule=rules.threshold(4)), "not both"),
    (lambda: WellMixed(9, rule="threshold"), "move rule"),
    (lambda: WellMixed(9, rule=rules.threshold(10)), "outside 0..K=9"),
    (lambda: WellMixed(9, rule=rules.tabulated([1, 0, 0])), "needs one for each"),
    (lambda: WellMixed(9, 3, phi=0.0), "phi"),
    (lambda: WellMixed(9, 3, phi=1.0), "phi"),
    (lambda: WellMixed(9, 3, phi="half"), "phi"),
    (lambda: simulate(WellMixed(9, 3, phi=0.4), N=3, rho=None, t_max=1.0,
                      initial=np.eye(55, dtype=int)[WellMixed(9, 1).states.of_counts(3, 3)] * 3),
     "fraction phi"),
])
def test_bad_input(make, fragment):
    with pytest.raises(SchellingError, match=fragment):
        make()


def test_cli_rule_options(capsys):
    code = main(["meanfield", "--rho", "0.1", "--T-A", "3", "--T-B", "4", "--t-max", "50",
                 "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    d = json.loads(out)
    assert d["rule"] == rules.threshold(3, 4).describe() and d["T"] is None
    direct = integrate(WellMixed(9, rule=rules.threshold(3, 4)), 0.1, t_max=50.0)
    assert d["x_inf"] == direct.x_inf
    code = main(["simulate", "wellmixed", "--N", "50", "--rho", "0.2", "--t-max", "5",
                 "--phi", "0.4", "--push", "--seed", "1", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    d = json.loads(out)
    assert (d["n_A"], d["n_B"]) == (144, 216) and d["rule"]["rule"] == "push"


@pytest.mark.parametrize("argv", [
    ["meanfield", "--rho", "0.1", "--T", "3", "--T-A", "2"],
    ["meanfield", "--rho", "0.1", "--share", "0.3", "--temperature", "0.1"],
    ["meanfield", "--rho", "0.1", "--temperature", "-0.1"],
    ["meanfield", "--rho", "0.1", "--phi", "1.5"],
    ["meanfield", "--rho", "0.1", "--share", "1.5"],
    ["jamming", "--T-A", "10"],
    ["simulate", "wellmixed", "--rho", "0.1", "--t-max", "1", "--compare", "origin"],
    ["phase-diagram", "--K-max", "4", "--share", "0.3"],
])
def test_cli_bad_rule_options_one_line_exit_2(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
