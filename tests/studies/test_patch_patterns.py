"""The pattern analysis of the patch-patterns study on fields whose answer is known, and the
page's generated tables against the shipped data."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from schelling.errors import SchellingError
from schelling.studies import patch_patterns as pp

ROOT = Path(__file__).resolve().parents[2]
N, M = 8, 12


def _xy(N: int = N, M: int = M) -> tuple[np.ndarray, np.ndarray]:
    x, y = np.meshgrid(np.arange(N), np.arange(M), indexing="ij")
    return x.ravel(), y.ravel()  # patch (x, y) is number x*M + y, as on the tori


def checkerboard(amplitude: float = 0.8) -> np.ndarray:
    x, y = _xy()
    return amplitude * np.where((x + y) % 2 == 0, 1.0, -1.0)


def stripes() -> np.ndarray:
    x, _ = _xy()
    return 0.8 * np.where(x % 2 == 0, 1.0, -1.0)  # alternating along x: k = (pi, 0)


def unsigned_order(zeta: np.ndarray, N: int, M: int) -> float:
    """A wrong variant: the order parameter without the staggering sign (-1)^(x+y)."""
    z = np.asarray(zeta, float)
    return float(abs(z.mean()) / np.abs(z).mean())


def test_a_perfect_checkerboard_is_fully_staggered_and_peaks_at_pi_pi():
    z = checkerboard()
    assert pp.staggered_order(z, N, M) == pytest.approx(1.0, abs=1e-12)
    assert pp.staggered_order(-z, N, M) == pytest.approx(1.0, abs=1e-12)
    sf = pp.structure_factor(z, N, M)
    assert (sf["kx"], sf["ky"]) == (pytest.approx(math.pi), pytest.approx(math.pi))
    assert sf["peak_share"] == pytest.approx(1.0)
    assert pp.domain_size(z, N, M) == math.inf  # one domain, no wall
    # the wrong variant sees no order at all in the checkerboard
    assert unsigned_order(z, N, M) == pytest.approx(0.0, abs=1e-12)


def test_stripes_peak_at_pi_zero_and_are_not_staggered():
    z = stripes()
    sf = pp.structure_factor(z, N, M)
    assert (sf["kx"], sf["ky"]) == (pytest.approx(math.pi), pytest.approx(0.0))
    assert pp.staggered_order(z, N, M) == pytest.approx(0.0, abs=1e-12)
    # the staggered field of stripes flips across every bond along y, none along x
    assert pp.domain_size(z, N, M) == pytest.approx(2.0)


def test_random_fields_are_not_staggered():
    rng = np.random.default_rng(3)
    N2 = M2 = 32
    ms = [pp.staggered_order(rng.choice([-0.8, 0.8], N2 * M2), N2, M2) for _ in range(200)]
    # |mean of n independent +-1| has mean sqrt(2/(pi n)) = 0.0249 for n = 1024
    expected = math.sqrt(2 / (math.pi * N2 * M2))
    assert np.mean(ms) == pytest.approx(expected, rel=0.15)
    assert max(ms) < 0.15
    # random signs: half the bonds are walls, so the domain size is about 2
    z = rng.choice([-1.0, 1.0], N2 * M2)
    assert pp.domain_size(z, N2, M2) == pytest.approx(2.0, rel=0.1)


def test_the_wrong_variant_fails_where_the_staggered_order_passes():
    z = checkerboard()
    with pytest.raises(AssertionError):
        assert unsigned_order(z, N, M) == pytest.approx(1.0, abs=0.05)
    # and a uniform field (no pattern) fools the wrong variant into m = 1
    assert unsigned_order(np.full(N * M, 0.5), N, M) == pytest.approx(1.0)
    assert pp.staggered_order(np.full(N * M, 0.5), N, M) == pytest.approx(0.0, abs=1e-12)


def test_two_checkerboard_domains_have_their_size_from_the_walls():
    x, _ = _xy()
    z = checkerboard() * np.where(x < N // 2, 1.0, -1.0)  # two domains, two walls along y
    # walls: 2 lines of M bonds out of 2 N M bonds -> w = 1/N, size N
    assert pp.domain_size(z, N, M) == pytest.approx(N)
    assert pp.staggered_order(z, N, M) == pytest.approx(0.0, abs=1e-12)  # equal domains


def test_the_coarsening_exponent_of_a_power_law_and_its_error():
    t = np.linspace(5, 60, 30)
    assert pp.coarsening_exponent(t, 2 * t ** 0.5)["z"] == pytest.approx(0.5, abs=1e-12)
    rng = np.random.default_rng(1)
    fits = [pp.coarsening_exponent(t, 2 * t ** 0.5 * np.exp(0.05 * rng.normal(size=t.size)))
            for _ in range(200)]
    z = np.array([f["z"] for f in fits])
    se = np.array([f["z_se"] for f in fits])
    # the reported error is the scatter of the fitted exponent over noisy draws
    assert z.std() == pytest.approx(se.mean(), rel=0.2)
    assert math.isnan(pp.coarsening_exponent(t[:2], t[:2])["z"])


def test_a_field_of_the_wrong_size_is_refused():
    with pytest.raises(SchellingError, match="needs 96 values"):
        pp.staggered_order(np.zeros(95), N, M)


def _generated():
    spec = importlib.util.spec_from_file_location("generated", ROOT / "docs/_ext/generated.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_page_shows_the_tables_of_the_shipped_data():
    gen = _generated()
    page = (ROOT / "docs" / "patch-patterns.md").read_text(encoding="utf-8")
    regions = dict(gen.regions(page))
    made = pp.page_tables(ROOT)
    for part in ("rates", "order", "chicago"):
        assert regions[f"patch-patterns.{part}"] == made[part]
    summary = pp.load_summary(ROOT / pp.DATA)
    assert summary["seed"] == pp.SEED and summary["engine"] and summary["schelling_version"]
    assert not summary["quick"]
    # the table's first rate is the shipped number, to the digits printed
    r = summary["rates"][0]
    assert f"{r['growth_rate']:.3f} ± {r['growth_rate_sem']:.3f}" in made["rates"]


@pytest.mark.integration
def test_the_quick_study_through_the_command_writes_its_summary(tmp_path):
    """``schelling study patch-patterns --quick --out DIR --json``: one JSON object, the summary
    written (with seed, engine and version) and its rates measured on every torus."""
    import json
    import subprocess
    import sys

    out = tmp_path / "pp"
    proc = subprocess.run([sys.executable, "-m", "schelling.cli", "study", "patch-patterns",
                           "--quick", "--out", str(out), "--workers", "1", "--json"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=280)
    assert proc.returncode == 0, proc.stderr
    payload = json.loads(proc.stdout)
    assert payload["data"] == [str(out / "patch-patterns.json")]
    summary = json.loads((out / "patch-patterns.json").read_text())
    assert summary["quick"] and summary["seed"] == pp.SEED and summary["engine"]
    assert summary["kind"] == "patches.simulate" and summary["schelling_version"]
    rates = payload["tables"]["rates"]
    assert {r["graph"] for r in rates} == set(pp.QUICK["rate_graphs"])
    for r in rates:
        assert r["fitted"] == r["replicates"] == pp.QUICK["rate_replicates"]
        assert 0 < r["growth_rate"] < 1.2 * r["fastest_rate"]
    assert len(payload["tables"]["order"]) == len(pp.FRACTIONS)
    assert all(0 <= r["m_s"] <= 1 for r in payload["tables"]["order"])
    assert (out / "tables" / "rates.md").exists()


@pytest.mark.statistical
def test_exact_runs_grow_like_the_mean_field_from_their_own_start():
    """Six exact runs on the 4x4 square torus from the base state (K = 1e5, fixed seeds): the
    fitted rate agrees with the mean field's from each run's start within 3 paired standard
    errors; the wrong variants, the linear theory from the same start and the fastest rate, are
    far outside."""
    params = {"graph": "square:4x4", "K": 10**5, "rho": pp.RHO, "tau": pp.TAU,
              "kappa": pp.KAPPA, "t_max": 10.0, "dt": 10.0 / 160}
    runs = [pp.run_one(params, seed)["scalars"] for seed in range(101, 107)]
    sim = np.array([r["growth_rate"] for r in runs])
    d = sim - np.array([r["meanfield_fit"] for r in runs])
    se = d.std(ddof=1) / math.sqrt(d.size)
    assert abs(d.mean()) < 3 * se + 1e-3
    # over this window (to 10% of saturation) the linear theory from the same start is not it:
    # the runs are slower by many paired errors (the nonlinearity the mean field keeps)
    lin = sim - np.array([r["linear_fit"] for r in runs])
    assert lin.mean() < -3 * lin.std(ddof=1) / math.sqrt(lin.size)
    fastest = runs[0]["fastest_rate"]
    assert fastest == pytest.approx(0.8)
    assert abs(sim.mean() - fastest) > 3 * sim.std(ddof=1) / math.sqrt(sim.size)
    # the pattern columns exist on a square torus and m_s lies in [0, 1]
    assert all(0 <= r["m_s_q100"] <= 1 for r in runs)


def test_the_numbers_quoted_in_the_pages_prose_are_the_shipped_ones():
    page = (ROOT / "docs" / "patch-patterns.md").read_text(encoding="utf-8")
    prose = page.split("## 1.")[0]
    s = pp.load_summary(ROOT / pp.DATA)
    z = s["order"]["exponent"]
    assert f"z is {z['z']:.2f} ± {z['z_sem']:.2f}" in prose
    last = s["order"]["series"][-1]
    assert f"|k| = ({last['peak_k'] / math.pi:.2f} ± {last['peak_k_sem'] / math.pi:.2f}) π" \
        in prose
    assert f"stays near {last['m_s']:.2f}" in prose
    assert f"about {round(100 * last['peak_share'])}% of Σ S" in prose
    assert f"about {round(last['domain_size'])} patches" in prose
    c = s["chicago"]
    assert f"rate {c['fastest_rate']:.3f}" in prose and f"{c['second_rate']:.3f}" in prose
    assert f"at {c['corr_u_degree']:+.2f}" in prose
    assert f"participation ratio of {c['participation_ratio']:.2f}" in prose
    gaps = [-r["paired_difference"] for r in s["rates"]]
    assert f"{min(gaps):.3f}–{max(gaps):.3f}" in prose
    mf = [r["minus_meanfield"] for r in s["rates"]]
    assert all(abs(m) < 0.02 for m in mf)  # "a gap larger than about 0.02" is ruled out
