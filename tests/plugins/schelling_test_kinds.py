"""Sweep task kinds for the tests: cheap, seeded through numpy, no model needed.

Importing this module registers ``test.random_walk`` and ``test.fail``. The tests' conftest puts
this folder on the path and names the module in ``$SCHELLING_SWEEP_PLUGINS``, so that every
process of a sweep (worker processes, Dask workers, a CLI in a subprocess) registers them too.
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np

from schelling.errors import SchellingError
from schelling.sweep.tasks import Param, kinds, register_kind


def random_walk(params: dict[str, Any], seed: int | None) -> dict[str, Any]:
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


def fail(params: dict[str, Any], seed: int | None) -> dict[str, Any]:
    """Returns y = 2 x; raises RuntimeError when x == fail_at, or with ``crash = true`` kills
    its own process there (to test how failures and dying workers are handled)."""
    x = params["x"]
    if x == params["fail_at"]:
        if params["crash"]:
            os._exit(3)
        raise RuntimeError(f"test.fail was told to fail at x={x}")
    return {"scalars": {"y": 2 * x, "u": float(np.random.default_rng(seed).random())}}


if "test.random_walk" not in kinds():
    register_kind(
        "test.random_walk", random_walk, stochastic=True,
        params={"n_steps": Param(int, 100, minimum=1), "drift": Param(float, 0.0),
                "sigma": Param(float, 1.0, minimum=0.0), "sleep": Param(float, 0.0)},
        check=_check_random_walk,
        description="test: a seeded Gaussian random walk (x over t = 0..n_steps)",
    )
    register_kind(
        "test.fail", fail, stochastic=True,
        params={"x": Param(float), "fail_at": Param(float, 0.0), "crash": Param(bool, False)},
        description="test: y = 2x, raising (or with crash = true, dying) for x == fail_at",
    )
