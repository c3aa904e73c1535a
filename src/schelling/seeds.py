"""The one seed contract of the package.

Every stochastic entry point takes ``seed=``: an ``int``, a
:class:`numpy.random.SeedSequence` or ``None``. ``None`` draws fresh entropy and
the seed actually used is recorded, so any result can be rebuilt.

Replicate ``i`` of a batch run with seed ``s`` draws from
``SeedSequence(s, spawn_key=(i,))``, the ``i``-th child of ``SeedSequence(s).spawn``.
It therefore does not depend on how many replicates were run, in which order,
or on how many workers: replicate ``i`` can be rerun alone and gives the same
numbers. Sweeps derive a task's seed from the sweep seed and the task's identity
(its parameters and replicate index) with :func:`task_seed_sequence`.

>>> a = replicate_rng(1, 3).random(2)
>>> b = replicate_rngs(1, replicates=5)[3].random(2)
>>> bool((a == b).all())
True
>>> task_seed(7, {"rho": 0.1}, 0) == task_seed(7, {"rho": 0.1}, 0) != task_seed(7, {"rho": 0.2}, 0)
True
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from typing import Any

import numpy as np

from ._json import numpy_scalar
from .errors import SchellingError

SeedLike = int | np.random.SeedSequence | None


def resolve_seed(seed: SeedLike) -> int:
    """Return the integer seed actually used for ``seed`` (drawing one for ``None``)."""
    if seed is None:
        return int(np.random.SeedSequence().entropy)
    if isinstance(seed, np.random.SeedSequence):
        if seed.spawn_key:
            raise SchellingError(
                "pass an integer seed or a root SeedSequence (one with an empty spawn_key)"
            )
        return int(seed.entropy)
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise SchellingError(f"seed must be a non-negative integer or None; got {seed!r}")
    if seed < 0:
        raise SchellingError(f"seed must be a non-negative integer; got {seed}")
    return int(seed)


def replicate_seed_sequence(seed: int, replicate: int) -> np.random.SeedSequence:
    """The seed sequence of replicate ``replicate`` of a batch run with ``seed``."""
    return np.random.SeedSequence(seed, spawn_key=(int(replicate),))


def replicate_rng(seed: int, replicate: int) -> np.random.Generator:
    """The generator of replicate ``replicate`` (PCG64, same stream on any machine)."""
    return np.random.Generator(np.random.PCG64(replicate_seed_sequence(seed, replicate)))


def replicate_rngs(seed: int, replicates: int, start: int = 0) -> list[np.random.Generator]:
    """Generators of replicates ``start .. start + replicates - 1``."""
    return [replicate_rng(seed, start + i) for i in range(replicates)]


def _canonical(params: Mapping[str, Any]) -> str:
    return json.dumps(dict(params), sort_keys=True, default=numpy_scalar, separators=(",", ":"))


def task_key(params: Mapping[str, Any]) -> tuple[int, ...]:
    """A spawn key derived from a parameter point's identity (not its position in a grid)."""
    digest = hashlib.sha256(_canonical(params).encode()).digest()
    return tuple(int.from_bytes(digest[i : i + 4], "little") for i in range(0, 16, 4))


def task_seed_sequence(
    seed: int, params: Mapping[str, Any], replicate: int
) -> np.random.SeedSequence:
    """The seed sequence of one sweep task: sweep seed x parameter point x replicate."""
    return np.random.SeedSequence(seed, spawn_key=(*task_key(params), int(replicate)))


def task_seed(seed: int, params: Mapping[str, Any], replicate: int) -> int:
    """An integer seed for one sweep task, to hand to a ``simulate(..., seed=)`` call."""
    state = task_seed_sequence(seed, params, replicate).generate_state(2, np.uint64)
    return int(state[0] >> np.uint64(1))
