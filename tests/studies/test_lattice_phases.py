"""The lattice phase diagram (schelling.studies.lattice_phases): the regime classifier on hand-made
time series, the diagram and its transition lines on hand-made tables of runs, determinism,
and bad input."""

import itertools
import json
import math
from fractions import Fraction

import numpy as np
import pytest

from schelling.cli import main
from schelling.errors import SchellingError
from schelling.lattice import Lattice
from schelling.studies import lattice_phases as P

# ---- tolerances ------------------------------------------------------------------------------


def test_distinct_tolerances_are_the_fractions_k_over_n():
    values = P.distinct_tolerances(8)
    assert len(values) == 23 and values[0] == 0 and values[-1] == 1
    assert Fraction(3, 7) in values and Fraction(5, 7) in values and Fraction(2, 4) in values
    assert all(v.denominator <= 8 for v in values)


def test_a_tolerance_between_two_distinct_ones_acts_like_the_lower():
    # the rule only sees unlike/occupied = k/n with n <= 8: scanning the k/n loses nothing
    values = [float(v) for v in P.distinct_tolerances(8)]
    like, unlike = np.indices((9, 9))
    valid = like + unlike <= 8  # the table's other entries are never looked at

    def table(T):
        return Lattice(10, T=T, rule="gauvin").happy_table[valid]

    for lo, hi in itertools.pairwise(values):
        mid = (lo + hi) / 2
        assert np.array_equal(table(mid), table(lo))
        assert not np.array_equal(table(mid), table(hi))


# ---- the classifier on hand-made series -----------------------------------------------------

T = np.arange(0, 101, 10.0)


def test_a_frozen_run_is_frozen_whatever_its_series():
    x = np.full(T.size, 0.05)
    assert P.classify(T, np.full(T.size, 0.9), x, frozen=True).regime == P.FROZEN


def test_segregated_and_mixed_are_decided_by_the_late_unlike_fraction():
    s = np.linspace(0.02, 0.8, T.size)
    down = np.linspace(0.5, 0.02, T.size)  # late mean (last quarter: t >= 75) ~0.07
    assert P.classify(T, s, down, frozen=False).regime == P.SEGREGATED
    flat = np.full(T.size, 0.4)
    assert P.classify(T, s, flat, frozen=False).regime == P.MIXED
    # exactly at the threshold: not below it, so mixed (the criterion is strict)
    assert P.classify(T, s, np.full(T.size, 0.25), frozen=False).regime == P.MIXED


def test_only_the_late_window_counts():
    # mixed for most of the run, segregated at the end: the whole-run mean (a plausible
    # mistake) would say mixed; the late window says segregated
    x = np.where(T < 80, 0.48, 0.1)
    s = np.where(T < 80, 0.03, 0.7)
    reg = P.classify(T, s, x, frozen=False)
    assert float(np.mean(x)) >= P.X_SEGREGATED  # what the mistake would see
    assert reg.regime == P.SEGREGATED
    assert reg.x_late == pytest.approx(np.mean(x[T >= 75]))
    assert reg.s_late == pytest.approx(np.mean(s[T >= 75]))
    assert reg.s_var == pytest.approx(np.var(s[T >= 75]))
    # a longer window takes in the mixed past
    assert P.classify(T, s, x, frozen=False, window=1.0).regime == P.MIXED


def test_records_without_s_are_left_out():
    s = np.linspace(0.1, 0.9, T.size)
    gappy = s.copy()
    gappy[-2] = np.nan  # a record at which s was not computed
    reg = P.classify(T, gappy, np.full(T.size, 0.1), frozen=False)
    assert reg.s_late == pytest.approx(np.mean(s[[8, 10]]))


@pytest.mark.parametrize("bad", [dict(window=0.0), dict(window=1.5), dict(x_segregated=1.0)])
def test_classifier_refuses_bad_settings(bad):
    with pytest.raises(SchellingError):
        P.classify(T, T, T, frozen=False, **bad)


def test_classifier_refuses_bad_series():
    with pytest.raises(SchellingError, match="same length"):
        P.classify(T, T[:-1], T, frozen=False)
    with pytest.raises(SchellingError, match="increasing"):
        P.classify(T[::-1], T, T, frozen=False)


def test_unlike_pair_density_on_stripes():
    # L = 6 free, vertical stripes of width 2 (A, B, A), no vacancies: each of the 2 borders
    # between stripes has 6 horizontal and 2 * 5 diagonal unlike pairs
    x = np.indices((6, 6))[1]
    grid = np.where((x // 2) % 2 == 0, 1, 2)
    lat = Lattice(6, rule="gauvin", boundary="free")
    assert P.unlike_pair_density(lat, grid) == pytest.approx(2 * (6 + 10) / 36)
    # periodic: columns 5 and 0 are both A (no new pair), but the diagonals now also join
    # rows 5 and 0 across the wrap: 2 more a border
    assert P.unlike_pair_density(Lattice(6, rule="gauvin"), grid) == pytest.approx(
        2 * (6 + 12) / 36)


# ---- a diagram from hand-made runs ---------------------------------------------------------


def _rows(rho, T, regimes, s=0.5, n_agents=100):
    """Runs with the given regimes; ``s`` one late s for all, or one per regime (a dict)."""
    return [{"rho": rho, "T": T, "regime": r, "s_late": s[r] if isinstance(s, dict) else s,
             "s_var": 0.0,
             "x_late": 0.1 if r == P.SEGREGATED else 0.45, "unlike_pairs": 1.0,
             "s_initial": 0.02, "moves_late": 0.1, "n_agents": n_agents} for r in regimes]


SETTINGS = P.PhaseSettings(L=10, rhos=(0.1, 0.2),
                           tolerances=("1/4", "1/3", "3/8", "2/3", "5/7", "3/4", "1"))
FR, SG, MX = P.FROZEN, P.SEGREGATED, P.MIXED


def hand_made():
    rows = []
    # rho = 0.1: frozen up to 1/3; 3/8 has one frozen run in 20 (5%: still >= 95% moving);
    # segregated to 5/7, mixed from 3/4: abrupt jumps in s; frozen and segregated runs
    # coexist at 1/3 (s 0.02 and 0.8: two populations)
    by = {FR: 0.02, SG: 0.8, MX: 0.05}
    plan = {0.25: ([FR] * 20, by), 1 / 3: ([FR] * 16 + [SG] * 4, by),
            3 / 8: ([FR] + [SG] * 19, by), 2 / 3: ([SG] * 20, by),
            5 / 7: ([SG] * 20, by), 0.75: ([MX] * 20, by), 1.0: ([MX] * 20, 0.02)}
    for T_, (regimes, s) in plan.items():
        rows += _rows(0.1, T_, regimes, s)
    # rho = 0.2: nothing freezes; s falls gradually from 2/3 on (one s for all the runs of a
    # point: no two populations); mixed from 5/7
    plan = {0.25: ([SG] * 20, 0.8), 1 / 3: ([SG] * 20, 0.8), 3 / 8: ([SG] * 20, 0.8),
            2 / 3: ([SG] * 14 + [MX] * 6, 0.6), 5 / 7: ([SG] * 6 + [MX] * 14, 0.4),
            0.75: ([MX] * 20, 0.2), 1.0: ([MX] * 20, 0.02)}
    for T_, (regimes, s) in plan.items():
        rows += _rows(0.2, T_, regimes, s)
    return rows


def test_diagram_counts_and_fractions():
    rows = hand_made()
    ds = P.diagram(rows, SETTINGS)
    assert ds["n_runs"].values.tolist() == [[20] * 7, [20] * 7]
    i, j = 0, 2  # rho = 0.1, T = 3/8
    assert ds["n_frozen"].values[i, j] == 1 and ds["f_frozen"].values[i, j] == 0.05
    assert ds["f_frozen_low"].values[i, j] < 0.05 < ds["f_frozen_high"].values[i, j]
    assert ds["regime"].values[0].tolist() == [0, 0, 1, 1, 1, 2, 2]
    assert list(ds["T_label"].values) == ["1/4", "1/3", "3/8", "2/3", "5/7", "3/4", "1"]
    # chi_s = N (s_var + spread of s_late), no time variance here: at (0.1, 1/3) 4 of 20 runs
    # have s = 0.8 and 16 have 0.02; at rho = 0.2 all the runs of a point share one s
    assert ds["chi_s"].values[0, 1] == pytest.approx(100 * 0.2 * 0.8 * 0.78**2)
    assert np.allclose(ds["chi_s"].values[1], 0.0)


def test_transitions_on_hand_made_runs():
    rows = hand_made()
    ds = P.diagram(rows, SETTINGS)
    lines = {(t.kind, t.rho): t for t in P.transitions(ds, rows)}
    tf = lines[("T_f", 0.1)]
    assert (tf.T_before, tf.T_step) == (pytest.approx(1 / 3), 3 / 8)  # 1 of 20: 95% move
    assert tf.nature == "abrupt" and tf.coexistence
    ts = lines[("T_s", 0.1)]
    assert (ts.T_before, ts.T_step) == (pytest.approx(5 / 7), 0.75)
    assert ts.nature == "abrupt" and not ts.coexistence
    assert lines[("T_f", 0.2)].nature == "none"
    ts2 = lines[("T_s", 0.2)]
    assert (ts2.T_before, ts2.T_step) == (pytest.approx(2 / 3), pytest.approx(5 / 7))
    assert ts2.nature == "continuous" and not ts2.coexistence
    assert ts2.jump == pytest.approx(0.2 / 0.78)


def test_two_populations_needs_a_wide_gap_and_both_sides_populated():
    rng = np.random.default_rng(0)
    bimodal = np.concatenate([rng.normal(0.02, 0.01, 12), rng.normal(0.8, 0.05, 8)])
    spread = np.linspace(0.02, 0.8, 20)  # the same range, no gap
    assert P.two_populations(bimodal, scale=0.8)
    assert not P.two_populations(spread, scale=0.8)
    assert not P.two_populations(np.r_[np.full(19, 0.02), 0.8], scale=0.8)  # 1 run: an outlier
    assert P.two_populations(np.r_[np.full(18, 0.02), 0.8, 0.8], scale=0.8)


def test_two_frozen_runs_in_twenty_move_the_frozen_line():
    rows = [r for r in hand_made() if not (r["rho"] == 0.1 and r["T"] == 3 / 8)]
    rows += _rows(0.1, 3 / 8, [FR] * 2 + [SG] * 18, 0.8)  # 90% moving: below the 95% bar
    ds = P.diagram(rows, SETTINGS)
    tf = next(t for t in P.transitions(ds, rows) if t.kind == "T_f" and t.rho == 0.1)
    assert tf.T_step == pytest.approx(2 / 3)


def test_density_crossings_interpolate_between_densities():
    rows = hand_made()
    ds = P.diagram(rows, SETTINGS)
    cross = P.density_crossings(ds, rows, n_boot=50)
    # T = 1/4: frozen 1 at rho 0.1 and 0 at 0.2 -> 0.15; a clean step: all the grid says is
    # that it lies in the gap (the bootstrap would give 0)
    assert cross["rho_f"].values[0] == pytest.approx(0.15)
    assert cross["rho_f_err"].values[0] == pytest.approx(0.1 / math.sqrt(12))
    # T = 2/3: mixed 0 at rho 0.1 and 6/20 at 0.2: no crossing on the grid
    assert math.isnan(cross["rho_s"].values[3])
    # T = 5/7: mixed 0 -> 0.7: crossing at 0.1 + 0.1 * 0.5 / 0.7, with a bootstrap error
    assert cross["rho_s"].values[4] == pytest.approx(0.1 + 0.1 * 0.5 / 0.7)
    assert 0 < cross["rho_s_err"].values[4] < 0.05


def test_comparison_with_gauvin_judges_by_our_intervals():
    settings = SETTINGS.with_(rhos=(0.1, 0.12))
    rows = [dict(r) for r in hand_made() if r["rho"] == 0.1]
    rows += [dict(r, rho=0.12) for r in rows]
    # at rho = 0.12, make 3/8 freeze in 5 of 20 runs: theirs (3/8) is then refuted
    rows = [r for r in rows if not (r["rho"] == 0.12 and r["T"] == 3 / 8)]
    rows += _rows(0.12, 3 / 8, [FR] * 5 + [SG] * 15, 0.8)
    ds = P.with_transitions(P.diagram(rows, settings), P.transitions(P.diagram(rows, settings),
                                                                     rows))
    table = {(r["line"], r["rho"]): r for r in json.loads(ds.attrs["comparison"])}
    assert table[("T_f", 0.1)]["agree"] and table[("T_f", 0.1)]["ours"] == "3/8"
    assert not table[("T_f", 0.12)]["agree"] and table[("T_f", 0.12)]["ours"] == "2/3"
    assert table[("T_f", 0.12)]["moving_at_theirs"][0] == pytest.approx(0.75)


# ---- runs, determinism, the sweep -------------------------------------------------------------

TINY = P.PhaseSettings(L=10, rhos=(0.1, 0.3), tolerances=("1/4", "1/2", "4/5"), replicates=2,
                       t_max=100.0, record_every=5.0, check_replicates=0)


def test_run_regime_reads_the_simulation():
    lat = Lattice(12, T=0.5, rule="gauvin", boundary="free")
    row = P.run_regime(lat, 0.2, 60.0, seed=3, record_every=3.0)
    ens = lat.simulate(0.2, 60.0, seed=3, record_every=3.0).to_xarray()
    assert row["frozen"] == int(ens["frozen"].values[0])
    assert row["s_final"] == ens["s"].values[0][-1] and row["s_initial"] == ens["s"].values[0][0]
    assert row["unlike_pairs"] == P.unlike_pair_density(lat, ens["final"].values[0])
    assert row["regime"] in P.REGIMES and row["n_agents"] == 2 * round(0.4 * 144)


def test_same_seed_same_diagram_with_any_number_of_workers(tmp_path):
    one = P.phase_diagram(TINY, seed=5, out=tmp_path / "a", workers=1, progress=False)
    two = P.phase_diagram(TINY, seed=5, out=tmp_path / "b", workers=2, progress=False)
    for name in ("n_frozen", "n_segregated", "n_mixed", "s_mean", "chi_s", "x_mean"):
        assert np.array_equal(one[name].values, two[name].values, equal_nan=True)
    assert one.attrs["comparison"] == two.attrs["comparison"]
    # resuming a finished folder reruns nothing and gives the same diagram
    again = P.phase_diagram(TINY, seed=5, out=tmp_path / "a", workers=1, progress=False)
    assert np.array_equal(again["s_mean"].values, one["s_mean"].values)
    other = P.phase_diagram(TINY, seed=6, workers=1, progress=False)
    assert not np.array_equal(other["s_mean"].values, one["s_mean"].values)


def test_threshold_check_reruns_where_we_differ(tmp_path):
    ds = P.phase_diagram(TINY.with_(rhos=(0.1,)), seed=5, workers=1, progress=False)
    ds.attrs["comparison"] = json.dumps([{"line": "T_f", "rho": 0.1, "theirs": "1/2",
                                          "ours": "1/4"}])
    ds["T_f_step"].values[0] = 0.25
    check = P.check_thresholds(ds, TINY.with_(rhos=(0.1,), check_replicates=4), seed=5,
                               out=tmp_path, workers=1, progress=False)
    assert [p["T"] for p in check[0]["points"]] == ["1/4", "1/2"]
    assert all(p["runs"] == 4 for p in check[0]["points"])
    assert check[0]["ours_checked"] in ("1/4", "1/2", "4/5", "-")


@pytest.mark.parametrize("change,match", [
    (dict(tolerances=("1/2", "3/2")), "between 0 and 1"),
    (dict(tolerances=("-1/8",)), "between 0 and 1"),
    (dict(tolerances=("half",)), "fraction"),
    (dict(L=2), "at least 3"),
    (dict(L=3, rhos=(0.95,)), r"leaves no (A |B )?agent"),
    (dict(rhos=(0.1, 1.0)), "strictly between 0 and 1"),
    (dict(replicates=0), "replicates"),
    (dict(record_every=60.0), "record_every"),
])
def test_bad_settings_get_a_clear_error(change, match):
    with pytest.raises(SchellingError, match=match):
        TINY.with_(**change).validate()


def test_bad_tolerance_for_a_run():
    with pytest.raises(SchellingError, match="between 0 and 1"):
        P.check_tolerance(1.2)


def test_cli_refuses_bad_input_in_one_line(capsys):
    assert main(["lattice-phases", "--rule", "gauvin", "--L", "2", "--quick"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "L must be at least 3" in err
    assert main(["lattice-phases", "--rule", "nonsense"]) == 2


def test_cli_quick_diagram_json(capsys, tmp_path, monkeypatch):
    import schelling.studies.lattice_phases as phases

    monkeypatch.setattr(phases, "GAUVIN_QUICK", TINY)
    code = main(["lattice-phases", "--rule", "gauvin", "--quick", "--out",
                 str(tmp_path / "q"), "--workers", "1", "--json"])
    out = capsys.readouterr().out
    assert code == 0
    payload = json.loads(out)
    assert payload["settings"]["L"] == 10 and len(payload["transitions"]) == 2
    assert (tmp_path / "q" / "results" / "lattice-phases-gauvin.nc").exists()


def test_the_figure_draws_the_majority_regime_of_each_cell():
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.collections import QuadMesh

    from schelling.figures import lattice_phases

    rows = hand_made()
    ds = P.with_transitions(P.diagram(rows, SETTINGS), P.transitions(P.diagram(rows, SETTINGS),
                                                                     rows))
    ax = lattice_phases.draw(ds)
    mesh = next(c for c in ax.collections if isinstance(c, QuadMesh))
    assert np.array_equal(np.asarray(mesh.get_array()).reshape(2, 7), ds["regime"].values)
    for draw in (lattice_phases.draw_s, lattice_phases.draw_fluctuations):
        assert draw(ds).get_xlabel().startswith("tolerance")
