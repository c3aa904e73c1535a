from __future__ import annotations

import math

import numpy as np
import pytest

from schelling.errors import SchellingError
from schelling.figures import FIGURES, fig2, get
from schelling.figures._base import (
    Task,
    first_crossing,
    resolve_settings,
    run_tasks,
    seed_for,
    settings_key,
)


def _draw(seed: int, n: int) -> list[float]:
    return np.random.default_rng(seed).random(n).tolist()


def test_run_tasks_does_not_depend_on_workers():
    tasks = [Task(i, _draw, {"seed": seed_for(7, "test", "draw", i=i), "n": 3}, cost=i + 1)
             for i in range(4)]
    assert run_tasks(tasks, workers=1, progress=False) == run_tasks(tasks, workers=2,
                                                                     progress=False)


def test_seed_for_depends_on_identity_not_order():
    assert seed_for(1, "fig1", "sim", rho=0.1) == seed_for(1, "fig1", "sim", rho=0.1)
    assert seed_for(1, "fig1", "sim", rho=0.1) != seed_for(1, "fig1", "sim", rho=0.2)
    assert seed_for(1, "fig1", "sim", rho=0.1) != seed_for(2, "fig1", "sim", rho=0.1)


def test_first_crossing():
    assert first_crossing([0.0, 1.0, 2.0], [0.5, 0.5, 0.0], 0.25) == pytest.approx(1.5)
    assert math.isnan(first_crossing([0.0, 1.0], [0.5, 0.4], 0.25))


def test_settings():
    s = resolve_settings("fig2", fig2.FULL, None, {"runs": 4})
    assert s.runs == 4 and s.N == fig2.FULL.N
    assert settings_key(s) != settings_key(fig2.FULL)
    with pytest.raises(SchellingError, match="unknown setting"):
        resolve_settings("fig2", fig2.FULL, None, {"rn": 4})
    with pytest.raises(SchellingError, match="no figure"):
        get("fig5")
    assert FIGURES == ("fig1", "fig2", "fig3", "fig4")


def test_recompute_from_provenance_alone(fig2_ds, tmp_path):
    from schelling.figures import recompute
    from schelling.results import load, save

    path = save(fig2_ds, tmp_path / "fig2.nc")
    again = recompute(load(path), progress=False)
    np.testing.assert_array_equal(again["x_sim"].values, fig2_ds["x_sim"].values)
    np.testing.assert_array_equal(again["x_mf"].values, fig2_ds["x_mf"].values)
    bare = fig2_ds.copy()
    bare.attrs = {}
    with pytest.raises(SchellingError, match="not a figure"):
        recompute(bare)
