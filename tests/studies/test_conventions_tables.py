"""The conventions page's computed tables (schelling.studies.conventions_tables) are made from
the shipped data, and the data's maker finds what it says it finds."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from schelling.ring import Ring, stability_boundary
from schelling.studies import conventions_tables as tables

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def edited(tmp_path):
    def edit(change):
        data = tables.load(ROOT)
        change(data)
        (tmp_path / tables.DATA).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / tables.DATA).write_text(json.dumps(data), encoding="utf-8")
        return tmp_path

    return edit


def test_the_shipped_strict_rho_c_is_the_reports():
    report = json.loads((ROOT / "docs/data/report.json").read_text(encoding="utf-8"))
    row = next(r for r in report["rows"] if r["key"] == "rho_c")
    strict = tables.load(ROOT)["strictness"][0]
    assert abs(strict["rho_c"] - row["ours_value"]) <= 1e-9
    assert "| b′ < 3 (strict) | `WellMixed(9, 3).jamming_point()` | 0.0796144845 |" in \
        tables.strictness_region(ROOT)


def test_a_changed_number_changes_each_table(edited):
    def change(data):
        data["strictness"][1]["rho_c"] = 0.0118411999
        data["interface"][0]["x_pairs"] = 0.4
        data["stability"]["jammed"][0]["rate"] = -0.05
        data["ring"]["boundary"][0]["rho_star"] = 0.25
        data["ring"]["rates"][0]["at"] = 0.2

    root = edited(change)
    assert "| 0.0118411999 |" in tables.strictness_region(root)
    assert "| 0.02 | jammed | 0.4967 | 0.4000 |" in tables.interface_region(root)
    rho_c = tables.load(ROOT)["strictness"][0]["rho_c"]
    assert f"| 0.02 | −0.0500 | {0.05 ** 2 / (rho_c - 0.02):.4f} |" in \
        tables.stability_region(root)
    assert "| 0.1 | 0.25000 | 1.50 | 1.50 |" in tables.boundary_region(root)
    assert "0.87 at ρ = 0.200" in tables.rates_region(root)


def test_the_saddle_node_sentence_extrapolates_the_two_nearest_points():
    text = tables.stability_region(ROOT)
    assert "falls to 0.01026 at ρ_c − ρ = 3 × 10⁻⁶" in text and "to 0.0102 at ρ_c" in text


def test_the_fastest_rate_is_a_maximum_and_the_band_its_half():
    out = tables._fastest(0.1, 0.01)
    ring = Ring(N=10, tau=0.45, kappa=0.1)
    top = out["fastest"]
    assert ring.growth_rates(out["at"]).max_rate == pytest.approx(top, rel=1e-12)
    for d in (-1e-3, 1e-3):
        assert ring.growth_rates(out["at"] + d).max_rate < top
    for rho in (out["half_from"], out["half_to"]):
        assert ring.growth_rates(rho).max_rate == pytest.approx(top / 2, rel=1e-9)
    assert tables.load(ROOT)["ring"]["boundary"][0]["rho_star"] == stability_boundary(0.45, 0.1)
