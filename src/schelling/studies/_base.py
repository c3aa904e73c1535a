"""What the studies and figures share: settings presets, the settings stamp that lets a run
resume, deterministic per-task seeds and checks of a study's settings.

A study's (or figure's) settings are a frozen dataclass with two presets, ``FULL`` (the paper's
sizes, as far as the machine allows) and ``QUICK`` (coarser grids and fewer runs).
``compute(..., **overrides)`` replaces single fields, so a test can run any study at tiny sizes.
Each task's seed is derived from the study's seed and the task's identity
(:func:`schelling.seeds.task_seed`), never from the order in which tasks run; so the numbers do
not depend on ``workers``.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping, Sequence
from typing import Any, TypeVar

import numpy as np
import xarray as xr

from .._json import jsonable as _jsonable
from ..errors import SchellingError
from ..results import provenance, read_provenance
from ..seeds import task_seed

S = TypeVar("S")


# ----------------------------------------------------------------------------------------
# settings
# ----------------------------------------------------------------------------------------
def resolve_settings(name: str, preset: S, settings: S | None, overrides: Mapping[str, Any]) -> S:
    """``settings`` (default: ``preset``) with the fields in ``overrides`` replaced."""
    base = preset if settings is None else settings
    known = {f.name for f in dataclasses.fields(base)}  # type: ignore[arg-type]
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise SchellingError(
            f"unknown setting(s) {', '.join(unknown)} for {name}; known: {', '.join(sorted(known))}"
        )
    clean = {k: tuple(v) if isinstance(v, list | np.ndarray) else v for k, v in overrides.items()}
    return dataclasses.replace(base, **clean)  # type: ignore[type-var]


def settings_key(settings: Any) -> str:
    """A canonical JSON text of a settings dataclass (what a resumed run must match)."""
    return json.dumps(_jsonable(dataclasses.asdict(settings)), sort_keys=True)


def preset_name(settings: Any, full: Any, quick: Any) -> str:
    if settings == full:
        return "full"
    if settings == quick:
        return "quick"
    return "custom"


def figure_attrs(figure: str, settings: Any, seed: int | None, preset: str, engine: str,
                 **extra: Any) -> dict[str, Any]:
    """Provenance of a figure's data: the settings, the seed, the preset and what was used."""
    return provenance(model=f"figures.{figure}", parameters=dataclasses.asdict(settings),
                      seed=seed, engine=engine, figure=figure, preset=preset,
                      settings_key=settings_key(settings), **extra)


def matches(ds: xr.Dataset, figure: str, settings: Any, seed: int | None) -> bool:
    """Was ``ds`` computed for ``figure`` with exactly these settings and this seed?"""
    attrs = ds.attrs
    if attrs.get("figure") != figure or attrs.get("settings_key") != settings_key(settings):
        return False
    stored = read_provenance(ds).get("seed")
    return stored == (None if seed is None else int(seed))


def seed_for(seed: int, figure: str, kind: str, **params: Any) -> int:
    """The seed of one task of a figure: figure seed x task identity (not its position)."""
    clean = {k: (round(float(v), 12) if isinstance(v, float | np.floating) else v)
             for k, v in params.items()}
    return task_seed(seed, {"figure": figure, "kind": kind, **clean}, 0)


def check_positive(name: str, value: Any, *, integer: bool = False) -> None:
    ok = isinstance(value, int | np.integer) if integer else isinstance(
        value, int | float | np.integer | np.floating)
    if isinstance(value, bool) or not ok or not value > 0:
        kind = "a positive integer" if integer else "a positive number"
        raise SchellingError(f"{name} must be {kind}; got {name}={value!r}")


def check_grid(name: str, values: Sequence[float], low: float = 0.0, high: float = 1.0) -> None:
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1 or arr.size == 0 or not np.all((arr > low) & (arr < high)):
        raise SchellingError(f"{name} must be a non-empty list of numbers in ({low}, {high}); "
                             f"got {values!r}")
    if np.any(np.diff(arr) <= 0):
        raise SchellingError(f"{name} must be increasing; got {values!r}")
