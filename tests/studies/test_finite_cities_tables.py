"""The finite-cities study's shipped summary and the page's tables made from it
(schelling.studies.finite_cities_tables): the summary keeps what the tables need and says
how it was drawn, its totals count the cities, and its stored analysis is what the per-point
data give afresh."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from schelling.studies import finite_cities as fc
from schelling.studies import finite_cities_tables as ft

ROOT = Path(__file__).resolve().parents[2]
TINY = fc.Settings(N=(100, 300), u=(-0.2, 0.0, 0.3), delta=(-3e-3,), replicates=6,
                   t_max=1000.0, bootstrap=10)


@pytest.fixture(scope="module")
def tiny():
    return fc.compute(settings=TINY, seed=5, workers=1, progress=False, engine="rejection-free")


@pytest.fixture(scope="module")
def shipped():
    return ft.load_summary(ROOT / ft.DATA)


def test_the_totals_count_the_cities(tiny):
    summary = ft.summarise(tiny)
    totals = json.loads(summary.attrs["totals"])
    status = tiny["run_status"].values
    assert totals["cities"] == tiny.sizes["run"] == int(summary["n"].sum())
    assert totals["moves"] == int(tiny["run_moves"].values.sum())
    below = tiny["run_rho_effective"].values < tiny.attrs["rho_c"]
    assert totals["below"]["cities"] == int(below.sum())
    assert totals["below"]["absorbed"] == int((below & (status == "absorbed")).sum())
    assert "run" not in summary.dims and not any(v.startswith("run_") for v in summary.variables)
    for name in ("p_unjam", "S", "median_unjammed"):
        np.testing.assert_array_equal(summary[name].values, tiny[name].values)


def test_every_table_is_made_from_the_summary(tiny, tmp_path):
    path = ft.save_summary(tiny, tmp_path / "fc.nc")
    again = ft.load_summary(path)
    tables = ft.markdown_tables(again)
    assert set(tables) == set(ft.TABLES)
    a = json.loads(again.attrs["analysis"])
    assert f"{a['agreement']['100']['agreement_near']['value']:.3f}" in tables["agreement"]
    assert tables["agreement"].splitlines()[0] == "| N | 100 | 300 |"
    # a changed count changes the table: the tables read the data, not a copy
    again.attrs["analysis"] = json.dumps({**a, "collapse": {
        k: {**v, "quality": v["quality"] + 1.0} for k, v in a["collapse"].items()}})
    assert ft.markdown_tables(again)["collapse"] != tables["collapse"]


def test_the_shipped_summary_says_how_it_was_drawn(shipped):
    assert int(shipped.attrs["seed"]) == ft.SEED
    assert ft.ENGINE in shipped.attrs["engine"]
    assert shipped.attrs["schelling_version"]
    params = json.loads(shipped.attrs["parameters"])
    assert tuple(params["N"]) == fc.FULL.N and params["replicates"] == fc.FULL.replicates
    totals = json.loads(shipped.attrs["totals"])
    assert totals["cities"] == int(shipped["n"].sum())
    assert (ROOT / ft.DATA).stat().st_size < 5e6


@pytest.mark.slow
def test_the_shipped_analysis_is_what_the_data_give(shipped):
    """Regenerate the analysis (collapses, bootstrap, fits) from the shipped per-point data."""
    assert ft.reanalyse(shipped) == json.loads(shipped.attrs["analysis"])
