"""The Euler-step table of docs/conventions.md (schelling.studies.euler_step): made from the
shipped data, which say how they were drawn; a changed number changes the table."""

from __future__ import annotations

import copy
import json
from pathlib import Path

from schelling.studies import euler_step as es

ROOT = Path(__file__).resolve().parents[2]


def _shipped() -> dict:
    return json.loads((ROOT / es.DATA).read_text(encoding="utf-8"))


def test_the_shipped_steps_are_the_declared_ones():
    data = _shipped()
    assert [r["dt"] for r in data["euler"]] == list(es.STEPS)
    assert all(r["method"] == "euler" for r in data["euler"])
    assert data["provenance"]["tol"] == es.TOL and data["provenance"]["schelling_version"]
    for row in [data["converged"], *data["euler"]]:
        lo, hi = row["bracket"]
        assert 0 < hi - lo <= es.TOL and lo < row["rho_c"] < hi
    # Euler moves rho_c up, the more the larger the step
    rhos = [r["rho_c"] for r in data["euler"]]
    assert rhos == sorted(rhos, reverse=True) and rhos[-1] > data["converged"]["rho_c"]


def test_the_table_reads_the_data():
    data = _shipped()
    table = es.markdown(data)
    assert f"{data['euler'][-1]['rho_c']:.10f}" in table
    moved = copy.deepcopy(data)
    moved["euler"][0]["rho_c"] += 1e-6
    assert es.markdown(moved) != table
    assert es.page_table(ROOT) == table
