"""The registry of task kinds a sweep can run, and the code that runs one task.

A *task kind* is a name (``"wellmixed.meanfield"``, ``"ring.simulate"``...)
bound to an adapter ``f(params, seed) -> dict`` and a declaration of the
parameters it takes. The adapter returns ``{"scalars": {...}, "series": {...}}``:
``scalars`` maps names to numbers or strings (one value per task: a row of the
tidy table), ``series`` (optional) maps names to 1-D arrays on the time grid
``series["t"]``. Deterministic kinds (mean-field integrations) get ``seed=None``.

The model adapters import their model lazily, inside the adapter, so that the
registry can be imported (and a sweep file validated) without loading numba
kernels, and so that a model not yet installed only fails the tasks that use it.

A kind written ``"package.module:function"`` names a user's own adapter, imported
on first use (in every worker): it takes any parameters.

A kind registered elsewhere (the studies register theirs when :mod:`schelling.studies` is
imported) records the module that registered it, and each task carries that module's name, so
that a worker process imports it before running the task. The environment variable
``SCHELLING_SWEEP_PLUGINS`` (module names, comma-separated) names further modules to import for
their kinds, in every process, the first time an unknown kind is asked for.
"""

from __future__ import annotations

import importlib
import os
import socket
import sys
import time
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

import numpy as np

from ..errors import SchellingError
from ..params import REQUIRED, Number, Parameter, Parameters

__all__ = ["REQUIRED", "Number", "Param", "TaskKind", "execute", "get_kind", "kinds",
           "register_kind"]

Adapter = Callable[[dict[str, Any], "int | None"], Mapping[str, Any]]


Declared = Parameters | Callable[[], Parameters]


def Param(type: type = float, default: Any = REQUIRED, help: str = "", **bounds: Any
          ) -> Parameter:
    """A parameter of a user's own task kind, declared in place (``Param(int, 100)``); it is
    named by the key it is registered under. The package's own kinds take their parameters'
    declarations from the models (:mod:`schelling.wellmixed.params`, ...)."""
    return Parameter("", type, default, help, **bounds)


def _declared(params: Mapping[str, Parameter] | Parameters) -> Parameters:
    if isinstance(params, Parameters):
        return params
    return Parameters(*(p.replace(name=k) for k, p in params.items()))


@dataclass(frozen=True)
class TaskKind:
    """A registered kind of task.

    ``declared`` holds the declarations of the parameters it takes (:class:`Parameters`, or a
    function returning them, read whenever they are needed: a changed declaration shows at
    once), ``None`` for an adapter that takes any parameters, unchecked. Every point of a
    sweep is checked against the declared types, ranges and choices, then by ``check(params)``
    (optional), which raises :class:`SchellingError` for what only the model knows, cheaply,
    so that a sweep file with a bad value is refused before anything runs.
    """

    name: str
    adapter: Adapter
    stochastic: bool
    declared: Declared | None = None
    check: Callable[[dict[str, Any]], None] | None = None
    description: str = ""
    takes_times: bool = False
    #: The module that registered the kind (a worker imports it to find the kind).
    module: str = ""
    #: Modules the adapter imports (its model): local worker processes start with them.
    preload: tuple[str, ...] = ()

    @property
    def params(self) -> Parameters | None:
        """The declared parameters (None: any, unchecked)."""
        d = self.declared
        return d() if callable(d) else d

    def resolve(self, params: Mapping[str, Any]) -> dict[str, Any]:
        """The parameters with defaults filled in (what the adapter sees)."""
        declared = self.params
        if declared is None:
            return dict(params)
        return {**declared.defaults(), **params}

    def validate(self, params: Mapping[str, Any]) -> None:
        """Check one point: its values against their declarations, then the kind's own
        check on the resolved point."""
        declared = self.params
        if declared is not None:
            declared.check(params, what=f"kind {self.name!r}")
        if self.check is not None:
            self.check(self.resolve(params))


_REGISTRY: dict[str, TaskKind] = {}


def register_kind(
    name: str,
    adapter: Adapter,
    *,
    stochastic: bool,
    params: Mapping[str, Parameter] | Declared | None = None,
    check: Callable[[dict[str, Any]], None] | None = None,
    description: str = "",
    takes_times: bool = False,
    replace: bool = False,
    preload: tuple[str, ...] = (),
) -> TaskKind:
    """Add a task kind to the registry (``replace=True`` to overwrite one).

    ``params``: the declarations (:class:`~schelling.params.Parameters`, a function returning
    them, or a mapping of names to :func:`Param`), or None for any parameters.

    ``takes_times``: the adapter takes a keyword ``times`` (the sweep's time grid,
    or None) and records its series there itself; otherwise its series are put on
    the grid by linear interpolation. ``preload``: modules the adapter imports (its model),
    imported once by the local worker processes' server rather than by every worker.
    """
    if name in _REGISTRY and not replace:
        raise SchellingError(f"task kind {name!r} is already registered")
    declared = params if params is None or callable(params) else _declared(params)
    kind = TaskKind(name=name, adapter=adapter, stochastic=stochastic, declared=declared,
                    check=check, description=description, takes_times=takes_times,
                    module=getattr(adapter, "__module__", "") or "", preload=tuple(preload))
    _REGISTRY[name] = kind
    return kind


#: The environment variable naming modules to import for the task kinds they register.
PLUGINS_VARIABLE = "SCHELLING_SWEEP_PLUGINS"
_plugins_loaded = False


def _load_plugins() -> None:
    """Import the modules named in ``$SCHELLING_SWEEP_PLUGINS`` (once per process)."""
    global _plugins_loaded
    if _plugins_loaded:
        return
    _plugins_loaded = True
    for name in filter(None, (n.strip() for n in os.environ.get(PLUGINS_VARIABLE, "").split(","))):
        try:
            importlib.import_module(name)
        except ImportError as err:
            raise SchellingError(f"{PLUGINS_VARIABLE}: cannot import {name!r} ({err})") from None


def load_kind_module(module: str | None) -> None:
    """Import ``module`` (where a task's kind was registered), unless it is loaded already."""
    if module and module not in sys.modules:
        importlib.import_module(module)


def kinds() -> dict[str, TaskKind]:
    """All registered task kinds, by name."""
    _load_plugins()
    return dict(_REGISTRY)


def get_kind(name: str) -> TaskKind:
    """The task kind called ``name`` (or a ``"module:function"`` adapter)."""
    if name not in _REGISTRY:
        _load_plugins()
    if name in _REGISTRY:
        return _REGISTRY[name]
    if ":" in name:
        module_name, _, func_name = name.partition(":")
        try:
            module = importlib.import_module(module_name)
            func = getattr(module, func_name)
        except (ImportError, AttributeError) as err:
            raise SchellingError(f"kind {name!r}: cannot import {func_name!r} from "
                                 f"{module_name!r} ({err})") from None
        stochastic = bool(getattr(func, "stochastic", True))
        kind = TaskKind(name=name, adapter=func, stochastic=stochastic,
                        description=(func.__doc__ or "").strip().split("\n")[0])
        _REGISTRY[name] = kind
        return kind
    known = ", ".join(sorted(k for k in _REGISTRY if not k.startswith("test.")))
    raise SchellingError(f"unknown kind {name!r}; known kinds: {known} "
                         "(or 'package.module:function' for your own)")


# ---------------------------------------------------------------------------------------
# Running one task (in a worker process, a dask worker, or in-process)
# ---------------------------------------------------------------------------------------


def _scalar(name: str, value: Any) -> float | int | str:
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value.item()
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, int | float | str):
        return value
    if value is None:
        return float("nan")
    raise TypeError(f"scalar {name!r} must be a number or a string; got {type(value).__name__}")


def _normalise(result: Mapping[str, Any], with_series: bool
               ) -> tuple[dict[str, Any], dict[str, list[float]]]:
    if not isinstance(result, Mapping) or "scalars" not in result:
        raise TypeError("an adapter must return a dict with 'scalars' (and optionally 'series')")
    scalars = {str(k): _scalar(str(k), v) for k, v in dict(result["scalars"]).items()}
    series: dict[str, list[float]] = {}
    raw = result.get("series") or {}
    if raw and with_series:
        if "t" not in raw:
            raise TypeError("series must include the time grid 't'")
        t = np.asarray(raw["t"], dtype=float)
        if t.ndim != 1:
            raise TypeError("series 't' must be 1-D")
        for k, v in raw.items():
            arr = np.asarray(v, dtype=float)
            if arr.shape != t.shape:
                raise TypeError(f"series {k!r} has shape {arr.shape}; the time grid has {t.shape}")
            series[str(k)] = arr.tolist()
    return scalars, series


def resample(series: Mapping[str, Any], times: np.ndarray) -> dict[str, list[float]]:
    """Put a series onto the sweep's time grid: linear interpolation, NaN outside its range."""
    t = np.asarray(series["t"], dtype=float)
    out: dict[str, list[float]] = {"t": [float(v) for v in times]}
    for k, v in series.items():
        if k == "t":
            continue
        y = np.asarray(v, dtype=float)
        if len(t) == len(times) and np.array_equal(t, times):
            out[k] = y.tolist()
        elif len(t) == 0:
            out[k] = [float("nan")] * len(times)
        else:
            out[k] = np.interp(times, t, y, left=np.nan, right=np.nan).tolist()
    return out


def execute(task: Mapping[str, Any]) -> dict[str, Any]:
    """Run one task and return its record; never raises for a failure of the task itself.

    ``task`` holds ``kind``, ``params``, ``seed``, ``task_id``, ``replicate``,
    ``record`` ("final" or "series") and ``times`` (a list, or None). The record
    holds the result (or the error text and traceback) and the timing.
    """
    from .. import __version__

    started = datetime.now(UTC).isoformat(timespec="milliseconds")
    t0 = time.perf_counter()
    record: dict[str, Any] = {
        "task_id": task["task_id"],
        "kind": task["kind"],
        "params": dict(task["params"]),
        "replicate": task["replicate"],
        "seed": task["seed"],
        "schelling_version": __version__,
        "started": started,
        "host": socket.gethostname(),
        "pid": os.getpid(),
    }
    try:
        if task["kind"] not in _REGISTRY:
            load_kind_module(task.get("module"))
        kind = get_kind(task["kind"])
        params = kind.resolve(task["params"])
        want_series = task.get("record", "final") == "series"
        if kind.takes_times:
            times = task.get("times") if want_series else None
            result = kind.adapter(params, task["seed"], times=times)
        else:
            result = kind.adapter(params, task["seed"])
        scalars, series = _normalise(result, want_series)
        if want_series:
            if not series:
                raise TypeError(f"kind {task['kind']!r} records no time series; "
                                "use record = \"final\"")
            if task.get("times") is not None:
                series = resample(series, np.asarray(task["times"], dtype=float))
    except Exception as err:  # a failing task is recorded, the sweep goes on
        record.update(status="failed", error=f"{type(err).__name__}: {err}",
                      traceback=traceback.format_exc(limit=20))
    else:
        record.update(status="done", scalars=scalars, series=series)
    record["elapsed"] = time.perf_counter() - t0
    return record


def execute_batch(tasks: list[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Run several tasks one after another (tiny tasks travel in batches)."""
    return [execute(task) for task in tasks]


from . import adapters as _adapters  # noqa: E402  (registers the model kinds)

del _adapters
