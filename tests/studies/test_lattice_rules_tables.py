"""The lattice-rules page's example table (schelling.studies.lattice_rules_tables) is made from
the shipped data, and the data's maker runs each point from its stated seed."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from schelling.lattice import Lattice
from schelling.studies import lattice_rules_tables as tables

ROOT = Path(__file__).resolve().parents[2]


def test_the_table_reads_the_shipped_file_and_a_changed_number_changes_it(tmp_path):
    shipped = tables.example_region(ROOT)
    assert "| `threshold(3)` (twin) | 0.08 | 0.462 ± 0.003 | 0.690 ± 0.008 | 8 of 8, at t = " \
           "24.0 on average |" in shipped
    assert "push moves leave fewer agents unhappy" in shipped
    data = json.loads((ROOT / tables.DATA).read_text(encoding="utf-8"))
    push = next(r for r in data["rows"] if r["label"].startswith("`push") and r["rho"] == 0.15)
    push["unhappy"] = 0.05
    (tmp_path / tables.DATA).parent.mkdir(parents=True)
    (tmp_path / tables.DATA).write_text(json.dumps(data), encoding="utf-8")
    changed = tables.example_region(tmp_path)
    assert "| `push(threshold(3))` | 0.15 | 0.065 ± 0.004 | 0.050 ± 0.003 | 0 of 8 |" in changed
    assert "push moves leave about as many agents unhappy" in changed


def test_measure_runs_every_point_from_its_seed():
    out = tables.measure(replicates=2, t_max=4.0, size=12, progress=False)
    rows = out["rows"]
    assert len(rows) == len(tables.RULES) * len(tables.RHOS)
    assert [r["seed"] for r in rows[:3]] == [1000, 1001, 1010]
    assert out["provenance"]["parameters"]["t_max"] == 4.0
    r = rows[2]  # threshold(3, T_B=4) at rho = 0.08
    _, rule, phi = tables.RULES[1]
    ens = Lattice(12, rule=rule, phi=phi).simulate(0.08, 4.0, replicates=2, seed=1010,
                                                   progress=False)
    x = ens.data["x"].isel(t=-1).values
    assert r["x"] == float(np.mean(x))
    assert r["x_sem"] == float(np.std(x, ddof=1) / np.sqrt(2))
    json.dumps(out)
