"""What the figure modules share: the settings presets and checks of
:mod:`schelling.studies._base`, and :class:`Task` lists run in parallel by the one sweep runner.

Parallel work is split into :class:`Task` objects, each with its own seed derived from the
figure's seed and the task's identity (:func:`schelling.seeds.task_seed`), never from the
order in which tasks run; so the numbers do not depend on ``workers``. They run on the pools
of the sweep runner (:func:`schelling.sweep.runners.map_calls`): local processes, or a Dask
cluster with ``scheduler=``.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import SchellingError
from ..progress import bar
from ..studies._base import (
    check_grid,
    check_positive,
    figure_attrs,
    matches,
    preset_name,
    resolve_settings,
    seed_for,
    settings_key,
)
from ..validation import check_workers

__all__ = ["Task", "check_grid", "check_positive", "default_workers", "figure_attrs",
           "first_crossing", "matches", "preset_name", "resolve_settings", "run_tasks",
           "seed_for", "settings_key"]


# ----------------------------------------------------------------------------------------
# tasks
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Task:
    """One unit of work: ``func(**kwargs)``; ``func`` must be a module-level function
    (it may run in another process). ``cost`` orders the submission (largest first)."""

    key: Any
    func: Callable[..., Any]
    kwargs: dict[str, Any] = field(default_factory=dict)
    cost: float = 1.0


def default_workers() -> int:
    return max(1, os.cpu_count() or 1)


def run_tasks(tasks: Sequence[Task], *, workers: int | None = None, progress: bool | None = None,
              desc: str = "tasks", scheduler: str | None = None) -> dict[Any, Any]:
    """Run ``tasks`` (in ``workers`` processes; 1 = here, in order; or on the Dask cluster
    ``scheduler``) and return {key: result}.

    Results do not depend on ``workers`` or the backend: every task carries its own seed.
    """
    from ..sweep.runners import current_scheduler, map_calls

    if scheduler is None and workers is None:
        scheduler = current_scheduler()
    if workers is None:
        workers = default_workers()
    if isinstance(workers, bool) or not isinstance(workers, int | np.integer) or workers < 1:
        raise SchellingError(f"workers must be a positive integer; got workers={workers!r}")
    check_workers(int(workers))
    keys = [t.key for t in tasks]
    if len(set(keys)) != len(keys):
        raise SchellingError("task keys must be distinct")
    order = sorted(tasks, key=lambda t: -t.cost)
    total = float(sum(t.cost for t in tasks))
    out: dict[Any, Any] = {}
    with bar(total=total, desc=desc, enabled=progress, unit="cost") as pbar:
        if scheduler is None and (workers == 1 or len(tasks) <= 1):
            for t in order:
                out[t.key] = t.func(**t.kwargs)
                pbar.update(t.cost)
            return out
        calls = [{"_func": t.func, "_kwargs": t.kwargs} for t in order]
        n = min(int(workers), len(tasks)) if scheduler in (None, "local") else None
        modules = sorted({t.func.__module__ for t in order})
        for i, result in map_calls(_call, calls, workers=n, scheduler=scheduler,
                                   preload=modules):
            out[order[i].key] = result
            pbar.update(order[i].cost)
    return out


def _call(_func: Callable[..., Any], _kwargs: dict[str, Any]) -> Any:
    return _func(**_kwargs)


def first_crossing(x: np.ndarray, y: np.ndarray, level: float) -> float:
    """The first x at which y falls from >= level to < level (linear interpolation); NaN if
    it never does. Used to place a jamming transition on a grid of rho."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    for i in range(1, len(x)):
        if y[i - 1] >= level > y[i]:
            return float(x[i - 1] + (y[i - 1] - level) * (x[i] - x[i - 1]) / (y[i - 1] - y[i]))
    return float("nan")
