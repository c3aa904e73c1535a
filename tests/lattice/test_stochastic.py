"""simulate(): seeds, conservation, snapshots, frozen detection, provenance, bad input."""

import numpy as np
import pytest
import xarray as xr

from schelling.errors import SchellingError
from schelling.lattice import (
    Lattice,
    LatticeEnsemble,
    acceptable_vacancies,
    interface_density,
    random_city,
    segregation_coefficient,
    unhappy_fraction,
)
from schelling.lattice import reference as ref
from schelling.seeds import replicate_rng


def strip(ds):
    ds = ds.copy()
    ds.attrs.pop("created", None)
    return ds


def test_random_city_has_the_right_agents():
    lat = Lattice(20)
    g = random_city(lat, 0.13, seed=3)
    n = round(0.87 / 2 * 400)
    assert g.shape == (20, 20) and g.dtype == np.int8
    assert (g == 1).sum() == n and (g == 2).sum() == n and (g == 0).sum() == 400 - 2 * n
    assert lat.agent_counts(0.13) == (n, n)


def test_same_seed_same_result_and_replicates_rerun_alone():
    lat = Lattice(16)
    a = lat.simulate(0.2, 10, replicates=3, seed=7, snapshots=[0, 5])
    b = lat.simulate(0.2, 10, replicates=3, seed=7, snapshots=[0, 5])
    xr.testing.assert_identical(strip(a.data), strip(b.data))
    c = lat.simulate(0.2, 10, replicates=3, seed=8)
    assert not np.array_equal(a.data["final"].values, c.data["final"].values)
    alone = lat.simulate(0.2, 10, replicates=1, seed=7, first_replicate=2, snapshots=[0, 5])
    assert alone.data["replicate"].values.tolist() == [2]
    for name in ("x", "s", "final", "snapshot", "frozen"):
        np.testing.assert_array_equal(alone.data[name].sel(replicate=2).values,
                                      a.data[name].sel(replicate=2).values)


def test_seed_none_is_recorded_and_rebuilds_the_run():
    lat = Lattice(12, rule="gauvin", T=0.4)
    a = lat.simulate(0.25, 5, seed=None)
    assert isinstance(a.seed, int)
    b = a.lattice.simulate(a.provenance["parameters"]["rho"], 5, seed=a.seed)
    assert a.lattice == lat
    np.testing.assert_array_equal(a.data["final"].values, b.data["final"].values)


@pytest.mark.parametrize(
    "lat",
    [Lattice(10), Lattice(9, rule="gauvin", T=0.5, boundary="free"),
     Lattice(10, rule="classic", wanted_count=3)],
    ids=["twin", "gauvin-free", "classic"],
)
def test_simulation_is_the_reference_from_the_replicate_generator(lat):
    """Whole pipeline: city and moves from replicate_rng(seed, i), chunked at the records."""
    rho, t_max, seed = 0.2, 6, 4
    ens = lat.simulate(rho, t_max, replicates=2, seed=seed, record_every=2, snapshots=[0, 3])
    for rep in (0, 1):
        rng = replicate_rng(seed, rep)
        city = random_city(lat, rho, rng)
        np.testing.assert_array_equal(ens.snapshot(rep, 0), city)
        if lat.scheme == "pairs":
            r = ref.run_pairs(lat, city, t_max * lat.n_sites, rng)
        else:
            r = ref.run_sweeps(lat, city, t_max, rng)
        final = ens.data["final"].sel(replicate=rep).values
        np.testing.assert_array_equal(final, r.grid)
        assert bool(ens.data["frozen"].sel(replicate=rep)) == r.frozen
        # the recorded observables are those of the city
        last = ens.data.sel(replicate=rep).isel(t=-1)
        assert float(last["x"]) == pytest.approx(interface_density(lat, final), abs=1e-14)
        assert float(last["s"]) == pytest.approx(segregation_coefficient(lat, final), abs=1e-14)
        assert float(last["unhappy"]) == pytest.approx(unhappy_fraction(lat, final), abs=1e-14)
        if lat.scheme == "pairs":
            W = acceptable_vacancies(lat, final)
            assert round(float(last["w_A"]) * lat.n_sites) == W.A
            assert round(float(last["w_B"]) * lat.n_sites) == W.B


def test_agents_are_conserved_in_every_snapshot():
    for lat in (Lattice(14, boundary="free"), Lattice(14, rule="classic", radius=2)):
        ens = lat.simulate(0.3, 8, replicates=2, seed=1, snapshots=range(9))
        n = lat.agent_counts(0.3)[0]
        snaps = ens.data["snapshot"].values
        assert snaps.shape == (2, 9, 14, 14)
        assert np.all((snaps == 1).sum(axis=(2, 3)) == n)
        assert np.all((snaps == 2).sum(axis=(2, 3)) == n)
        acc = ens.data["accepted"].values[:, 1:]
        assert np.all((acc >= 0) & (acc <= 1)) and acc.max() > 0
        assert np.isnan(ens.data["accepted"].values[:, 0]).all()


def test_frozen_city_is_detected_and_stays_put():
    lat = Lattice(20)  # jammed: freezes after some tens of time units
    ens = lat.simulate(0.08, 100, replicates=3, seed=2, record_every=1, snapshots=[99, 100])
    assert ens.frozen_fraction == 1.0
    for rep in range(3):
        d = ens.data.sel(replicate=rep)
        tf = float(d["t_frozen"])
        assert 1 < tf < 98
        final = d["final"].values
        assert acceptable_vacancies(lat, final).frozen
        after = d.where(d["t"] > tf + 1, drop=True)
        assert np.all(after["accepted"].values == 0)
        assert np.all(after["x"].values == after["x"].values[-1])
        assert float(d["w_A"].isel(t=-1)) == 0 and float(d["w_B"].isel(t=-1)) == 0
        np.testing.assert_array_equal(d["snapshot"].values[0], d["snapshot"].values[1])


def test_classic_frozen_when_everyone_is_happy():
    lat = Lattice(20, rule="classic", wanted_share=0.3)
    ens = lat.simulate(0.2, 100, replicates=2, seed=0)
    assert ens.frozen_fraction == 1.0
    assert np.all(ens.data["unhappy"].isel(t=-1).values == 0)
    tf = ens.data["t_frozen"].values
    assert np.all(tf == np.round(tf)) and np.all(tf < 100)


def test_save_load_round_trip(tmp_path):
    ens = Lattice(10).simulate(0.2, 4, replicates=2, seed=3, snapshots=[1])
    path = ens.save(tmp_path / "run.nc")
    back = LatticeEnsemble.load(path)
    np.testing.assert_array_equal(back.data["snapshot"].values, ens.data["snapshot"].values)
    np.testing.assert_array_equal(back.data["frozen"].values, ens.data["frozen"].values)
    assert back.seed == 3 and back.lattice == Lattice(10)
    assert back.summary()["x_final_mean"] == pytest.approx(ens.summary()["x_final_mean"])


def test_record_times_and_time_units():
    e = Lattice(10).simulate(0.2, 2.5, seed=1, record_every=0.5)
    assert np.allclose(e.data["t"].values, [0, 0.5, 1, 1.5, 2, 2.5])
    assert e.data.attrs["time_unit"] == "L*L attempted moves"
    e = Lattice(10).simulate(0.2, 3.5, seed=1, record_every=1)
    assert np.allclose(e.data["t"].values, [0, 1, 2, 3, 3.5])
    c = Lattice(10, rule="classic").simulate(0.2, 250, seed=1)
    assert c.data["t"].values[1] == 2 and c.data["t"].values[-1] == 250


@pytest.mark.parametrize(
    ("lat", "kwargs", "match"),
    [
        (Lattice(10), {"t_max": 0}, "t_max must be a positive number"),
        (Lattice(10), {"t_max": 5, "record_every": 6}, "record_every"),
        (Lattice(10), {"t_max": 5, "snapshots": [6]}, "snapshot times"),
        (Lattice(10), {"t_max": 5, "replicates": 0}, "replicates"),
        (Lattice(10), {"t_max": 5, "seed": -1}, "seed"),
        (Lattice(10, rule="classic"), {"t_max": 2.5}, "whole sweeps"),
        (Lattice(10, rule="classic"), {"t_max": 5, "snapshots": [1.5]}, "whole sweeps"),
    ],
)
def test_bad_simulation_input(lat, kwargs, match):
    t_max = kwargs.pop("t_max")
    with pytest.raises(SchellingError, match=match):
        lat.simulate(0.2, t_max, **kwargs)


def test_snapshot_accessor():
    e = Lattice(10).simulate(0.2, 3, seed=1, snapshots=[1, 2])
    np.testing.assert_array_equal(e.snapshot(0, 2), e.data["snapshot"].values[0, 1])
    with pytest.raises(SchellingError, match=r"no snapshot at t=1\.5"):
        e.snapshot(0, 1.5)
    plain = Lattice(10).simulate(0.2, 3, seed=1)
    np.testing.assert_array_equal(plain.snapshot(), plain.data["final"].values[0])


def test_replicate_ids_keep_final_and_progress(capsys):
    lat = Lattice(10)
    batch = lat.simulate(0.2, 3, replicates=4, seed=5)
    picked = lat.simulate(0.2, 3, replicate_ids=[3, 1], seed=5, keep_final=False, progress=True)
    assert picked.data["replicate"].values.tolist() == [3, 1]
    assert "final" not in picked.data
    np.testing.assert_array_equal(picked.data["x"].sel(replicate=3).values,
                                  batch.data["x"].sel(replicate=3).values)
    with pytest.raises(SchellingError, match="kept no city"):
        picked.snapshot()
    with pytest.raises(SchellingError, match="replicate_ids"):
        lat.simulate(0.2, 3, replicate_ids=[1, 1], seed=5)
    assert "lattice twin" in capsys.readouterr().err  # the progress bar, on stderr


def test_frozen_from_the_start():
    everyone_happy = Lattice(10, rule="classic", wanted_share=0.0)
    e = everyone_happy.simulate(0.3, 5, seed=1, snapshots=[0, 5])
    assert bool(e.data["frozen"][0]) and float(e.data["t_frozen"][0]) == 0.0
    np.testing.assert_array_equal(e.snapshot(0, 0), e.snapshot(0, 5))
    strict = Lattice(10, T=1)  # a move needs a vacancy without unlike neighbours: rare
    grid = random_city(strict, 0.05, replicate_rng(3, 0))
    assert acceptable_vacancies(strict, grid).frozen
    e = strict.simulate(0.05, 5, seed=3, snapshots=[0])
    np.testing.assert_array_equal(e.snapshot(0, 0), grid)
    assert bool(e.data["frozen"][0]) and float(e.data["t_frozen"][0]) == 0.0
    assert np.all(e.data["accepted"].values[0, 1:] == 0)
