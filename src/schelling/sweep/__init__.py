"""Parameter sweeps: a grid of parameters x replicates, run anywhere, resumable, nothing lost.

>>> from schelling import sweep
>>> spec = sweep.load_spec("examples/sweep_meanfield.toml")      # doctest: +SKIP
>>> sweep.run(spec, "out/mf", workers=2)                        # doctest: +SKIP
>>> table = sweep.collect("out/mf").table                       # doctest: +SKIP

- :mod:`.spec`: the sweep file (TOML) or options -> a validated :class:`SweepSpec`.
- :mod:`.tasks`: the registry of task kinds (``schelling sweep kinds``).
- :mod:`.store`: the sweep folder, one atomic file per finished task; resuming.
- :mod:`.runners`: in-process, local processes, or Dask (:func:`run`, :func:`status`).
- :mod:`.collection`: the tidy table (Parquet/CSV) and the Dataset (netCDF), with provenance.
"""

from .._lazy import lazy_exports

#: Where each public name lives, imported on first use (PEP 562): a worker, or a command line
#: that only states a sweep's limits, does not load what it does not use (``collect`` needs
#: pandas and xarray).
_LAZY: dict[str, str] = {
    "SweepStatus": ".runners", "run": ".runners", "status": ".runners",
    "SweepSpec": ".spec", "load_spec": ".spec", "parse_toml": ".spec", "task_id": ".spec",
    "SweepStore": ".store",
    "Param": ".tasks", "TaskKind": ".tasks", "execute": ".tasks", "get_kind": ".tasks",
    "kinds": ".tasks", "register_kind": ".tasks",
    "Collection": ".collection", "collect": ".collection", "load_table": ".collection",
}

__all__ = [
    "Collection",
    "Param",
    "SweepSpec",
    "SweepStatus",
    "SweepStore",
    "TaskKind",
    "collect",
    "execute",
    "get_kind",
    "kinds",
    "load_spec",
    "load_table",
    "parse_toml",
    "register_kind",
    "run",
    "status",
    "task_id",
]


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
