"""docs/lattice-phases.md: its tables of the destination study and of T_s's nature are those
made from the shipped data (docs/data/gauvin-destination.json, the diagram's netCDF)."""

import json
import re
from pathlib import Path

import pytest

from schelling.studies import gauvin_destination as gd

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "lattice-phases.md"
REGION = re.compile(r"<!-- generated: (?P<name>[\w.:/-]+) -->\n(?P<body>.*?)<!-- end generated -->",
                    re.S)
SOURCES = {"lattice-phases.gauvin-destination": gd.page_tables,
           "lattice-phases.t-s": gd.t_s_table}


def regions() -> dict[str, str]:
    return {m["name"]: m["body"] for m in REGION.finditer(PAGE.read_text(encoding="utf-8"))}


@pytest.mark.parametrize("name", sorted(SOURCES))
def test_page_table_is_the_shipped_data(name):
    found = regions()
    assert name in found, f"the page has no region {name}"
    assert found[name] == SOURCES[name](ROOT).rstrip("\n") + "\n"


def test_the_docs_build_knows_the_regions():
    text = (ROOT / "docs" / "_ext" / "generated.py").read_text()
    for name in SOURCES:
        assert f'"{name}"' in text


def test_shipped_data_has_provenance_and_the_decisive_runs():
    data = json.loads((ROOT / gd.DATA).read_text())
    prov = data["provenance"]
    assert prov["seed"] == gd.DEFAULT_SEED and prov["rule"] == "gauvin"
    assert set(prov["engine"]) == {"site", "choose"} and prov["schelling_version"]
    assert "one attempt per agent" in prov["time_unit"]["choose"]
    # at rho = 0.20, one step below their T_f (1/3), both readings have 100 runs at t = 2000
    at = [p for p in data["points"] if p["rho"] == 0.2 and p["T"] == "2/7" and p["t_max"] == 2000]
    assert {p["reading"] for p in at} == {"site", "choose"}
    assert all(p["runs"] == 100 for p in at)


def test_the_page_no_longer_guesses_the_cause():
    text = PAGE.read_text(encoding="utf-8")
    assert "likely cause" not in text
    assert "PLACEHOLDER" not in text
