"""Exact stochastic simulation of Model B on a graph of patches (docs/patches.md).

The process is exactly the step process: one step draws a residence uniformly from all
``sum_i K_i``; if it holds an agent in patch ``i`` a neighbour ``j`` is picked with
probability ``1/d_i`` and a residence of ``j`` uniformly; if that is vacant an A agent moves
with probability ``Theta_kappa(tau - b_j/K_j)``, a B agent with ``Theta_kappa(tau - a_j/K_j)``.
One unit of time is ``sum_i K_i`` steps. The engine is rejection-free (geometric skips to the
next accepted hop, the hop drawn by its weight from a sum tree; :mod:`._kernels`), with no
approximation. On the cycle with unit capacities it draws exactly as the ring engine.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr

from ..errors import SchellingError
from ..progress import progress as _progress
from ..results import Ensemble, provenance
from ..seeds import SeedLike, replicate_rng, resolve_seed
from ..validation import check_at_most, check_memory, check_rho, check_steps
from ._kernels import simulate_graph as _kernel
from .graphs import Graph
from .meanfield import fit_growth_rate, time_grid

ENGINE = "exact-rejection-free-step-process-graph"
#: Most hops one call may make (about a day of one core at a few million hops a second).
MAX_HOPS = 2e11
INITS = ("random", "base")


def patch_sizes(graph: Graph, K: int) -> np.ndarray:
    """``K_i = round(c_i K)`` residences per patch (int64)."""
    return np.rint(graph.capacity * K).astype(np.int64)


def check_K(graph: Graph, K: Any, tau: float) -> tuple[int, np.ndarray]:
    """A reference patch size ``K`` and the sizes ``K_i``: every patch must hold at least 2
    residences and a threshold ``tau K_i`` between 1 and ``K_i - 1``."""
    if isinstance(K, float) and K.is_integer():
        K = int(K)
    if isinstance(K, bool) or not isinstance(K, int | np.integer) or K < 1:
        raise SchellingError(f"K (residences per unit capacity) must be a positive integer; "
                             f"got K={K!r}")
    K = int(K)
    check_at_most("sum of K_i", float(K) * float(graph.capacity.sum()), 2.0**53,
                  "step numbers are counted exactly in 64-bit floats and integers")
    Kcap = patch_sizes(graph, K)
    small = int(Kcap.min())
    if small < 2 or tau * small < 1.0 or (1.0 - tau) * small < 1.0:
        raise SchellingError(f"K={K} is too small: the smallest patch holds K_i = {small} "
                             f"residences, and needs tau*K_i = {tau * small:g} between 1 and "
                             f"K_i - 1; use a larger K")
    return K, Kcap


def type_count(Kcap: np.ndarray, K: int, rho: float) -> int:
    """Agents of each type: ``round((1-rho)/2 sum_i K_i)``, written as the ring writes it
    (``(1-rho)/2 N K``) so that unit capacities give the ring's number to the last bit."""
    N = Kcap.shape[0]
    return round((1.0 - rho) / 2.0 * N * K * (float(Kcap.sum()) / (N * K)))


#: numpy draws multivariate hypergeometric counts exactly only below this many residences
MAX_RANDOM_CITY = 10**9


def _check_drawable(Kcap: np.ndarray) -> None:
    total = int(Kcap.sum())
    if total >= MAX_RANDOM_CITY:
        raise SchellingError(
            f"a random city of {total:.3g} residences cannot be drawn exactly (numpy's "
            f"hypergeometric draws stop below {MAX_RANDOM_CITY:.0e}): use a smaller K, or give "
            f"the counts with initial=(a, b)")


def random_city(Kcap: np.ndarray, K: int, rho: float, rng: np.random.Generator
                ) -> tuple[np.ndarray, np.ndarray]:
    """Each type's agents placed uniformly over all residences (multivariate hypergeometric
    over patches; the ring's draws when all ``K_i = K``)."""
    _check_drawable(Kcap)
    n = type_count(Kcap, K, rho)
    if n < 1:
        raise SchellingError(f"rho={rho} leaves no agents in a city of {int(Kcap.sum())} "
                             f"residences")
    a = rng.multivariate_hypergeometric(Kcap, n)
    b = rng.multivariate_hypergeometric(Kcap - a, n)
    return a.astype(np.int64), b.astype(np.int64)


def base_city(Kcap: np.ndarray, K: int, rho: float, u: np.ndarray, rng: np.random.Generator
              ) -> tuple[np.ndarray, np.ndarray]:
    """Agents placed at the base state's occupancy ``2 u_i K_i`` (rounded, largest remainders,
    so the total is exact), their types shuffled at random (hypergeometric)."""
    _check_drawable(Kcap)
    n = type_count(Kcap, K, rho)
    want = 2.0 * u * Kcap * (2 * n) / np.sum(2.0 * u * Kcap)
    occ = np.floor(want).astype(np.int64)
    short = 2 * n - int(occ.sum())
    occ[np.argsort(occ - want, kind="stable")[:short]] += 1
    occ = np.minimum(occ, Kcap)
    if occ.sum() != 2 * n:  # pragma: no cover - u < 1/2 leaves room in every patch
        raise SchellingError("the base state does not fit the patches at this K")
    a = rng.multivariate_hypergeometric(occ, n)
    return a.astype(np.int64), (occ - a).astype(np.int64)


def check_initial(Kcap: np.ndarray, initial: Any) -> tuple[np.ndarray, np.ndarray]:
    try:
        a, b = initial
    except (TypeError, ValueError):
        raise SchellingError("initial must be a pair (a, b) of per-patch agent counts") from None
    a, b = np.asarray(a), np.asarray(b)
    N = Kcap.shape[0]
    if a.shape != (N,) or b.shape != (N,):
        raise SchellingError(f"initial counts a and b must each have one entry per patch "
                             f"({N}); got shapes {a.shape} and {b.shape}")
    if not (np.all(np.mod(a, 1) == 0) and np.all(np.mod(b, 1) == 0)):
        raise SchellingError("initial counts a and b must be whole numbers")
    a, b = a.astype(np.int64), b.astype(np.int64)
    if np.any(a < 0) or np.any(b < 0) or np.any(a + b > Kcap):
        raise SchellingError("initial counts must satisfy a >= 0, b >= 0, a + b <= K_i")
    return a, b


class PatchesEnsemble(Ensemble):
    """Replicates of Model B on a graph: counts ``a``, ``b``, ``v`` (replicate, t, patch),
    the sizes ``K_i`` (coordinate ``K_i``), the graph's ``edges``, and ``zeta_abs_mean``
    (replicate, t) = mean over patches of ``|a_i - b_i|/K_i``."""

    @property
    def zeta_abs_mean(self) -> xr.DataArray:
        return self.data["zeta_abs_mean"]

    @property
    def rho(self) -> float:
        return float(self.provenance["parameters"]["rho"])

    def densities(self, replicate: int, t_index: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """``(alpha, beta) = (a/K_i, b/K_i)`` of one replicate at one recorded time."""
        ds = self.data.sel(replicate=replicate).isel(t=t_index)
        Ki = self.data["K_i"].values
        return ds["a"].values / Ki, ds["b"].values / Ki

    def growth_rate_fit(self, lower: float | None = None, upper: float | None = None
                        ) -> np.ndarray:
        """Per replicate: slope of ``log <|zeta|>(t)`` over its exponential phase, by default
        from 5 times its start to 2% of saturation ``1 - rho`` (as for the ring)."""
        t = self.t
        out = []
        for z in self.zeta_abs_mean.values:
            lo = 5.0 * z[0] if lower is None else lower
            hi = 0.02 * (1.0 - self.rho) if upper is None else upper
            out.append(fit_growth_rate(t, z, lo, hi))
        return np.array(out)


def _replicate_ids(replicates: Any, first_replicate: int, replicate_ids: Any) -> list[int]:
    if replicate_ids is not None:
        ids = [int(i) for i in replicate_ids]
        if not ids or min(ids) < 0:
            raise SchellingError("replicate_ids must be a non-empty list of indices >= 0")
        return ids
    if isinstance(replicates, bool) or not isinstance(replicates, int | np.integer) \
            or replicates < 1:
        raise SchellingError(f"replicates must be a positive integer; got {replicates!r}")
    if first_replicate < 0:
        raise SchellingError(f"first_replicate must be >= 0; got {first_replicate}")
    return list(range(int(first_replicate), int(first_replicate) + int(replicates)))


def simulate(graph: Graph, tau: float, kappa: float, K: int, rho: float | None,
             t_max: float, replicates: int = 1, seed: SeedLike = None, *,
             initial: Any = None, init: str = "random", base_u: np.ndarray | None = None,
             dt: float | None = None, first_replicate: int = 0, replicate_ids: Any = None,
             progress: bool | None = None, parameters: dict[str, Any] | None = None
             ) -> PatchesEnsemble:
    """Simulate Model B on ``graph`` exactly, rejection-free.

    ``init="random"``: each type's ``round((1-rho)/2 sum K_i)`` agents placed uniformly over
    all residences; ``"base"``: placed at the base state's occupancy ``base_u`` with random
    types. ``initial=(a, b)`` gives the counts (for every replicate). Replicate ``i`` draws
    from ``replicate_rng(seed, i)`` (its city, then its hops), so it can be rerun alone.
    Records every ``dt`` (default ``t_max/160``) in units of ``sum K_i`` steps.
    """
    K, Kcap = check_K(graph, K, tau)
    if init not in INITS:
        raise SchellingError(f"init must be one of {', '.join(INITS)}; got {init!r}")
    if initial is None:
        if rho is None:
            raise SchellingError("give rho (for a random initial city) or initial=(a, b)")
        rho = check_rho(rho)
        a0 = b0 = None
    else:
        a0, b0 = check_initial(Kcap, initial)
        rho = float(1.0 - (a0.sum() + b0.sum()) / Kcap.sum())
        init = "given"
    ids = _replicate_ids(replicates, first_replicate, replicate_ids)
    if initial is None:
        _check_drawable(Kcap)
    t = time_grid(t_max, dt, 160)
    N, nt = graph.n, len(t)
    check_memory(3 * 8.0 * len(ids) * nt * N, f"{len(ids)} replicates x {nt} records x {N} "
                 "patches", "record less often (a larger dt) or run fewer replicates")
    total = int(Kcap.sum())
    check_steps(float(total) * t[-1], f"a run of {t[-1]:g} time units of {total} steps")
    hops = t[-1] * total * rho * (1.0 - rho) * len(ids)  # at most (every move accepted)
    if not hops <= MAX_HOPS:
        raise SchellingError(f"these runs could make up to {hops:.2g} hops, more than the "
                             f"{MAX_HOPS:.0e} (about a day of one core) a call may make; "
                             f"lower t_max, K or the replicates")
    record_steps = np.floor(t * total + 1e-9).astype(np.int64)
    used = resolve_seed(seed)
    A = np.empty((len(ids), nt, N), dtype=np.int64)
    B = np.empty((len(ids), nt, N), dtype=np.int64)
    E = np.empty((len(ids), nt), dtype=np.int64)
    for n, rep in enumerate(_progress(ids, total=len(ids), desc="patches", enabled=progress)):
        rng = replicate_rng(used, rep)
        if a0 is not None:
            a, b = a0.copy(), b0.copy()
        elif init == "base":
            if base_u is None:
                raise SchellingError("init='base' needs the base state (base_u)")
            a, b = base_city(Kcap, K, rho, base_u, rng)
        else:
            a, b = random_city(Kcap, K, rho, rng)
        _kernel(graph.indptr, graph.indices, Kcap, K, a, b, tau, kappa, record_steps, rng,
                A[n], B[n], E[n])
    if np.ptp(Kcap) == 0:  # equal patches: written as the ring writes it (the same bits)
        zeta = np.abs(A - B).mean(axis=2) / Kcap[0]
    else:
        zeta = (np.abs(A - B) / Kcap).mean(axis=2)
    params = {**(parameters or {}), "tau": tau, "kappa": kappa, "K": K, "rho": rho,
              "t_max": float(t[-1]), "dt": float(t[1] - t[0]) if nt > 1 else float(t[-1]),
              "init": init, "graph": graph.spec}
    ds = xr.Dataset(
        {"a": (("replicate", "t", "patch"), A), "b": (("replicate", "t", "patch"), B),
         "v": (("replicate", "t", "patch"), Kcap - A - B),
         "zeta_abs_mean": (("replicate", "t"), zeta),
         "events": (("replicate", "t"), E),
         "edges": (("edge", "end"), graph.edges())},
        coords={"replicate": np.array(ids), "t": t, "patch": np.arange(N),
                "K_i": ("patch", Kcap), "capacity": ("patch", graph.capacity)},
        attrs=provenance(model="patches", parameters=params, seed=used, engine=ENGINE,
                         graph=graph.summary()),
    )
    ds["zeta_abs_mean"].attrs["long_name"] = "<|zeta|> = mean over patches of |a - b|/K_i"
    ds["events"].attrs["long_name"] = "accepted hops so far"
    return PatchesEnsemble(ds)
