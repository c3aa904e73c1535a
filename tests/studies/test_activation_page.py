"""docs/finite-cities.md shows the activation tables as the shipped data make them."""

from __future__ import annotations

import re
from pathlib import Path

from schelling.studies import activation as act

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "finite-cities.md"
REGION = re.compile(r"<!-- generated: finite-cities\.activation -->\n(?P<body>.*?)"
                    r"<!-- end generated -->", re.S)


def test_the_page_shows_the_tables_the_shipped_data_make():
    found = REGION.findall(PAGE.read_text(encoding="utf-8"))
    assert len(found) == 1, "the page needs exactly one finite-cities.activation region"
    assert found[0] == act.page_table(ROOT)


def test_the_shipped_data_are_the_declared_grid_drawn_with_its_engine():
    summary = act.load_summary(ROOT / act.DATA)
    assert summary["engine"] == act.ENGINE and summary["seed"] == act.SEED
    assert summary["predict"] is False and summary["t_max"] == act.T_MAX
    got = {(p["delta"], p["N"]): p["cities"] for p in summary["points"]}
    assert got == {(p.delta, p.N): p.replicates for p in act.FULL}
    for p in summary["points"]:
        assert p["unjammed"] + p["absorbed"] + p["undecided"] == p["cities"]
        assert p["failed"] == 0
