"""Finite size at rho = 0.08 (schelling.studies.finite_size): the table's counts from a summary
made by hand, the study's sweeps, and the shipped summary's provenance."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from schelling.studies import finite_size as fs

ROOT = Path(__file__).resolve().parents[2]


def _summary() -> dict:
    return {"rows": [
        {"N": 1000, "runs": 40,
         "unjamming_time": [1500.0] * 9 + [2000.0] + [3000.0] * 6 + [None] * 24,
         "fate": ["unjammed"] * 16 + ["absorbed"] * 23 + ["jammed"]},
        {"N": 4000, "runs": 4, "unjamming_time": [None, 2500.0, None, None],
         "fate": ["absorbed", "unjammed", "absorbed", "jammed"]}]}


def test_the_table_counts_the_cities():
    rows = fs.table_rows(_summary())
    # the city that unjams at t = 2000 exactly is no longer jammed then (a count with "<"
    # instead of "<=" says 31)
    assert rows[0]["jammed_2000"] == 30 and rows[0]["jammed_5000"] == 24
    assert rows[0]["absorbed"] == 23
    assert rows[1]["jammed_2000"] == 4 and rows[1]["jammed_5000"] == 3
    text = fs.markdown(_summary())
    assert "| 1 000 | 40 | 0.75 ± 0.07 | 0.60 ± 0.08 | 0.57 ± 0.08 |" in text
    assert "| 4 000 | 4 | 4 of 4 | 3 of 4 | 2 of 4 | 2500 (2500–2500) |" in text
    assert math.isclose(rows[0]["median"], 1500.0)


def test_the_study_runs_its_sweeps(tmp_path, monkeypatch):
    monkeypatch.setattr(fs, "QUICK_ROWS", ((200, 6),))
    summary = fs.compute(quick=True, out=tmp_path, workers=1, progress=False)
    (row,) = summary["rows"]
    assert row["N"] == 200 and len(row["fate"]) == len(row["unjamming_time"]) == 6
    assert all(f in ("unjammed", "absorbed", "jammed") for f in row["fate"])
    unjammed = [t is not None for t in row["unjamming_time"]]
    assert unjammed == [f == "unjammed" for f in row["fate"]]
    again = fs.compute(quick=True, out=tmp_path, workers=1, progress=False)  # resumed
    assert again["rows"] == summary["rows"]
    assert summary["provenance"]["engine"] == fs.ENGINE


def test_the_shipped_summary_says_how_it_was_drawn():
    summary = fs.load(ROOT / fs.DATA)
    prov = summary["provenance"]
    assert (prov["seed"], prov["engine"], prov["rho"]) == (fs.SEED, fs.ENGINE, fs.RHO)
    assert prov["schelling_version"] and summary["quick"] is False
    assert [(r["N"], r["runs"]) for r in summary["rows"]] == list(fs.ROWS)


@pytest.mark.parametrize("bad", [{"rows": []}])
def test_an_empty_summary_gives_a_header_only(bad):
    assert fs.markdown(bad).count("\n") == 2
