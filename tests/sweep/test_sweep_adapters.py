"""The model task kinds: each sweep result equals the model called directly with the task's
seed (a result is rebuilt from its provenance alone). Small sizes; in-process (workers=1)."""

from __future__ import annotations

import numpy as np
import pytest

from schelling.errors import SchellingError
from schelling.sweep import SweepSpec, collect, run


def sweep(tmp_path, kind, fixed, grid, replicates=1, seed=None, record="final", times=None):
    sweep_table = {"kind": kind, "replicates": replicates, "record": record}
    if seed is not None:
        sweep_table["seed"] = seed
    if times is not None:
        sweep_table["times"] = times
    spec = SweepSpec.from_dict({"sweep": sweep_table, "fixed": fixed, "grid": grid})
    result = run(spec, tmp_path / "out", workers=1, progress=False)
    assert result.failed == 0, result.failures
    return collect(tmp_path / "out")


def test_wellmixed_meanfield_jams_below_and_segregates_above_rho_c(tmp_path):
    from schelling import WellMixed

    got = sweep(tmp_path, "wellmixed.meanfield", {"K": 9, "T": 3}, {"rho": [0.05, 0.1]},
                record="series", times={"start": 0, "stop": 100, "num": 11})
    table = got.table
    assert "seed" not in table.columns  # deterministic
    # rho_c = 0.0796 for K = 9, T = 3
    assert table["outcome"].tolist() == ["jammed", "segregated"]
    direct = WellMixed(9, 3).mean_field(0.1, t_eval=np.linspace(0, 100, 11))
    assert table["x_inf"].iloc[1] == direct.x_inf
    x = got.dataset["x"].sel(rho=0.05, replicate=0).values
    assert x[0] == pytest.approx(0.5)  # the well-mixed start (docs/conventions.md)


def test_wellmixed_simulate_matches_the_model_with_the_task_seed(tmp_path):
    from schelling import WellMixed

    fixed = {"K": 9, "T": 3, "N": 40, "t_max": 4.0}
    table = sweep(tmp_path, "wellmixed.simulate", fixed, {"rho": [0.1, 0.3]},
                  replicates=2, seed=3).table
    assert len(table) == 4 and table["seed"].nunique() == 4
    row = table.iloc[3]
    from schelling.sweep.tasks import get_kind

    engine = get_kind("wellmixed.simulate").params["engine"].default  # the kind's, pinned
    assert engine == "rejection-free"
    ens = WellMixed(9, 3).simulate(N=40, rho=0.3, t_max=4.0, replicates=1,
                                   seed=int(row["seed"]), engine=engine)
    assert row["x_final"] == float(ens.to_xarray()["x"].values[0, -1])


def test_lattice_simulate_matches_the_model_with_the_task_seed(tmp_path):
    from schelling.lattice import Lattice

    table = sweep(tmp_path, "lattice.simulate", {"L": 10, "T": 3, "t_max": 3.0},
                  {"rho": [0.2]}, replicates=2, seed=5).table
    row = table.iloc[1]
    ds = Lattice(10, T=3).simulate(0.2, 3.0, replicates=1, seed=int(row["seed"])).to_xarray()
    assert row["x_final"] == float(ds["x"].values[0, -1])
    assert row["s_final"] == float(ds["s"].values[0, -1])


def test_ring_simulate_matches_the_model_with_the_task_seed(tmp_path):
    from schelling.ring import Ring

    fixed = {"N": 5, "tau": 0.45, "kappa": 0.1, "K": 100, "t_max": 1.0}
    table = sweep(tmp_path, "ring.simulate", fixed, {"rho": [0.1]}, replicates=2, seed=8).table
    row = table.iloc[0]
    ds = Ring(5, 0.45, 0.1).simulate(100, 0.1, 1.0, replicates=1,
                                     seed=int(row["seed"])).to_xarray()
    assert row["zeta_final"] == float(ds["zeta_abs_mean"].values[0, -1])


def test_ring_meanfield_grows_at_the_linear_rate(tmp_path):
    # paper Fig. 4: N = 10, rho = 0.1, kappa = 0.1, tau = 0.45: growth rate 0.8
    # (docs/conventions.md)
    fixed = {"N": 10, "tau": 0.45, "kappa": 0.1, "t_max": 2.0, "epsilon": 1e-6}
    got = sweep(tmp_path, "ring.meanfield", fixed, {"rho": [0.1]}, record="series",
                times={"start": 0, "stop": 2, "num": 5})
    assert got.table["linear_rate"].iloc[0] == pytest.approx(0.8, rel=1e-12)
    z = got.dataset["zeta_abs_mean"].sel(rho=0.1, replicate=0).values
    # with epsilon = 1e-6 the run stays linear: <|zeta|> grows like exp(0.8 t)
    assert np.log(z[-1] / z[0]) / 2.0 == pytest.approx(0.8, rel=1e-3)


def test_bad_model_values_are_refused_before_running():
    with pytest.raises(SchellingError, match=r"T must be .* at the grid point rho=0.1, T=9"):
        SweepSpec.from_dict({"sweep": {"kind": "wellmixed.meanfield"},
                             "fixed": {"K": 9}, "grid": {"rho": [0.1], "T": [3, 9]}})
    with pytest.raises(SchellingError, match="rho"):
        SweepSpec.from_dict({"sweep": {"kind": "lattice.simulate", "seed": 1},
                             "fixed": {"L": 10, "t_max": 1.0}, "grid": {"rho": [0.2, 1.5]}})
    with pytest.raises(SchellingError, match="K=2 is too small"):
        SweepSpec.from_dict({"sweep": {"kind": "ring.simulate", "seed": 1},
                             "fixed": {"N": 5, "tau": 0.45, "kappa": 0.1, "rho": 0.1},
                             "grid": {"K": [100, 2]}})
    with pytest.raises(SchellingError, match="deterministic"):
        SweepSpec.from_dict({"sweep": {"kind": "ring.meanfield", "seed": 1}})
