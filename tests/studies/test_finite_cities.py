"""The finite-cities study: the collapse residual on synthetic data with a known answer, and
the study's Dataset computed through resumable sweeps (schelling.studies.finite_cities),
drawn by schelling.figures.finite_cities."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import stats

from schelling import SchellingError
from schelling.figures import finite_cities as fc_figure
from schelling.studies import finite_cities as fc

SIZES = np.array([100, 1000, 10000])


def _synthetic(exponent: float, seed: int = 1, n: int = 300):
    """P_unjam = Phi(u / 0.15) with u = delta N^exponent, k ~ Binomial(n, P)."""
    rng = np.random.default_rng(seed)
    u = np.linspace(-0.4, 0.4, 11)
    N = np.repeat(SIZES, u.size).astype(float)
    delta = np.tile(u, SIZES.size) / N ** exponent
    p = stats.norm.cdf(np.tile(u, SIZES.size) / 0.15)
    k = rng.binomial(n, p).astype(float)
    return N, delta, k, np.full(N.size, float(n))


def test_collapse_quality_is_about_one_for_the_true_exponent_and_large_for_the_other():
    N, delta, k, n = _synthetic(0.5)
    good, terms = fc._p_collapse(N, delta, k, n, 0.5)
    bad, _ = fc._p_collapse(N, delta, k, n, 2 / 3)
    assert terms > 30
    assert 0.4 < good < 2.0  # a mean of ~chi2(1) terms
    assert bad > 5 * good
    # and the other way round when the data collapse with 2/3
    N, delta, k, n = _synthetic(2 / 3, seed=2)
    assert fc._p_collapse(N, delta, k, n, 2 / 3)[0] < fc._p_collapse(N, delta, k, n, 0.5)[0] / 5


def test_exponent_scan_finds_the_exponent_within_its_interval():
    N, delta, k, n = _synthetic(0.5, seed=3)
    scan = fc.exponent_scan(N, delta, k, n, np.linspace(0.3, 0.9, 61), bootstrap=40)
    lo, hi = scan["best_ci"]
    assert abs(scan["best"] - 0.5) < 0.05 and lo <= 0.5 <= hi and hi - lo < 0.2


def test_collapse_quality_compares_at_equal_u_not_equal_index():
    # two identical curves sampled on shifted grids collapse exactly (up to interpolation)
    u1 = np.linspace(-1, 1, 21)
    u2 = u1 + 0.05
    y = lambda u: 0.5 + 0.4 * np.tanh(3 * u)  # noqa: E731
    q, terms = fc.collapse_quality(np.r_[np.zeros(21), np.ones(21)], np.r_[u1, u2],
                                   np.r_[y(u1), y(u2)], np.full(42, 0.02))
    assert terms == 40 and q < 0.1
    # a plausible mistake, comparing point i with point i of the other curve, sees a misfit
    naive = np.mean((y(u1) - y(u2)) ** 2 / (2 * 0.02 ** 2))
    assert naive > 10 * q


TINY = fc.Settings(N=(100, 300), u=(-0.2, 0.3), delta=(-3e-3,), replicates=4, t_max=1000.0,
                   bootstrap=10)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("cities")
    return out, fc.compute(settings=TINY, seed=3, out=out, workers=1, progress=False)


def test_the_study_dataset_holds_every_city_once(study):
    _, ds = study
    assert int(ds["n"].sum()) == ds.sizes["run"] == 2 * 3 * 4
    np.testing.assert_allclose(ds["p_unjam"], ds["unjammed"] / ds["n"])
    assert np.all(ds["p_unjam_lo"] <= ds["p_unjam"]) and np.all(ds["p_unjam"] <= ds["p_unjam_hi"])
    # rho_eff is realised, not nominal: at N = 100 it moves in steps of 2/(N K)
    nA = (1 - ds["rho_effective"].values) * ds["N"].values * 9 / 2
    np.testing.assert_allclose(nA, np.round(nA), atol=1e-6)
    np.testing.assert_allclose(ds["S"].isel(t=-1), 1 - ds["p_unjam"])
    assert np.all(ds["unjammed"] + ds["absorbed"] + ds["undecided"] == ds["n"])
    analysis = json.loads(ds.attrs["analysis"])
    assert set(analysis["collapse"]) == {"1/2", "2/3"}
    assert set(analysis["agreement"]) == {"100", "300"}


def test_a_rerun_resumes_from_the_stored_cities(study):
    out, ds = study
    files = sorted(p.stat().st_mtime_ns for p in out.rglob("tasks/*/*"))
    again = fc.compute(settings=TINY, seed=3, out=out, workers=1, progress=False)
    assert sorted(p.stat().st_mtime_ns for p in out.rglob("tasks/*/*")) == files
    for name in ("p_unjam", "median_unjammed", "S", "run_unjamming_time"):
        np.testing.assert_array_equal(again[name].values, ds[name].values)


def test_every_panel_draws_the_data(study, tmp_path):
    _, ds = study
    ax = fc_figure.draw(ds, panel="collapse-1/2")
    assert len(ax.containers) == 2  # one error-bar curve per N
    x = ax.containers[0].lines[0].get_xdata()
    sel = ds["N"].values == 100
    np.testing.assert_allclose(np.sort(x), np.sort(ds["delta"].values[sel] * 10.0))
    for panel in fc.PANELS:
        assert fc_figure.draw(ds, panel=panel).has_data()
    paths = fc_figure.save_images(ds, tmp_path, panels=("collapse-1/2", "survival"))
    assert [p.name for p in paths] == ["finite-cities-collapse-1-2.png",
                                      "finite-cities-survival.png"]
    assert all(p.stat().st_size > 1000 for p in paths)
    with pytest.raises(SchellingError, match="no panel"):
        fc_figure.draw(ds, panel="nope")


def test_settings_are_checked():
    with pytest.raises(SchellingError, match="N must be"):
        fc.compute(settings=TINY, N=(1,), workers=1)
    with pytest.raises(SchellingError, match="outside"):
        fc.compute(settings=TINY, u=(-20.0,), workers=1)
    assert math.isclose(fc.RHO_C_K9_T3, 0.0796144847, abs_tol=1e-9)


def test_a_pinned_engine_keeps_every_citys_seed(study, tmp_path):
    """Pinning the engine follows the sweep's own cities (its task seeds): with the engine the
    sweep uses, the two computations agree city by city; another engine draws other cities."""
    _, ds = study
    same = fc.compute(settings=TINY, seed=3, out=tmp_path, workers=1, progress=False,
                      engine="auto")
    for name in ("run_unjamming_time", "run_x_end", "run_moves", "p_unjam", "S"):
        np.testing.assert_array_equal(same[name].values, ds[name].values)
    assert len(list((tmp_path / "engine-auto").glob("*.json"))) == 2 * 3  # one file a point
    other = fc.compute(settings=TINY, seed=3, workers=1, progress=False,
                       engine="rejection-free")
    assert "rejection-free" in other.attrs["engine"]
    assert not np.array_equal(other["run_moves"].values, ds["run_moves"].values)
    with pytest.raises(SchellingError, match="engine"):
        fc.compute(settings=TINY, seed=3, workers=1, engine="warp")
