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

from typing import Any

from .runners import SweepStatus, run, status
from .spec import SweepSpec, load_spec, parse_toml, task_id
from .store import SweepStore
from .tasks import Param, TaskKind, execute, get_kind, kinds, register_kind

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


def __getattr__(name: str) -> Any:
    # collect needs pandas and xarray: imported on first use, so that workers start light
    if name in ("Collection", "collect", "load_table"):
        import importlib

        module = importlib.import_module(f"{__name__}.collection")
        value = getattr(module, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
