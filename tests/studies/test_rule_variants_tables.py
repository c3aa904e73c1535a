"""The move-rules page's tables (schelling.studies.rule_variants_tables) are made from the
shipped data: a changed number in a copy of docs/data/rule-variants.json changes the table or
the sentence under it; and the data's maker (rule_variants.page_data) brackets rho_c."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from schelling.studies import rule_variants
from schelling.studies import rule_variants_tables as tables

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def copy(tmp_path):
    """A root holding a copy of the shipped data, and a way to edit it."""
    target = tmp_path / rule_variants.DATA
    target.parent.mkdir(parents=True)
    shutil.copy(ROOT / rule_variants.DATA, target)

    def edit(change):
        data = json.loads(target.read_text(encoding="utf-8"))
        change(data)
        target.write_text(json.dumps(data), encoding="utf-8")
        return tmp_path

    return edit


def _row(data, table, **labels):
    return next(r for r in data[table] if all(r[k] == v for k, v in labels.items()))


def test_the_shipped_data_gives_the_papers_rho_c_and_brackets_of_width_tol():
    data = tables.load(ROOT)
    tol = data["provenance"]["parameters"]["tol"]
    for name in ("asymmetric", "phi", "push"):
        for r in data[name]:
            assert r["low"] < r["rho_c"] < r["high"]
            assert r["high"] - r["low"] <= tol * (1 + 1e-6)
    paper = _row(data, "asymmetric", T_A=3, T_B=3)
    assert paper["low"] <= 0.0796144847 <= paper["high"]  # the converged rho_c of the report
    assert "| (3, 3), the paper | 0.07961448 | [0.079614480, 0.079614490] |" in \
        tables.asymmetric_region(ROOT)


def test_a_changed_bracket_changes_the_asymmetric_table_and_its_verdict(copy):
    def move(data):
        r = _row(data, "asymmetric", T_A=3, T_B=2)
        r["rho_c"], r["low"], r["high"] = 0.25, 0.2499999, 0.2500001  # above T = 2's 0.2093

    before = tables.asymmetric_region(ROOT)
    after = tables.asymmetric_region(copy(move))
    assert "| (3, 2) | 0.25000000 | [0.249999900, 0.250000100] |" in after
    assert "lies between those of the two symmetric models" in before
    assert "lies between those of the two symmetric models" not in after


def test_the_phi_sentence_follows_the_data(copy):
    assert "ratio 1 : 4.0" in tables.phi_region(ROOT)

    def shallower(data):
        _row(data, "phi", phi=0.4)["rho_c"] = _row(data, "phi", phi=0.5)["rho_c"] - 0.0028

    text = tables.phi_region(copy(shallower))
    assert "ratio 1 : 1.9" in text or "ratio 1 : 2.0" in text


def test_push_brackets_that_part_are_reported(copy):
    assert "within 4e-12 of each other" in tables.push_region(ROOT)

    def part(data):
        r = _row(data, "push", T=2, moves="push")
        r["low"], r["high"] = r["low"] + 2e-9, r["high"] + 2e-9

    assert "within 2e-9 of each other" in tables.push_region(copy(part))


def test_the_thaw_slope_is_computed_from_the_times(copy):
    assert "is 0.499 between tau = 0.045 and 0.04" in tables.thaw_region(ROOT)

    def faster(data):
        last = min(data["thaw"]["rows"], key=lambda r: r["tau"])
        last["t_segregate"] /= 2.0

    # log 2 / (1/0.04 - 1/0.045) = 0.249 less slope
    assert "is 0.249 between tau = 0.045 and 0.04" in tables.thaw_region(copy(faster))


def test_page_data_brackets_the_jamming_point_and_records_its_settings():
    data = rule_variants.page_data(tol=1e-4, pairs=((3, 3),), phis=(0.5,), Ts=(3,),
                                   x_inf=False, thaw=False, progress=False)
    assert data["provenance"]["parameters"] == {"K": 9, "T": 3, "tol": 1e-4}
    assert "schelling_version" in data["provenance"]
    for r in (data["asymmetric"][0], data["phi"][0], *data["push"]):
        assert r["low"] <= 0.0796145 <= r["high"] and r["high"] - r["low"] <= 1e-4 * 1.000001
    json.dumps(data)  # JSON-ready
