"""The registry of task kinds a sweep can run, and the code that runs one task.

A *task kind* is a name (``"wellmixed.meanfield"``, ``"test.random_walk"``...)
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
"""

from __future__ import annotations

import importlib
import os
import socket
import time
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

import numpy as np

from ..errors import SchellingError

Adapter = Callable[[dict[str, Any], "int | None"], Mapping[str, Any]]


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


#: Default of a parameter that every task must be given.
REQUIRED: Any = _Required()

class Number(float):
    """Marker type of a parameter that may be an integer or a float (kept as given)."""


_TYPE_NAMES = {int: "an integer", float: "a number", str: "a string", bool: "true or false",
               Number: "a number"}


@dataclass(frozen=True)
class Param:
    """One parameter of a task kind: its type and its default (or :data:`REQUIRED`)."""

    type: type = float
    default: Any = REQUIRED
    help: str = ""

    def coerce(self, name: str, value: Any) -> Any:
        """Return ``value`` in the canonical type, so equal values give equal task identities."""
        kind = self.type
        if value is None and self.default is None:
            return None
        if isinstance(value, np.generic):
            value = value.item()
        ok = True
        if kind is bool:
            ok = isinstance(value, bool)
        elif kind is int:
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            ok = isinstance(value, int) and not isinstance(value, bool)
        elif kind is Number:
            ok = isinstance(value, int | float) and not isinstance(value, bool)
        elif kind is float:
            ok = isinstance(value, int | float) and not isinstance(value, bool)
            if ok:
                value = float(value)
        elif kind is str:
            ok = isinstance(value, str)
        if not ok:
            raise SchellingError(f"{name} must be {_TYPE_NAMES.get(kind, kind)}; got {value!r}")
        return value


@dataclass(frozen=True)
class TaskKind:
    """A registered kind of task.

    ``params`` maps each parameter name to its :class:`Param` (``None``: the
    adapter takes any parameters, unchecked). ``check(params)`` (optional)
    raises :class:`SchellingError` for a bad parameter point, cheaply, so that a
    sweep file with a bad value is refused before anything runs.
    """

    name: str
    adapter: Adapter
    stochastic: bool
    params: Mapping[str, Param] | None = None
    check: Callable[[dict[str, Any]], None] | None = None
    description: str = ""
    takes_times: bool = False

    def resolve(self, params: Mapping[str, Any]) -> dict[str, Any]:
        """The parameters with defaults filled in (what the adapter sees)."""
        if self.params is None:
            return dict(params)
        out = {k: p.default for k, p in self.params.items() if p.default is not REQUIRED}
        out.update(params)
        return out


_REGISTRY: dict[str, TaskKind] = {}


def register_kind(
    name: str,
    adapter: Adapter,
    *,
    stochastic: bool,
    params: Mapping[str, Param] | None = None,
    check: Callable[[dict[str, Any]], None] | None = None,
    description: str = "",
    takes_times: bool = False,
    replace: bool = False,
) -> TaskKind:
    """Add a task kind to the registry (``replace=True`` to overwrite one).

    ``takes_times``: the adapter takes a keyword ``times`` (the sweep's time grid,
    or None) and records its series there itself; otherwise its series are put on
    the grid by linear interpolation.
    """
    if name in _REGISTRY and not replace:
        raise SchellingError(f"task kind {name!r} is already registered")
    kind = TaskKind(name=name, adapter=adapter, stochastic=stochastic,
                    params=dict(params) if params is not None else None,
                    check=check, description=description, takes_times=takes_times)
    _REGISTRY[name] = kind
    return kind


def kinds() -> dict[str, TaskKind]:
    """All registered task kinds, by name."""
    return dict(_REGISTRY)


def get_kind(name: str) -> TaskKind:
    """The task kind called ``name`` (or a ``"module:function"`` adapter)."""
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


# ---------------------------------------------------------------------------------------
# Built-in test kinds: cheap, seeded through numpy, no model needed
# ---------------------------------------------------------------------------------------


def _random_walk(params: dict[str, Any], seed: int | None) -> dict[str, Any]:
    """A Gaussian random walk x_{k+1} = x_k + drift + sigma * xi_k, seeded through numpy."""
    rng = np.random.default_rng(seed)
    n = params["n_steps"]
    steps = params["drift"] + params["sigma"] * rng.standard_normal(n)
    x = np.concatenate([[0.0], np.cumsum(steps)])
    if params["sleep"] > 0:
        time.sleep(params["sleep"])
    return {
        "scalars": {"x_final": float(x[-1]), "x_max": float(x.max()), "n_steps": n},
        "series": {"t": np.arange(n + 1, dtype=float), "x": x},
    }


def _check_random_walk(params: dict[str, Any]) -> None:
    if params["n_steps"] < 1:
        raise SchellingError(f"n_steps must be at least 1; got n_steps={params['n_steps']}")
    if params["sigma"] < 0:
        raise SchellingError(f"sigma must be non-negative; got sigma={params['sigma']}")


def _fail(params: dict[str, Any], seed: int | None) -> dict[str, Any]:
    """Returns y = 2 x; raises RuntimeError when x == fail_at, or with ``crash = true`` kills
    its own process there (to test how failures and dying workers are handled)."""
    x = params["x"]
    if x == params["fail_at"]:
        if params["crash"]:
            os._exit(3)
        raise RuntimeError(f"test.fail was told to fail at x={x}")
    return {"scalars": {"y": 2 * x, "u": float(np.random.default_rng(seed).random())}}


register_kind(
    "test.random_walk", _random_walk, stochastic=True,
    params={"n_steps": Param(int, 100), "drift": Param(float, 0.0),
            "sigma": Param(float, 1.0), "sleep": Param(float, 0.0)},
    check=_check_random_walk,
    description="test: a seeded Gaussian random walk (x over t = 0..n_steps)",
)

register_kind(
    "test.fail", _fail, stochastic=True,
    params={"x": Param(float), "fail_at": Param(float, 0.0), "crash": Param(bool, False)},
    description="test: y = 2x, raising (or with crash = true, dying) for x == fail_at",
)


from . import adapters as _adapters  # noqa: E402  (registers the model kinds)

del _adapters
