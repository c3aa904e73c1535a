"""Exact stochastic simulation of Model B (docs/conventions.md, "Model B").

The process simulated is **exactly the step process of docs/conventions.md ("Model B")** (not a
continuous-time version): one step draws a residence uniformly from all ``N*K``; if it holds an
agent in patch ``i`` a neighbour ``j`` is picked with probability 1/2 and a residence in ``j``
uniformly; if that is vacant an A agent moves with probability ``Theta_kappa(tau - b_j/K)``, a B
agent with ``Theta_kappa(tau - a_j/K)``.

So one step moves an A agent from ``i`` to ``j = i +- 1`` with probability
``(a_i/(N K)) (1/2) (v_j/K) Theta_kappa(tau - b_j/K) = w / (2 N K^2)``; with time
in units of ``N*K`` steps that channel fires at rate ``a_i v_j Theta / (2K)``,
whose K -> infinity limit is eq. (5). The engine is rejection-free: the number of
steps to the next accepted hop is geometric with ``p = W/(2 N K^2)``
(``W`` = sum of the 4N channel weights) and the hop is drawn with probability
``w/W``; time is ``steps/(N K)``. (A continuous-time Gillespie version would draw
exponential waiting times of rate ``W/(2K)`` instead: the same jump chain, with
a Poisson number of steps per unit time; the two differ by O(1/sqrt(N K)) in
time.) Each event costs O(log N) (a binary sum tree over patches); no
tau-leaping or other approximation is made.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr

from ..errors import SchellingError
from ..progress import progress as _progress
from ..results import Ensemble, provenance
from ..seeds import SeedLike, replicate_rng, resolve_seed
from ..validation import check_rho, check_ring
from ._kernels import simulate_ring as _kernel
from .definition import RingParams
from .meanfield import RingTrajectory, fit_growth_rate, integrate

if TYPE_CHECKING:
    from .linear import LinearPrediction

ENGINE = "exact-rejection-free-step-process"


def type_count(K: int, N: int, rho: float) -> int:
    """Agents of each type in a city of ``N*K`` residences: ``round((1-rho)/2 * N*K)``."""
    return round((1.0 - rho) / 2.0 * N * K)


def random_city(ring: RingParams, K: int, rho: float, rng: np.random.Generator
                ) -> tuple[np.ndarray, np.ndarray]:
    """A random city: each type's agents placed uniformly over all N*K residences.

    Patch contents are multivariate hypergeometric: the A counts draw
    ``round((1-rho)/2 N K)`` residences from N patches of K; the B counts then
    draw as many from the residences left vacant.
    """
    K = ring.check_K(K)
    rho = check_rho(rho)
    n = type_count(K, ring.N, rho)
    if n < 1:
        raise SchellingError(
            f"rho={rho} leaves no agents in a city of N*K = {ring.N * K} residences"
        )
    a = rng.multivariate_hypergeometric(np.full(ring.N, K, dtype=np.int64), n)
    b = rng.multivariate_hypergeometric(K - a, n)
    return a.astype(np.int64), b.astype(np.int64)


def _check_initial(ring: RingParams, K: int, initial: Any) -> tuple[np.ndarray, np.ndarray]:
    try:
        a, b = initial
    except (TypeError, ValueError):
        raise SchellingError("initial must be a pair (a, b) of per-patch agent counts") from None
    a = np.asarray(a)
    b = np.asarray(b)
    if a.shape != (ring.N,) or b.shape != (ring.N,):
        raise SchellingError(f"initial counts a and b must each have N = {ring.N} entries; "
                             f"got shapes {a.shape} and {b.shape}")
    if not (np.all(np.mod(a, 1) == 0) and np.all(np.mod(b, 1) == 0)):
        raise SchellingError("initial counts a and b must be whole numbers")
    a = a.astype(np.int64)
    b = b.astype(np.int64)
    if np.any(a < 0) or np.any(b < 0) or np.any(a + b > K):
        raise SchellingError(f"initial counts must satisfy a >= 0, b >= 0, a + b <= K = {K}")
    return a, b


def _time_grid(t_max: float, dt: float | None) -> np.ndarray:
    if not (isinstance(t_max, int | float | np.number) and math.isfinite(t_max) and t_max > 0):
        raise SchellingError(f"t_max must be a positive number; got t_max={t_max!r}")
    step = t_max / 160 if dt is None else float(dt)
    if not step > 0 or step > t_max:
        raise SchellingError(f"dt must lie in (0, t_max]; got dt={dt} for t_max={t_max}")
    n = int(np.floor(t_max / step + 1e-9))
    t = np.arange(n + 1) * step
    if t[-1] < t_max * (1 - 1e-12):
        t = np.append(t, t_max)
    return t


class RingEnsemble(Ensemble):
    """Replicates of Model B: counts ``a``, ``b``, ``v`` (replicate, t, patch) and
    ``zeta_abs_mean`` (replicate, t) = ``<|zeta|>`` = mean over patches of ``|a - b|/K``.
    Every recorded time is a snapshot of the whole ring (:meth:`snapshot`).
    """

    @property
    def K(self) -> int:
        return int(self.provenance["parameters"]["K"])

    #: The class :attr:`ring` rebuilds: the facade :class:`schelling.ring.Ring`, which registers
    #: itself here when it is defined.
    model_class: type[RingParams] = RingParams

    @property
    def ring(self) -> RingParams:
        """The ring of these runs, rebuilt from the provenance."""
        p = self.provenance["parameters"]
        return self.model_class(int(p["N"]), float(p["tau"]), float(p["kappa"]))

    @property
    def zeta_abs_mean(self) -> xr.DataArray:
        return self.data["zeta_abs_mean"]

    def snapshot(self, t: float, replicate: int | None = None) -> xr.Dataset:
        """Densities alpha, beta, gamma per patch at the recorded time nearest ``t``."""
        ds = self.data.sel(t=t, method="nearest")
        if replicate is not None:
            ds = ds.sel(replicate=replicate)
        K = self.K
        return xr.Dataset({"alpha": ds["a"] / K, "beta": ds["b"] / K, "gamma": ds["v"] / K})

    def initial_densities(self, replicate: int) -> tuple[np.ndarray, np.ndarray]:
        ds = self.data.sel(replicate=replicate).isel(t=0)
        return ds["a"].values / self.K, ds["b"].values / self.K

    def linear_prediction(self, replicate: int) -> LinearPrediction:
        """The linear theory's zeta(t) from this replicate's own initial state."""
        from .linear import linear_prediction

        alpha0, beta0 = self.initial_densities(replicate)
        return linear_prediction(self.ring, alpha0, beta0, self.data["t"].values)

    def mean_field(self, replicate: int, **kwargs: Any) -> RingTrajectory:
        """Eq. (4) integrated from this replicate's own initial densities."""
        alpha0, beta0 = self.initial_densities(replicate)
        t = self.data["t"].values
        return integrate(self.ring, alpha0, beta0, float(t[-1]), t_eval=t, **kwargs)

    def growth_rate_fit(self, lower: float | None = None, upper: float | None = None
                        ) -> np.ndarray:
        """Per replicate: slope of log <|zeta|>(t) over its exponential phase.

        The window is ``[lower, upper]``, by default from 5 times the initial
        ``<|zeta|>`` to 2% of its saturated value ``1 - rho``: the exponential
        phase (with small kappa the nonlinearity of eq. (5) bends the curve
        already a few percent of the way to saturation); see
        :func:`schelling.ring.meanfield.fit_growth_rate`.
        """
        rho = float(self.provenance["parameters"]["rho"])
        t = self.data["t"].values
        out = []
        for z in self.zeta_abs_mean.values:
            lo = 5.0 * z[0] if lower is None else lower
            hi = 0.02 * (1.0 - rho) if upper is None else upper
            out.append(fit_growth_rate(t, z, lo, hi))
        return np.array(out)


def simulate(ring: RingParams, K: int, rho: float | None = None, t_max: float = 16.0,
             replicates: int = 1, seed: SeedLike = None, *, initial: Any = None,
             dt: float | None = None, first_replicate: int = 0,
             replicate_ids: Any = None, progress: bool | None = None) -> RingEnsemble:
    """Simulate Model B exactly, rejection-free.

    The process is the step process of docs/conventions.md, "Model B".

    Parameters
    ----------
    K : residences per patch (1e6 and beyond is fine: cost ~ number of hops).
    rho : vacancy density of a random initial city (each type gets
        ``round((1-rho)/2 N K)`` agents placed uniformly; multivariate
        hypergeometric over patches). Ignored, and may be None, if ``initial`` is given.
    t_max, dt : run to ``t_max`` (units of N*K steps), recording every ``dt``
        (default ``t_max/160``).
    replicates, seed, first_replicate, replicate_ids : replicate ``i`` uses
        ``schelling.seeds.replicate_rng(seed, i)`` for its initial city and its hops,
        so it can be rerun alone; ``replicate_ids`` (a list) overrides
        ``first_replicate .. first_replicate + replicates - 1``.
    initial : a pair ``(a, b)`` of per-patch counts, used for every replicate.
    """
    K = ring.check_K(K)
    if initial is None:
        if rho is None:
            raise SchellingError("give rho (for a random initial city) or initial=(a, b)")
        rho = check_rho(rho)
        a0 = b0 = None
        init = "random"
    else:
        a0, b0 = _check_initial(ring, K, initial)
        if rho is not None:
            check_rho(rho)
        rho = float(1.0 - (a0.sum() + b0.sum()) / (ring.N * K))
        init = "given"
    check_ring(ring.N, K, t_max, dt, replicates, first_replicate, replicate_ids=replicate_ids)
    if replicate_ids is None:
        if isinstance(replicates, bool) or not isinstance(replicates, int | np.integer) \
                or replicates < 1:
            raise SchellingError(f"replicates must be a positive integer; got {replicates!r}")
        if first_replicate < 0:
            raise SchellingError(f"first_replicate must be >= 0; got {first_replicate}")
        ids = list(range(int(first_replicate), int(first_replicate) + int(replicates)))
    else:
        ids = [int(i) for i in replicate_ids]
        if not ids or min(ids) < 0:
            raise SchellingError("replicate_ids must be a non-empty list of indices >= 0")
    t = _time_grid(t_max, dt)
    steps_per_unit = ring.N * K
    record_steps = np.floor(t * steps_per_unit + 1e-9).astype(np.int64)
    used = resolve_seed(seed)
    nt, N = len(t), ring.N
    A = np.empty((len(ids), nt, N), dtype=np.int64)
    B = np.empty((len(ids), nt, N), dtype=np.int64)
    E = np.empty((len(ids), nt), dtype=np.int64)
    for n, rep in enumerate(_progress(ids, total=len(ids), desc="ring", enabled=progress)):
        rng = replicate_rng(used, rep)
        if a0 is None:
            a, b = random_city(ring, K, rho, rng)
        else:
            a, b = a0.copy(), b0.copy()
        _kernel(a, b, K, ring.tau, ring.kappa, record_steps, rng, A[n], B[n], E[n])
    V = K - A - B
    zeta = np.abs(A - B).mean(axis=2) / K
    params = {**ring.parameters, "K": K, "rho": rho, "t_max": float(t_max),
              "dt": float(t[1] - t[0]) if nt > 1 else float(t_max), "init": init}
    ds = xr.Dataset(
        {
            "a": (("replicate", "t", "patch"), A),
            "b": (("replicate", "t", "patch"), B),
            "v": (("replicate", "t", "patch"), V),
            "zeta_abs_mean": (("replicate", "t"), zeta),
            "events": (("replicate", "t"), E),
        },
        coords={"replicate": np.array(ids), "t": t, "patch": np.arange(N)},
        attrs=provenance(model="ring", parameters=params, seed=used, engine=ENGINE),
    )
    ds["zeta_abs_mean"].attrs["long_name"] = "<|zeta|> = mean over patches of |a - b|/K"
    ds["events"].attrs["long_name"] = "accepted hops so far"
    return RingEnsemble(ds)
