"""Collecting a sweep folder: the tidy table, the Dataset, provenance."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from schelling import load, read_provenance
from schelling.sweep import collect, execute, load_spec, run


def test_table_and_dataset_of_random_walks(write, tmp_path, RANDOM_WALK):
    out = tmp_path / "out"
    spec = load_spec(write(RANDOM_WALK))
    run(spec, out, workers=1, progress=False)
    result = collect(out)
    table = result.table
    assert len(table) == 18
    assert list(table.columns[:6]) == ["drift", "sigma", "replicate", "seed", "status",
                                       "x_final"]
    assert "n_steps" in table.columns  # a scalar of the task, not the fixed parameter
    assert (table["status"] == "done").all()
    assert table["seed"].dtype == np.uint64
    # the table's numbers are the tasks' own numbers
    task = list(spec.tasks())[7]
    direct = execute(task)
    row = table.iloc[7]
    assert (row["drift"], row["sigma"], row["replicate"]) == (
        task["params"]["drift"], task["params"]["sigma"], task["replicate"])
    assert row["x_final"] == direct["scalars"]["x_final"]

    ds = result.dataset
    assert dict(ds.sizes) == {"drift": 2, "sigma": 3, "replicate": 3, "t": 7}
    assert ds["x"].sel(drift=0.0, sigma=1.0, replicate=1).values.tolist() == \
        execute(list(spec.tasks())[4])["series"]["x"]
    # the last recorded time is the walk's end
    np.testing.assert_array_equal(ds["x"].isel(t=-1).values, ds["x_final"].values)

    on_disk = pd.read_parquet(result.table_path)
    pd.testing.assert_frame_equal(on_disk, table)
    prov = json.loads(pq.read_schema(result.table_path).metadata[b"schelling_provenance"])
    assert prov["sweep_seed"] == 2012 and prov["sweep_file_text"] == RANDOM_WALK
    assert prov["schelling_version"] == prov["task_versions"][0]
    assert json.loads(result.provenance_path.read_text()) == prov
    back = load(result.dataset_path)
    assert read_provenance(back)["seed"] == 2012
    np.testing.assert_array_equal(back["x"].values, ds["x"].values)


def test_csv_and_failures_keep_their_rows(write, tmp_path, FAILING):
    out = tmp_path / "out"
    run(load_spec(write(FAILING)), out, workers=1, progress=False)
    result = collect(out, format="csv")
    table = pd.read_csv(result.table_path)
    assert len(table) == 8
    failed = table[table["status"] == "failed"]
    assert failed["x"].tolist() == [3.0, 3.0]
    assert failed["y"].isna().all()
    assert failed["error"].str.contains("told to fail").all()
    assert table.loc[table["status"] == "done", "y"].tolist() == [2, 2, 4, 4, 8, 8]
    ds = result.dataset
    assert ds["status"].sel(x=3.0).values.tolist() == ["failed", "failed"]
    assert np.isnan(ds["y"].sel(x=3.0).values).all()


def test_partial_sweep_collects_what_is_there(write, tmp_path, RANDOM_WALK):
    out = tmp_path / "out"
    run(load_spec(write(RANDOM_WALK)), out, workers=1, progress=False, limit=4)
    result = collect(out)
    assert (len(result.table), result.done, result.total) == (4, 4, 18)
    assert "not finished" in result.summary()
    assert int((result.dataset["status"] == "not run").sum()) == 14


def test_series_on_different_time_grids_are_kept_padded(tmp_path):
    from schelling.sweep import SweepSpec

    # walks of 5 and 10 steps record t = 0..5 and 0..10: no common grid was asked for
    spec = SweepSpec.from_dict({"sweep": {"kind": "test.random_walk", "seed": 4,
                                          "record": "series"},
                                "grid": {"n_steps": [5, 10]}})
    run(spec, tmp_path / "out", workers=1, progress=False)
    ds = collect(tmp_path / "out").dataset
    assert dict(ds["x"].sizes) == {"n_steps": 2, "replicate": 1, "sample": 11}
    t = ds["t"].sel(replicate=0).values
    np.testing.assert_array_equal(t[0, :6], np.arange(6.0))
    assert np.isnan(t[0, 6:]).all() and np.isnan(ds["x"].values[0, 0, 6:]).all()
    np.testing.assert_array_equal(t[1], np.arange(11.0))
    assert ds["x"].values[1, 0, -1] == ds["x_final"].values[1, 0]
    # the walk's own output n_steps is not mixed up with the swept parameter n_steps
    assert ds["n_steps_result"].values[:, 0].tolist() == [5, 10]
