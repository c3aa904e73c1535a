"""Gather a sweep folder into one tidy table and one xarray Dataset, with provenance.

- The table (:mod:`pandas`, written as Parquet or CSV): one row per parameter
  point and replicate, in grid order; the swept parameters as columns, then
  ``replicate``, ``seed``, ``status``, the task's scalars, ``error``, ``elapsed``
  (seconds in the worker) and ``task_id``. Failed tasks keep their row, with their
  error; tasks not run yet have none. An output named like a swept parameter or one
  of these columns gets the suffix ``_result``.
- The Dataset (netCDF): dims = the swept parameters (one per grid axis, its
  values as the coordinate), ``replicate`` and, for recorded series, ``t``. It
  holds every scalar and every series; NaN where a task failed or has not run.
  Series on different time grids (no ``times`` in the sweep) go along a dim
  ``sample`` with ``t`` as a variable, NaN-padded. Its attrs are
  :func:`schelling.results.provenance`.
- ``provenance.json`` beside them: package version(s), the sweep (canonical and
  the sweep file's text), the sweep seed and the rule giving each task's seed.
"""

from __future__ import annotations

import io
import json
import os
import platform
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from ..errors import SchellingError
from ..results import provenance as result_provenance
from ..results import save as save_netcdf
from .store import SweepStore, atomic_write_bytes, atomic_write_text

FORMATS = ("parquet", "csv")
RESERVED = ("replicate", "seed", "status", "error", "elapsed", "task_id", "sample")


@dataclass
class Collection:
    """What :func:`collect` produced: the table, the Dataset, the provenance and their paths."""

    table: pd.DataFrame
    dataset: xr.Dataset
    provenance: dict[str, Any]
    table_path: Path
    dataset_path: Path
    provenance_path: Path
    total: int
    done: int
    failed: int

    def summary(self) -> str:
        left = self.total - self.done - self.failed
        lines = [f"{len(self.table)} rows ({self.done} done, {self.failed} failed, {left} not run) "
                 f"-> {self.table_path}",
                 f"dataset {dict(self.dataset.sizes)} -> {self.dataset_path}",
                 f"provenance -> {self.provenance_path}"]
        if left:
            lines.append(f"note: the sweep is not finished ({left} tasks left): rerun "
                         "`schelling sweep run` to complete it")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        return {"table": str(self.table_path), "dataset": str(self.dataset_path),
                "provenance": str(self.provenance_path), "rows": len(self.table),
                "columns": list(self.table.columns), "dims": dict(self.dataset.sizes),
                "total": self.total, "done": self.done, "failed": self.failed}

    def _repr_html_(self) -> str:  # a notebook shows it so
        from ..display import collection_html
        return collection_html(self)


def _versions() -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    from .. import __version__

    try:  # an optional dependency (the dask extra)
        dask = version("dask")
    except PackageNotFoundError:
        dask = "not installed"
    return {"schelling": __version__, "python": platform.python_version(),
            "numpy": np.__version__, "pandas": pd.__version__, "xarray": xr.__version__,
            "dask": dask}


def _task_table(rows: list[dict[str, Any]], axes: list[str], spec: Any) -> pd.DataFrame:
    """One row per task of :func:`build`, with the columns even when no task has run."""
    table = pd.DataFrame(rows)
    if table.empty:
        table = pd.DataFrame(columns=[*axes, "replicate", "seed", "status", "error",
                                      "elapsed", "task_id"])
    if not spec.stochastic:
        table = table.drop(columns=["seed"])
    else:
        table["seed"] = table["seed"].astype("uint64")
    return table


def _provenance(meta: dict[str, Any], spec: Any, versions: set[str], n_done: int,
                n_failed: int) -> tuple[dict[str, Any], dict[str, Any]]:
    """The provenance record and the Dataset's attrs of :func:`build`."""
    prov = {
        "schelling_version": _versions()["schelling"],
        "task_versions": sorted(versions),
        "versions": _versions(),
        "collected": datetime.now(UTC).isoformat(timespec="seconds"),
        "sweep": meta["spec"],
        "sweep_file": meta.get("source_path"),
        "sweep_file_text": meta.get("source"),
        "created": meta.get("created"),
        "sweep_seed": spec.seed,
        "seed_rule": meta.get("seed_rule"),
        "total": spec.n_tasks, "done": n_done, "failed": n_failed,
    }
    attrs = result_provenance(
        model=spec.kind, parameters=spec.fixed, seed=spec.seed if spec.stochastic else None,
        engine="sweep", grid=spec.grid, replicates=spec.replicates,
        seed_rule=meta.get("seed_rule", ""), sweep=meta["spec"],
        sweep_file_text=meta.get("source") or "", tasks_done=n_done, tasks_failed=n_failed,
        tasks_total=spec.n_tasks,
    )
    return prov, attrs


def build(directory: str | os.PathLike[str]) -> tuple[pd.DataFrame, xr.Dataset, dict[str, Any]]:
    """Read a sweep folder into (table, Dataset, provenance) without writing anything."""
    store = SweepStore(directory)
    meta = store.read_meta()
    spec = store.read_spec()
    axes = list(spec.grid)
    shape = (*(len(v) for v in spec.grid.values()), spec.replicates)
    rows: list[dict[str, Any]] = []
    scalar_arrays: dict[str, np.ndarray] = {}
    recorded: list[tuple[tuple[int, ...], dict[str, list[float]]]] = []
    times: np.ndarray | None = None
    common = True  # do all series share one time grid?
    versions: set[str] = set()
    status = np.full(shape, "not run", dtype=object)
    string_arrays: dict[str, np.ndarray] = {}
    n_done = n_failed = 0
    # an output named like a parameter or a column of the table gets the suffix _result
    reserved = {*axes, *RESERVED}
    for task, rec in store.records(spec):
        if rec is None:
            continue
        point = np.unravel_index(task["point"], shape[:-1]) if axes else ()
        where = (*point, task["replicate"])
        row: dict[str, Any] = {k: task["params"][k] for k in axes}
        row.update(replicate=task["replicate"], seed=task["seed"], status=rec["status"])
        versions.add(str(rec.get("schelling_version", "?")))
        status[where] = rec["status"]
        if rec["status"] == "done":
            n_done += 1
            for name, value in rec["scalars"].items():
                name = f"{name}_result" if name in reserved else name
                row[name] = value
                if isinstance(value, int | float):
                    if name not in scalar_arrays:
                        scalar_arrays[name] = np.full(shape, np.nan)
                    scalar_arrays[name][where] = value
                else:
                    if name not in string_arrays:
                        string_arrays[name] = np.full(shape, "", dtype=object)
                    string_arrays[name][where] = value
            series = rec.get("series") or {}
            if series:
                series = {(f"{k}_result" if k in reserved else k): v
                          for k, v in series.items()}
                t = np.asarray(series["t"], dtype=float)
                if times is None:
                    times = t
                elif common and (len(t) != len(times) or not np.array_equal(t, times)):
                    common = False
                recorded.append((where, series))
        else:
            n_failed += 1
        row["error"] = rec.get("error", "")
        row["elapsed"] = rec.get("elapsed", np.nan)
        row["task_id"] = task["task_id"]
        rows.append(row)

    table = _task_table(rows, axes, spec)

    dims = [*axes, "replicate"]
    coords: dict[str, Any] = {k: np.asarray(v) for k, v in spec.grid.items()}
    coords["replicate"] = np.arange(spec.replicates)
    data_vars: dict[str, Any] = {k: (dims, v) for k, v in scalar_arrays.items()}
    if recorded:
        data_vars.update(_series_variables(recorded, shape, dims, common))
        if common:
            coords["t"] = times
    for k, v in string_arrays.items():
        data_vars[k] = (dims, v.astype(str))
    data_vars["status"] = (dims, status.astype(str))

    prov, attrs = _provenance(meta, spec, versions, n_done, n_failed)
    ds = xr.Dataset(data_vars, coords=coords, attrs=attrs)
    return table, ds, prov


def _series_variables(recorded: list[tuple[tuple[int, ...], dict[str, list[float]]]],
                      shape: tuple[int, ...], dims: list[str], common: bool) -> dict[str, Any]:
    """The series as variables: over ``t`` when every task used one time grid, else over
    ``sample`` with ``t`` itself a variable (NaN-padded where a series is shorter)."""
    n = max(len(series["t"]) for _, series in recorded)
    names = [k for k in recorded[0][1] if k != "t"] if common else \
        list(dict.fromkeys(k for _, series in recorded for k in series))
    arrays = {k: np.full((*shape, n), np.nan) for k in names}
    for where, series in recorded:
        for k, values in series.items():
            if k in arrays:
                arrays[k][(*where, slice(0, len(values)))] = values
    tdim = "t" if common else "sample"
    out: dict[str, Any] = {}
    for k, v in arrays.items():
        if common and k == "t":
            continue
        out[k] = ((*dims, tdim), v)
    return out


def collect(directory: str | os.PathLike[str], *, format: str = "parquet") -> Collection:
    """Write ``DIR/results/table.{parquet,csv}``, ``dataset.nc`` and ``provenance.json``."""
    if format not in FORMATS:
        raise SchellingError(f"format must be one of {', '.join(FORMATS)}; got {format!r}")
    table, ds, prov = build(directory)
    out = Path(directory) / "results"
    out.mkdir(exist_ok=True)
    table_path = out / f"table.{format}"
    if format == "parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        arrow = pa.Table.from_pandas(table, preserve_index=False)
        meta = dict(arrow.schema.metadata or {})
        meta[b"schelling_provenance"] = json.dumps(prov).encode()
        arrow = arrow.replace_schema_metadata(meta)
        buf = io.BytesIO()
        pq.write_table(arrow, buf)
        atomic_write_bytes(table_path, buf.getvalue())
    else:
        atomic_write_text(table_path, table.to_csv(index=False))
    dataset_path = save_netcdf(ds, out / "dataset.nc")
    prov_path = out / "provenance.json"
    atomic_write_text(prov_path, json.dumps(prov, indent=2))
    return Collection(table=table, dataset=ds, provenance=prov, table_path=table_path,
                      dataset_path=dataset_path, provenance_path=prov_path,
                      total=prov["total"], done=prov["done"], failed=prov["failed"])


def load_table(directory: str | os.PathLike[str]) -> pd.DataFrame:
    """The tidy table of a sweep folder, read straight from its task files."""
    return build(directory)[0]
