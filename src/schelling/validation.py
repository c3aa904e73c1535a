"""Validation shared by every model: parameters checked once, with actionable messages.

Besides the ranges of single parameters, this module refuses, up front, the sizes that would
not fit in memory or finish in any sensible time: each entry point estimates what it is about
to allocate (:func:`check_memory`) and how many steps it is about to take
(:func:`check_steps`) before it starts, so a K of a million or an L of 10^8 is a one-line
error and never a ``MemoryError``, a swapping machine or a hang.
"""

from __future__ import annotations

import math
import os
from typing import Any

from .errors import SchellingError

#: Share of the memory available now that one computation may plan to use.
MEMORY_FRACTION = 0.8
#: Most elementary steps one call may take (about a day of one core at 1e8 steps a second).
MAX_STEPS = 1e13
#: Longest time a mean-field integration may be asked to reach (the slowest escape from the
#: jammed state near rho_c takes ~1e7; the integrators stop by themselves once settled).
MAX_TIME = 1e10
#: Most worker processes per core.
MAX_WORKERS_PER_CORE = 16


def check_rho(rho: Any) -> float:
    """Validate a vacancy density: a number strictly between 0 and 1."""
    try:
        value = float(rho)
    except (TypeError, ValueError):
        raise SchellingError(f"rho must be a number between 0 and 1; got {rho!r}") from None
    if not 0.0 < value < 1.0:
        raise SchellingError(
            f"rho (the vacancy density) must lie strictly between 0 and 1; got rho={rho}"
        )
    return value


def available_memory() -> int:
    """Bytes of memory available to a new computation (MemAvailable on Linux)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):  # pragma: no cover - not Linux
        pass
    try:  # pragma: no cover - not Linux
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover
        return 8 * 2**30


def _bytes(n: float) -> str:
    for unit, size in (("TB", 2**40), ("GB", 2**30), ("MB", 2**20), ("kB", 2**10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} bytes"


def check_memory(nbytes: float, what: str, hint: str = "") -> None:
    """Refuse ``what`` if it would need more than :data:`MEMORY_FRACTION` of the memory
    available now (``nbytes`` is its estimate, computed before anything is allocated)."""
    budget = MEMORY_FRACTION * available_memory()
    if not nbytes <= budget:  # also refuses a NaN estimate
        raise SchellingError(f"{what} would need about {_bytes(nbytes)} of memory; "
                             f"{_bytes(budget)} is available{'; ' + hint if hint else ''}")


def check_steps(steps: float, what: str, hint: str = "") -> None:
    """Refuse a computation of more than :data:`MAX_STEPS` elementary steps."""
    if not steps <= MAX_STEPS:
        raise SchellingError(f"{what} is {steps:.3g} steps, more than the {MAX_STEPS:.0e} "
                             f"(about a day of one core) a call may take"
                             f"{'; ' + hint if hint else ''}")


def check_at_most(name: str, value: float, maximum: float, why: str = "") -> None:
    """Refuse ``value`` above ``maximum`` (or NaN), saying why the bound is there."""
    if not value <= maximum:
        because = f" ({why})" if why else ""
        raise SchellingError(f"{name} must be at most {maximum:g}{because}; got {name}={value:g}")


def check_time(value: Any, name: str = "t_max", maximum: float = MAX_TIME) -> float:
    """A positive, finite time of at most ``maximum``."""
    try:
        t = float(value)
    except (TypeError, ValueError, OverflowError):
        raise SchellingError(f"{name} must be a positive number; got {value!r}") from None
    if not (t > 0 and math.isfinite(t)):
        raise SchellingError(f"{name} must be a positive, finite time; got {name}={value}")
    check_at_most(name, t, maximum, "longer runs do not change the answer: the integration "
                                    "settles long before")
    return t


def check_workers(workers: Any) -> None:
    """``workers`` is None (every core) or at most :data:`MAX_WORKERS_PER_CORE` per core."""
    if workers is None:
        return
    limit = MAX_WORKERS_PER_CORE * (os.cpu_count() or 1)
    if isinstance(workers, int) and workers > limit:
        raise SchellingError(f"workers must be at most {limit} ({MAX_WORKERS_PER_CORE} per "
                             f"core); got workers={workers}")


# ---------------------------------------------------------------------------------------
# what each model allocates
# ---------------------------------------------------------------------------------------
def wellmixed_states(K: int) -> int:
    """The number of patch states (a, b, v) of Model A: (K+1)(K+2)/2."""
    return (K + 1) * (K + 2) // 2


def check_wellmixed(K: int) -> None:
    """Model A's state space for ``K``: a (K+1)^2 index table and a few arrays per state."""
    check_memory(8.0 * ((K + 1) ** 2 + 8 * wellmixed_states(K)),
                 f"Model A's state space for K={K} ({wellmixed_states(K):.3g} states)",
                 "choose a smaller K")


#: Largest forward-Euler step (eq. 2's rates are of order one: beyond it Euler is unstable).
MAX_EULER_STEP = 1.0
#: The integrators of Model A's mean field (eq. 2), by name (described in
#: :data:`schelling.wellmixed.meanfield.METHODS`); here so that the CLI can list them without
#: importing the models.
MEANFIELD_METHODS = ("adaptive", "stiff", "rodas4", "euler")


def check_meanfield(K: int, t_max: float | None = None, dt: float | None = None) -> None:
    """Eq. (2) for ``K`` (its Jacobian and generators are dense n x n, n states), run to
    ``t_max`` (at most :data:`MAX_TIME`) with Euler steps ``dt`` (at most
    :data:`MAX_EULER_STEP`)."""
    n = wellmixed_states(K)
    check_memory(6.0 * 8.0 * n * n, f"eq. (2) for K={K} ({n:.3g} states, dense n x n "
                                     "Jacobian)", "choose a smaller K")
    if t_max is not None:
        check_time(t_max)
    if dt is not None:
        check_at_most("dt", dt, MAX_EULER_STEP, "forward Euler on eq. (2) is unstable for "
                                                "steps of order one")


def _number(value: Any) -> float | None:
    """``value`` as a float if it is a (non-bool) number, else None (the caller checks it)."""
    if isinstance(value, bool):
        return None
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        return None


def _count(value: Any, default: int = 1) -> float:
    v = _number(value)
    return float(default) if v is None or not math.isfinite(v) else max(v, 1.0)


def _records(t_max: Any, every: Any, times: Any, default: int) -> float:
    """How many records a run to ``t_max`` every ``every`` (or at ``times``) keeps."""
    if times is not None:
        try:
            return float(len(times)) + 1
        except TypeError:
            return float(default)
    t, e = _number(t_max), _number(every)
    if t is None or e is None or not (t > 0 and e > 0):
        return float(default)
    return t / e + 2


def _replicates(replicates: Any, first: Any, ids: Any) -> tuple[float, float]:
    """(how many replicates, the last replicate number) of a call, as far as they are
    numbers; replicate numbers are 64-bit integers, so both must stay below 2**62."""
    if ids is not None:
        try:
            numbers = [_number(i) for i in ids]
        except TypeError:
            return 1.0, 0.0
        numbers = [x for x in numbers if x is not None and math.isfinite(x)]
        n, last = float(len(numbers)), max(numbers, default=0.0)
    else:
        n, f = _count(replicates), _number(first)
        last = n + (f if f is not None and math.isfinite(f) else 0.0)
    if not last < 2**62:
        raise SchellingError(f"replicate numbers must stay below 2**62; got replicates up to "
                             f"{last:.3g}")
    return n, last


def _check_interval(name: str, every: Any, t_max: float) -> None:
    e = _number(every)
    if e is not None and not e <= t_max:
        raise SchellingError(f"{name} must be at most t_max={t_max:g}; got {name}={every}")


def check_wellmixed_simulation(N: Any, K: int, replicates: Any, t_max: Any,
                               record_every: Any = None, t_eval: Any = None,
                               replicate_ids: Any = None, engine: str = "micro") -> None:
    """Model A's engines: N*K residences, the counts per state at each record of each
    replicate (default 201 records), and N t_max steps per replicate; refused up front.

    The micro engine pays for every step, so its steps are capped at :data:`MAX_STEPS`; the
    rejection-free engine pays per move and stops once the city is absorbed, so its steps
    need only count in 64 bits (a moving city then shows its progress, and Ctrl-C stops it)."""
    n_rep, _ = _replicates(replicates, 0, replicate_ids)
    n, t = _number(N), _number(t_max)
    if n is None or t is None or not (n > 0 and t > 0):
        return  # simulate() says what is wrong with them
    _check_interval("record_every", record_every, t)
    records = _records(t_max, record_every, t_eval, 201)
    check_memory(n * K + 8.0 * n_rep * records * (wellmixed_states(K) + 4),
                 f"simulating {n_rep:.3g} replicate(s) of N={N} patches of K={K} with "
                 f"{records:.3g} records", "fewer replicates or records, or a smaller city")
    what = f"simulating {n_rep:.3g} replicate(s) of N={N} patches to t_max={t:g}"
    if engine in ("micro", "pairs"):  # pairs: a quarter of micro's cost a step, or less
        check_steps(n * t * n_rep, what, "a shorter t_max, fewer replicates or "
                                         "engine='rejection-free'")
    elif not n * t < 2**62:
        raise SchellingError(f"{what}: N * t_max = {n * t:.3g} steps do not fit in 64 bits")


def check_lattice(L: int) -> None:
    """One L x L city and its neighbour counts (about 16 bytes a site)."""
    check_memory(16.0 * L * L, f"a lattice of L={L} ({float(L) * L:.3g} sites)",
                 "choose a smaller L")


def check_lattice_simulation(L: int, replicates: Any, t_max: Any, record_every: Any = None,
                             snapshots: Any = None, keep_final: bool = True,
                             first: Any = 0, replicate_ids: Any = None) -> None:
    """The lattice engine: records, snapshots and final cities of every replicate (101
    records by default), and at most L*L steps a unit of time; refused up front."""
    n_rep, _ = _replicates(replicates, first, replicate_ids)
    t = _number(t_max)
    if t is None or not t > 0:
        return
    sites = float(L) * L
    records = _records(t_max, record_every, None, 102)
    n_snap = _records(None, None, snapshots, 0) if snapshots is not None else 0.0
    check_memory(16.0 * sites + n_rep * (48.0 * records + sites * (n_snap + keep_final)),
                 f"simulating {n_rep:.3g} replicate(s) of L={L} with {records:.3g} records "
                 f"and {n_snap:.3g} snapshots", "fewer replicates, records or snapshots")
    check_steps(n_rep * t * sites,
                f"simulating {n_rep:.3g} replicate(s) of L={L} to t_max={t:g}",
                "a shorter t_max or fewer replicates")


def check_ring(N: int, K: Any = 1, t_max: Any = 1.0, dt: Any = None, replicates: Any = 1,
               first: Any = 0, meanfield: bool = False, replicate_ids: Any = None) -> None:
    """Model B: two counts per patch at every record of every replicate (160 records by
    default; for the mean field also its 2N x 2N Jacobian), and N K t_max hops tried per
    replicate; refused up front."""
    n_rep, _ = _replicates(replicates, first, replicate_ids)
    t, k = _number(t_max), _number(K)
    if t is None or not t > 0 or k is None:
        return
    _check_interval("dt", dt, t)
    records = _records(t_max, dt, None, 161)
    check_memory(16.0 * N * records * n_rep + (32.0 * N * N if meanfield else 0.0),
                 f"Model B on N={N} patches with {records:.3g} records", "a smaller N or "
                 "fewer records (a larger dt)")
    if not meanfield:
        check_steps(float(N) * k * t * n_rep, f"simulating Model B on N={N} patches of "
                    f"K={K} to t_max={t:g}", "a smaller K or t_max, or fewer replicates")
    else:
        check_time(t)
