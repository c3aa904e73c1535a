"""``schelling study``: the list, and one quick study end to end in a subprocess (its tables,
its data with provenance, a rerun that resumes)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import xarray as xr

from schelling.studies import STUDIES


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "schelling.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=280)


def test_study_list_json(tmp_path):
    proc = _cli("study", "list", "--json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    payload = json.loads(proc.stdout)
    assert [s["name"] for s in payload["studies"]] == list(STUDIES)
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_an_unknown_study_is_one_line(tmp_path):
    proc = _cli("study", "nope", cwd=tmp_path)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1


@pytest.mark.slow
def test_a_quick_study_end_to_end_and_resumed(tmp_path):
    out = tmp_path / "pd"
    proc = _cli("study", "phase-diagram", "--quick", "--out", str(out), "--workers", "2",
                "--json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    payload = json.loads(proc.stdout)  # exactly one JSON object
    assert set(payload) == {"study", "quick", "tables", "data", "seconds"}
    assert payload["study"] == "phase-diagram" and payload["quick"] is True
    rows = payload["tables"]["rho_c"]
    grid = [(K, T) for K in range(3, 7) for T in range(1, K // 2 + 1)]
    assert [(r["K"], r["T"]) for r in rows] == grid
    from schelling.wellmixed import WellMixed

    jp = WellMixed(4, 1).jamming_point(tol=1e-6, eigen=False, progress=False)
    assert rows[grid.index((4, 1))]["rho_c"] == jp.rho_c
    # the data and its provenance; the tables as Markdown and JSON
    nc = [Path(p) for p in payload["data"] if p.endswith(".nc")]
    assert len(nc) == 4 and all(Path(p).exists() for p in payload["data"])
    with xr.open_dataset(nc[0]) as ds:
        assert "schelling_version" in str(dict(ds.attrs))
    assert json.loads((out / "tables" / "rho_c.json").read_text()) == rows
    assert (out / "tables" / "rho_c.md").read_text().startswith("| K | T | rho_c")
    # a rerun resumes: every task is stored, the tables are the same
    again = json.loads(_cli("study", "phase-diagram", "--quick", "--out", str(out), "--json",
                            cwd=tmp_path).stdout)
    assert again["tables"] == payload["tables"]
