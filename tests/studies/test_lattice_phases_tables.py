"""The lattice phase-diagram page's tables (schelling.studies.lattice_phases_tables) are made
from the shipped data: a changed number in a copy of a shipped file changes the table or the
sentence under it."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from schelling.studies import lattice_phases as phases
from schelling.studies import lattice_phases_tables as tables

ROOT = Path(__file__).resolve().parents[2]


def _copy_nc(tmp_path: Path, path: Path, change) -> Path:
    with xr.open_dataset(ROOT / path) as ds:
        ds = ds.load()
    change(ds)
    (tmp_path / path).parent.mkdir(parents=True, exist_ok=True)
    ds.to_netcdf(tmp_path / path)
    return tmp_path


def _point(ds, rho, T):
    return (int(np.flatnonzero(np.isclose(ds["rho"].values, rho))[0]),
            int(np.flatnonzero(np.isclose(ds["T"].values, T))[0]))


def test_the_t_f_table_reads_the_diagrams_counts(tmp_path):
    shipped = tables.t_f_region(ROOT)
    assert "| 0.12 | 3/8 | 3/8 | | 1/3: 8/20 [0.22, 0.61] | yes |" in shipped
    assert "| 0.46 | 1/8 | 0 | 0 | 0: 97/100 [0.92, 0.99] | yes, within our errors |" in shipped

    def freeze_all(ds):
        i, j = _point(ds, 0.12, 1 / 3)
        ds["n_frozen"].values[i, j] = ds["n_runs"].values[i, j]

    assert "| 0.12 | 3/8 | 3/8 | | 1/3: 0/20 [0.00, 0.16] | yes |" in tables.t_f_region(
        _copy_nc(tmp_path, tables.DIAGRAM, freeze_all))


def test_the_t_f_sentence_follows_the_checked_runs(tmp_path):
    assert "none of our 100 runs froze" in tables.t_f_region(ROOT)

    def three_froze(ds):
        rows = json.loads(ds.attrs["comparison"])
        rows[1]["checked"][0]["moving"] = 0.97  # rho = 0.04, T = 3/7
        ds.attrs["comparison"] = json.dumps(rows)

    text = tables.t_f_region(_copy_nc(tmp_path, tables.DIAGRAM, three_froze))
    assert "none of our 100 runs froze" not in text
    assert "3/7: 97/100" in text and "at most 3 of our runs froze" in text


def test_their_table_1_brackets_the_half_frozen_density():
    assert tables.their_rho_f("1/3") == (0.14, 0.20)
    assert tables.their_rho_f("1/2") == (0.0, 0.02)  # their T_f is 1/2 or less everywhere
    assert tables.their_rho_f("0") == (0.46, math.inf)


def test_rho_f_is_printed_with_its_error(tmp_path):
    assert "| rho_f | 0.030(6) |" in tables.rho_f_region(ROOT)

    def wider(ds):
        ds["rho_f_err"].values[_point(ds, 0.02, 3 / 7)[1]] = 0.012

    assert "| rho_f | 0.030(12) |" in tables.rho_f_region(_copy_nc(tmp_path, tables.DIAGRAM,
                                                                      wider))


def test_the_long_runs_table_reads_the_shipped_summary(tmp_path):
    shipped = tables.s_long_region(ROOT)
    assert "| 0.02 | 1.00 | 0.58 +- 0.02 | 0.85 +- 0.05 | 0.077 +- 0.003 |" in shipped
    assert "at 6, 12 and 18%" in shipped
    for path in (tables.DIAGRAM, tables.LONG_S):
        (tmp_path / path).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / path, tmp_path / path)
    data = json.loads((ROOT / tables.LONG_S).read_text(encoding="utf-8"))
    p = next(p for p in data["points"] if p["rho"] == 0.02 and p["T"] == "5/7")
    p["s_mean"] = 0.98
    (tmp_path / tables.LONG_S).write_text(json.dumps(data), encoding="utf-8")
    changed = tables.s_long_region(tmp_path)
    assert "| 0.02 | 1.00 | 0.58 +- 0.02 | 0.98 +- 0.05 |" in changed
    assert "at 2, 6, 12 and 18%" in changed


def test_the_long_runs_summary_is_the_diagrams_mean_over_runs():
    settings = phases.PhaseSettings(L=10, rhos=(0.1, 0.2), tolerances=("1/2",), replicates=3,
                                    t_max=100.0, record_every=10.0, check_replicates=0)
    rows = [{"rho": rho, "T": 0.5, "regime": "segregated", "s_late": s, "s_var": 0.0,
             "x_late": 0.1, "n_agents": 80, "unlike_pairs": 0.1, "s_initial": 0.02,
             "moves_late": 0.1} for rho in (0.1, 0.2) for s in (0.2, 0.4, 0.9)]
    ds = phases.diagram(rows, settings, attrs={"parameters": json.dumps(settings.to_dict()),
                                               "seed": "7"})
    out = tables.long_s_summary(ds)
    assert out["provenance"]["seed"] == "7" and out["provenance"]["parameters"]["L"] == 10
    p = out["points"][0]
    assert (p["rho"], p["T"], p["runs"], p["n_segregated"]) == (0.1, "1/2", 3, 3)
    assert p["s_mean"] == pytest.approx(0.5)
    assert p["s_sem"] == pytest.approx(np.std([0.2, 0.4, 0.9], ddof=1) / math.sqrt(3))


def test_the_twin_tables_read_the_shipped_study(tmp_path):
    assert "| 100 | 0.1180 +- 0.0004 | 0.0016 | 0.1137 +- 0.0003 | 0.0013 | 354 / 354 |" in \
        tables.twin_region(ROOT)
    assert "1 of 624 at L = 200, free edges" in tables.twin_region(ROOT)
    fit = tables.twin_fit_region(ROOT)
    assert "chi2/dof = 1.97, the error scaled" in fit and "0.1154 +- 0.0002" in fit

    def changed(ds):
        ext = json.loads(ds.attrs["extrapolation"])
        ds.attrs["extrapolation"] = json.dumps({**ext, "chi2_dof": 0.8})
        ds["undecided"].values[:] = 0
        ds["graph_undecided"].values[:] = 0

    root = _copy_nc(tmp_path, tables.TWIN, changed)
    assert "chi2/dof = 0.80)" in tables.twin_fit_region(root)
    assert "No run was left undecided" in tables.twin_region(root)


def test_the_geometry_sentence_checks_the_fall_with_clustering(tmp_path):
    shipped = tables.geometry_region(ROOT)
    assert "| blocks (Model A, N = 1089) | | 99 | 1.000 | 0.0811 +- 0.0006 |" in shipped
    assert "falls steadily" in shipped and "The Moore graph reproduces" in shipped

    def bump(ds):
        g = int(np.flatnonzero((ds["graph"].values == "rewired")
                               & np.isclose(ds["rewire"].values, 0.3))[0])
        ds["graph_rho_c"].values[g] = 0.19  # above the random graph's 0.1677

    assert "not at every step" in tables.geometry_region(_copy_nc(tmp_path, tables.TWIN, bump))


def test_the_t_s_sentence_counts_the_runs_either_side(tmp_path):
    shipped = tables.t_s_line_region(ROOT)
    assert "up to 0.35" in shipped and "except 2 of 20 mixed at 5/7 for rho = 0.35" in shipped
    assert "rho_s = 0.381 +- 0.005" in shipped

    def clean(ds):
        i, j = _point(ds, 0.35, 5 / 7)
        ds["n_mixed"].values[i, j], ds["n_segregated"].values[i, j] = 0, 20

    changed = tables.t_s_line_region(_copy_nc(tmp_path, tables.DIAGRAM, clean))
    assert "except" not in changed and "up to 0.35" in changed


def test_the_nature_sentences_follow_the_transitions(tmp_path):
    assert "(rho = 0.06, 0.12, 0.16, 0.23, 0.26, 0.35)" in tables.t_f_nature_region(ROOT)
    assert "to 0.40-0.85 at T_f" in tables.t_f_nature_region(ROOT)
    assert "abrupt for rho <= 0.20 (62-87%" in tables.t_s_nature_region(ROOT)

    def change(ds):
        i = _point(ds, 0.06, 0.5)[0]
        ds["T_f_coexistence"].values[i] = 0
        k = _point(ds, 0.23, 0.5)[0]
        ds["T_s_nature"].values[k] = "abrupt"

    root = _copy_nc(tmp_path, tables.DIAGRAM, change)
    assert "(rho = 0.12, 0.16, 0.23, 0.26, 0.35)" in tables.t_f_nature_region(root)
    assert "abrupt for rho <= 0.23" in tables.t_s_nature_region(root)
