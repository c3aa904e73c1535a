"""Beyond the paper: finite cities of Model A near the jamming point (docs/finite-cities.md).

For K = 9, T = 3 and a grid of city sizes N and vacancy densities rho around rho_c, random
cities are followed until they are absorbed (jammed for good) or unjam, up to t_max
(:func:`schelling.wellmixed.unjamming.follow_city`, one city per task of the sweep kind
``wellmixed.unjamming``, so an interrupted computation resumes where it stopped). Each city's
own start is integrated with eq. (2) too. Per grid point: the Kaplan-Meier survival curve,
P_unjam(t_max), the median unjamming times, how often a city's fate matches its start's
deterministic fate. Across points: the scaling collapses of P_unjam against
(rho - rho_c) N^a, with a residual measure (:func:`collapse_quality`).

The grid is laid out in u = (rho - rho_c) N^(1/2) (``Settings.u``, the same u at every N),
plus fixed distances ``Settings.delta`` below rho_c. The analysis uses each city's
*realised* vacancy density rho_eff = 1 - 2 n_A/(N K) (n_A agents of each type, rounded):
at N = 100 it moves in steps of 2/(N K) = 2.2e-3, so several nominal rho fall on one rho_eff
and their cities are pooled into one point.

``compute(...) -> Dataset`` runs the grid and stores the analysis in its attrs;
:mod:`schelling.figures.finite_cities` draws it.
"""

from __future__ import annotations

import json
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..errors import SchellingError
from ..progress import bar
from ..seeds import SeedLike, resolve_seed
from ..wellmixed import WellMixed
from ..wellmixed.stochastic import agents_per_type
from ..wellmixed.unjamming import (
    CONFIDENCE,
    conditional_median,
    proportion_ci,
    survival_summary,
)
from ._base import check_positive, figure_attrs, preset_name, resolve_settings, seed_for

FIGURE = "finite_cities"
STOCHASTIC = True
#: rho_c for K = 9, T = 3 by bisection on eq. (2) (bracket 7.5e-10; the eigenvalue
#: extrapolation agrees to 4e-10): :func:`schelling.wellmixed.jamming.jamming_point`.
RHO_C_K9_T3 = 0.07961448468
#: the exponents a of the candidate collapses (rho - rho_c) N^a
CANDIDATES = {"1/2": 0.5, "2/3": 2.0 / 3.0}
PANELS = ("survival", "p_unjam", "collapse-1/2", "collapse-2/3", "collapse-shifted",
          "collapse-quality", "agreement", "transition", "median-time", "below")


@dataclass(frozen=True)
class Settings:
    """What the finite-cities study computes.

    ``u``: the grid in (rho - rho_c) N^(1/2); ``delta``: extra fixed distances rho - rho_c
    (the same at every N; for the question below rho_c). ``replicates`` cities per grid value
    of rho (a few values can share one rho_eff at small N and are pooled). ``rho_c=None``
    computes it (8 s) instead of using :data:`RHO_C_K9_T3`. ``bootstrap``: resamplings for
    the interval of the best collapse exponent (analysis only).
    """

    K: int = 9
    T: int = 3
    rho_c: float | None = RHO_C_K9_T3
    N: tuple[int, ...] = (100, 316, 1000, 3162, 10000, 31623, 100000)
    u: tuple[float, ...] = (-0.3, -0.2, -0.15, -0.1, -0.05, 0.0, 0.05, 0.1, 0.15, 0.2, 0.25,
                            0.3)
    delta: tuple[float, ...] = (-3e-3, -1e-3)
    replicates: int = 320
    t_max: float = 1e4
    predict: bool = True
    survival_points: int = 201
    bootstrap: int = 200

    def validate(self) -> None:
        model = WellMixed(self.K, self.T)
        if not self.N or any(isinstance(n, bool) or not isinstance(n, int) or n < 2
                             for n in self.N):
            raise SchellingError(f"N must be a list of integers >= 2; got {self.N!r}")
        if not self.u and not self.delta:
            raise SchellingError("give at least one grid value in u or delta")
        for name in ("replicates", "survival_points", "bootstrap"):
            check_positive(name, getattr(self, name), integer=True)
        check_positive("t_max", self.t_max)
        rho_c = self.rho_c if self.rho_c is not None else 0.5
        for N in self.N:
            for rho in self.rho_values(N, rho_c):
                if not 0 < rho < 1:
                    raise SchellingError(f"the grid puts rho = {rho:.6g} outside (0, 1) at "
                                         f"N = {N}: narrow u or delta")
                n_A = agents_per_type(N, model.K, rho)
                if n_A < 1 or N * model.K - 2 * n_A < 1:
                    raise SchellingError(f"rho = {rho:.6g} leaves no agents or no vacancy "
                                         f"at N = {N}")

    def rho_values(self, N: int, rho_c: float) -> list[float]:
        """The nominal rho of the grid at city size N (sorted, distinct)."""
        values = {round(rho_c + u / math.sqrt(N), 12) for u in self.u}
        values |= {round(rho_c + d, 12) for d in self.delta}
        return sorted(values)


FULL = Settings()
QUICK = Settings(N=(100, 1000, 10000), u=(-0.3, -0.1, 0.0, 0.1, 0.3, 0.6), delta=(-3e-3,),
                 replicates=40, t_max=1e4)


# ----------------------------------------------------------------------------------------
# the computation: one sweep per city size
# ----------------------------------------------------------------------------------------
def _sweep_spec(s: Settings, N: int, rho_c: float, seed: int) -> Any:
    from ..sweep import SweepSpec

    data = {"sweep": {"kind": "wellmixed.unjamming", "replicates": s.replicates,
                      "seed": seed_for(seed, FIGURE, "sweep", N=N),
                      "name": f"finite cities, N = {N}"},
            "fixed": {"K": s.K, "T": s.T, "N": N, "t_max": s.t_max, "predict": s.predict},
            "grid": {"rho": s.rho_values(N, rho_c)}}
    return SweepSpec.from_dict(data)


def compute(*, quick: bool = False, seed: SeedLike = 1, progress: bool | None = None,
            settings: Settings | None = None, out: str | Path | None = None,
            workers: int | None = None, engine: str | None = None,
            **overrides: Any) -> xr.Dataset:
    """Run (or resume) the study and return its Dataset.

    ``out``: the folder of the sweeps (one sub-folder per N, each a resumable
    :mod:`schelling.sweep` folder): a rerun with the same settings and seed skips every city
    already stored there. ``None`` uses a temporary folder (nothing resumes, nothing is left).
    ``workers``: local processes of the sweep (default: every core; 1 runs here).
    ``engine``: ``None`` follows each city with ``follow_city``'s default engine; a name
    (``"rejection-free"``, ...) pins it and keeps every city's seed (the sweep's task seeds,
    which an explicit engine in the sweep's recipe would change): see :func:`_compute_pinned`.

    Dims: ``point`` (one per (N, rho_eff)), ``t`` (the survival grid), ``run`` (every city).
    """
    from ..sweep import run as run_sweep
    from ..sweep.collection import build
    from . import kinds  # noqa: F401  (registers the study's sweep kind)

    s = resolve_settings(FIGURE, QUICK if quick else FULL, settings, overrides)
    s.validate()
    seed = resolve_seed(seed)
    rho_c = s.rho_c
    if rho_c is None:
        rho_c = WellMixed(s.K, s.T).jamming_point(progress=progress).rho_c
    if engine is not None:
        return _compute_pinned(s, seed, rho_c, engine, out, workers, progress)
    tables = []
    with tempfile.TemporaryDirectory(prefix="schelling-cities-") as tmp:
        root = Path(out) if out is not None else Path(tmp)
        for N in s.N:
            spec = _sweep_spec(s, N, rho_c, seed)
            folder = root / f"N{N}"
            status = run_sweep(spec, folder, workers=workers, progress=progress)
            if status.failed:
                raise SchellingError(f"{status.failed} cities of the sweep in {folder} failed; "
                                     "see `schelling sweep status` there")
            table = build(folder)[0]
            table["N"] = N  # a fixed parameter of this sweep: not a column of its table
            tables.append(table)
    import pandas as pd

    table = pd.concat(tables, ignore_index=True)
    return _dataset(s, seed, rho_c, table)


def follow_cities(K: int, T: int, N: int, rho: float, t_max: float, predict: bool,
                  seeds: list[int], engine: str) -> list[dict[str, Any]]:
    """The fates (:func:`~schelling.wellmixed.unjamming.fate_scalars`) of the cities of one
    grid point, each followed by ``engine`` from its own seed."""
    from ..wellmixed.unjamming import fate_scalars, follow_city

    model = WellMixed(K, T)
    return [fate_scalars(follow_city(model, N, rho, t_max, seed=sd, engine=engine,
                                     predict=predict)) for sd in seeds]


def _compute_pinned(s: Settings, seed: int, rho_c: float, engine: str,
                    out: str | Path | None, workers: int | None,
                    progress: bool | None) -> xr.Dataset:
    """The study with the engine pinned: the cities of the sweeps of :func:`compute` (the
    same task seeds), each followed by ``engine``, one grid point a call of the sweep runner
    (:func:`schelling.sweep.runners.map_calls`). Each finished point is stored under
    ``out/engine-ENGINE/`` (a rerun skips it); ``out=None``: nothing is kept."""
    import pandas as pd

    from ..sweep.runners import map_calls
    from ..wellmixed.params import PARAMS

    PARAMS["engine"].check(engine)
    calls, names = [], []
    for N in s.N:
        spec = _sweep_spec(s, N, rho_c, seed)
        by_rho: dict[float, list[int]] = {}
        for task in spec.tasks():
            by_rho.setdefault(task["params"]["rho"], []).append(task["seed"])
        for rho, seeds in by_rho.items():
            calls.append({"K": s.K, "T": s.T, "N": N, "rho": rho, "t_max": s.t_max,
                          "predict": s.predict, "seeds": seeds, "engine": engine})
            names.append(f"N{N}-rho{rho:.12f}.json")
    with tempfile.TemporaryDirectory(prefix="schelling-cities-") as tmp:
        folder = (Path(out) if out is not None else Path(tmp)) / f"engine-{engine}"
        folder.mkdir(parents=True, exist_ok=True)
        done = {i: json.loads((folder / n).read_text()) for i, n in enumerate(names)
                if (folder / n).exists()}
        todo = [i for i in range(len(calls)) if i not in done]
        with bar(total=sum(len(calls[i]["seeds"]) for i in todo), desc="finite cities",
                 unit="city", enabled=progress) as pbar:
            for j, fates in map_calls(follow_cities, [calls[i] for i in todo], workers=workers):
                i = todo[j]
                (folder / names[i]).write_text(json.dumps(fates))
                done[i] = fates
                pbar.update(len(fates))
    rows = [{"N": calls[i]["N"], "rho": calls[i]["rho"], **fate}
            for i in range(len(calls)) for fate in done[i]]
    return _dataset(s, seed, rho_c, pd.DataFrame(rows), engine=engine)


def _dataset(s: Settings, seed: int, rho_c: float, table: Any,
             engine: str = "auto") -> xr.Dataset:
    runs = _runs(s, table)
    points = _points(s, rho_c, runs)
    t = np.linspace(0.0, s.t_max, s.survival_points)
    S = np.full((len(points), t.size), np.nan)
    lo, hi = S.copy(), S.copy()
    for i, p in enumerate(points):
        curve = p.pop("_curve")
        S[i], lo[i], hi[i] = curve(t), _step(curve, curve.lo, t), _step(curve, curve.hi, t)
    point_vars = {k: ("point", np.array([p[k] for p in points])) for k in points[0]
                  if k not in ("N", "rho_effective", "delta")}
    ds = xr.Dataset(
        {**point_vars, "S": (("point", "t"), S), "S_lo": (("point", "t"), lo),
         "S_hi": (("point", "t"), hi),
         **{f"run_{k}": ("run", v) for k, v in runs.items()}},
        coords={"point": np.arange(len(points)),
                "N": ("point", np.array([p["N"] for p in points])),
                "rho_effective": ("point", np.array([p["rho_effective"] for p in points])),
                "delta": ("point", np.array([p["delta"] for p in points])),
                "t": t, "run": np.arange(len(runs["N"]))})
    ds.attrs.update(figure_attrs(
        FIGURE, s, seed, preset_name(s, FULL, QUICK),
        engine=f"Model A: {engine}, followed in segments; eq. (2): adaptive "
               "Dormand-Prince from each city's start",
        rho_c=rho_c, confidence=CONFIDENCE,
        caption="Finite cities of Model A near rho_c: survival of the jammed state, "
                "P_unjam against (rho - rho_c) N^a, each city's own mean-field fate"))
    ds.attrs["analysis"] = json.dumps(analysis(ds, bootstrap=s.bootstrap), sort_keys=True)
    return ds


def _step(curve: Any, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    i = np.searchsorted(curve.t, t, side="right") - 1
    return values[np.clip(i, 0, None)]


_RUN_COLUMNS = {"fate": str, "unjamming_time": float, "leave_time": float,
                "absorption_time": float, "x0": float, "x_end": float, "predicted": str,
                "predicted_time": float, "rejammed": int, "moves": int, "rho_effective": float}


def _runs(s: Settings, table: Any) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {"N": table["N"].to_numpy(dtype=np.int64),
                                  "rho": table["rho"].to_numpy(dtype=float)}
    for name, kind in _RUN_COLUMNS.items():
        if name not in table:
            continue
        col = table[name]
        out[name] = col.fillna("").astype(str).to_numpy() if kind is str else \
            col.to_numpy(dtype=float if kind is float else np.int64)
    out["status"] = out.pop("fate")
    return out


def _points(s: Settings, rho_c: float, runs: dict[str, np.ndarray]) -> list[dict[str, Any]]:
    """One point per (N, rho_eff): its survival numbers and the agreement with eq. (2)."""
    key = np.round(runs["rho_effective"], 12)
    points = []
    for N in s.N:
        for r in np.unique(key[runs["N"] == N]):
            sel = (runs["N"] == N) & (key == r)
            status = runs["status"][sel]
            unj = status == "unjammed"
            tau = runs["unjamming_time"][sel]
            summ = survival_summary(tau, unj, s.t_max)
            p, med, cmed = summ["p_unjam"], summ["median"], summ["median_unjammed"]
            absorbed = status == "absorbed"
            pred = runs["predicted"][sel] if "predicted" in runs else np.full(sel.sum(), "")
            decided = np.isin(status, ["unjammed", "absorbed"]) & np.isin(pred, ["unjams",
                                                                               "jams"])
            agree = decided & ((unj & (pred == "unjams")) | (absorbed & (pred == "jams")))
            x_abs = runs["x_end"][sel][absorbed & ~unj]
            leave = runs["leave_time"][sel][unj]
            lmed = conditional_median(leave[np.isfinite(leave)])
            transit = (tau - runs["leave_time"][sel])[unj]
            t_abs = runs["absorption_time"][sel][absorbed]
            points.append({
                "N": int(N), "rho_effective": float(r), "delta": float(r - rho_c),
                "n": int(sel.sum()), "unjammed": int(unj.sum()), "absorbed": int(absorbed.sum()),
                "undecided": int((status == "jammed").sum()),
                "p_unjam": p.value, "p_unjam_lo": p.lo, "p_unjam_hi": p.hi,
                "median_time": med.value, "median_time_lo": med.lo, "median_time_hi": med.hi,
                "median_unjammed": cmed.value, "median_unjammed_lo": cmed.lo,
                "median_unjammed_hi": cmed.hi,
                "median_leave": lmed.value, "median_leave_lo": lmed.lo,
                "median_leave_hi": lmed.hi,
                "last_unjamming": float(tau[unj].max()) if unj.any() else math.nan,
                "median_absorption": float(np.median(t_abs)) if t_abs.size else math.nan,
                "max_absorption": float(t_abs.max()) if t_abs.size else math.nan,
                "decided": int(decided.sum()), "agree": int(agree.sum()),
                "predicted_unjams": int((pred == "unjams").sum()),
                "predicted_jams": int((pred == "jams").sum()),
                "unjammed_predicted_unjams": int((unj & (pred == "unjams")).sum()),
                "unjammed_predicted_jams": int((unj & (pred == "jams")).sum()),
                "x_absorbed_mean": float(x_abs.mean()) if x_abs.size else math.nan,
                "x_absorbed_sd": float(x_abs.std(ddof=1)) if x_abs.size > 1 else math.nan,
                "x_absorbed_min": float(x_abs.min()) if x_abs.size else math.nan,
                "x0_mean": float(runs["x0"][sel].mean()),
                "x0_sd": float(runs["x0"][sel].std(ddof=1)) if sel.sum() > 1 else math.nan,
                "transit_median": float(np.median(transit)) if transit.size else math.nan,
                "rejammed": int(runs["rejammed"][sel].sum()),
                "_curve": summ["curve"],
            })
    return points


# ----------------------------------------------------------------------------------------
# the analysis: collapses and their residuals
# ----------------------------------------------------------------------------------------
def binomial_sigma(k: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Standard error of a fraction k/n for the collapse residual, from (k+1)/(n+2) so that
    it stays positive at k = 0 and k = n."""
    p = (np.asarray(k, dtype=float) + 1.0) / (np.asarray(n, dtype=float) + 2.0)
    return np.sqrt(p * (1.0 - p) / np.asarray(n, dtype=float))


def collapse_quality(groups: np.ndarray, u: np.ndarray, y: np.ndarray, sigma: np.ndarray
                     ) -> tuple[float, int]:
    """How well the curves y(u), one per group (city size), fall on one curve.

    For every point of every curve and every *other* curve whose range of u brackets it, the
    other curve is interpolated linearly at that u (its error propagated through the two
    interpolation weights) and the squared difference is divided by the summed variances; the
    quality is the mean of these terms over all such pairs (the collapse measure of Houdayer
    and Hartmann, Phys. Rev. B 70, 014418, 2004, with pairwise interpolation). About 1 for a
    collapse within the error bars, much larger where the curves miss each other. Returns
    (quality, number of terms); NaN if no two curves overlap.
    """
    groups = np.asarray(groups)
    u = np.asarray(u, dtype=float)
    y = np.asarray(y, dtype=float)
    var = np.asarray(sigma, dtype=float) ** 2
    terms = []
    curves = []
    for g in np.unique(groups):
        sel = np.flatnonzero(groups == g)
        order = sel[np.argsort(u[sel])]
        curves.append((u[order], y[order], var[order]))
    for i, (ui, yi, vi) in enumerate(curves):
        for j, (uj, yj, vj) in enumerate(curves):
            if i == j or uj.size < 2:
                continue
            inside = (ui >= uj[0]) & (ui <= uj[-1])
            if not inside.any():
                continue
            x = ui[inside]
            k = np.clip(np.searchsorted(uj, x, side="right") - 1, 0, uj.size - 2)
            w = (x - uj[k]) / (uj[k + 1] - uj[k])
            Y = (1 - w) * yj[k] + w * yj[k + 1]
            VY = (1 - w) ** 2 * vj[k] + w ** 2 * vj[k + 1]
            terms.append((yi[inside] - Y) ** 2 / (vi[inside] + VY))
    if not terms:
        return math.nan, 0
    allterms = np.concatenate(terms)
    return float(allterms.mean()), int(allterms.size)


def _p_collapse(N: np.ndarray, delta: np.ndarray, k: np.ndarray, n: np.ndarray,
                exponent: float, shift: float = 0.0) -> tuple[float, int]:
    u = (delta - shift / N) * N ** exponent
    return collapse_quality(N, u, k / n, binomial_sigma(k, n))


def exponent_scan(N: np.ndarray, delta: np.ndarray, k: np.ndarray, n: np.ndarray,
                  exponents: np.ndarray | None = None, *, bootstrap: int = 200,
                  seed: int = 0) -> dict[str, Any]:
    """The collapse quality of P_unjam against (rho - rho_c) N^a over a range of a, the best
    a, and a parametric-bootstrap 95% interval for it (each point's k redrawn from
    Binomial(n, k/n), the best a found again)."""
    exponents = np.linspace(0.2, 1.2, 101) if exponents is None else np.asarray(exponents)
    quality = np.array([_p_collapse(N, delta, k, n, a)[0] for a in exponents])
    best = float(exponents[np.nanargmin(quality)])
    rng = np.random.default_rng(seed)
    boot = []
    for _ in range(bootstrap):
        kb = rng.binomial(n.astype(np.int64), k / n)
        qb = np.array([_p_collapse(N, delta, kb, n, a)[0] for a in exponents])
        boot.append(exponents[np.nanargmin(qb)])
    lo, hi = (np.percentile(boot, [2.5, 97.5]) if boot else (math.nan, math.nan))
    return {"exponents": exponents.tolist(), "quality": quality.tolist(), "best": best,
            "best_ci": [float(lo), float(hi)], "bootstrap": bootstrap}


def probit_fit(u: np.ndarray, k: np.ndarray, n: np.ndarray) -> dict[str, float]:
    """Maximum-likelihood fit of P(u) = Phi((u - u0) / w) to k of n successes at each u:
    the midpoint u0 and the width w of a transition, with standard errors from the inverse of
    the observed information (a numerical Hessian of the log-likelihood)."""
    from scipy import optimize
    from scipy.stats import norm

    u, k, n = (np.asarray(v, dtype=float) for v in (u, k, n))
    if u.size < 3 or k.sum() == 0 or k.sum() == n.sum():
        return {"u0": math.nan, "w": math.nan, "u0_se": math.nan, "w_se": math.nan}

    def nll(theta: np.ndarray) -> float:
        u0, logw = theta
        z = (u - u0) / math.exp(logw)
        return -float(np.sum(k * norm.logcdf(z) + (n - k) * norm.logsf(z)))

    span = max(float(np.ptp(u)), 1e-9)
    start = np.array([float(np.interp(0.5, *_monotone(u, k / n))), math.log(span / 4)])
    res = optimize.minimize(nll, start, method="Nelder-Mead",
                            options={"xatol": 1e-7, "fatol": 1e-9, "maxiter": 4000})
    u0, logw = res.x
    h = np.array([1e-4 * span, 1e-4])
    H = np.zeros((2, 2))
    for i in range(2):
        for j in range(2):
            e_i, e_j = np.eye(2)[i] * h[i], np.eye(2)[j] * h[j]
            H[i, j] = (nll(res.x + e_i + e_j) - nll(res.x + e_i - e_j) - nll(res.x - e_i + e_j)
                       + nll(res.x - e_i - e_j)) / (4 * h[i] * h[j])
    try:
        cov = np.linalg.inv(H)
        u0_se, logw_se = math.sqrt(max(cov[0, 0], 0.0)), math.sqrt(max(cov[1, 1], 0.0))
    except np.linalg.LinAlgError:
        u0_se = logw_se = math.nan
    w = math.exp(logw)
    return {"u0": float(u0), "w": w, "u0_se": u0_se, "w_se": w * logw_se}


def _monotone(u: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(p, u) sorted by u with p made non-decreasing, for a first guess of the midpoint."""
    order = np.argsort(u)
    return np.maximum.accumulate(p[order]) + 1e-9 * np.arange(u.size), u[order]


def _time_collapse(N: np.ndarray, delta: np.ndarray, med: np.ndarray, lo: np.ndarray,
                   hi: np.ndarray, exponent: float) -> tuple[float, int]:
    """Collapse quality of the median unjamming time: ln t - (a/2) ln N against delta N^a
    (the saddle-node bottleneck's t ~ delta^(-1/2) at the scale delta ~ N^-a)."""
    ok = np.isfinite(med) & np.isfinite(lo) & np.isfinite(hi) & (lo > 0)
    y = np.log(med[ok]) - 0.5 * exponent * np.log(N[ok])
    sigma = (np.log(hi[ok]) - np.log(lo[ok])) / (2 * 1.96)
    return collapse_quality(N[ok], delta[ok] * N[ok] ** exponent, y, np.maximum(sigma, 1e-3))


def analysis(ds: xr.Dataset, *, bootstrap: int = 200) -> dict[str, Any]:
    """The study's numbers: the collapse qualities of P_unjam for a = 1/2 and 2/3 and the best
    a; the same for the median unjamming time; the agreement with eq. (2) per N; P_unjam,
    median unjamming and absorption times at rho_c and below."""
    N = ds["N"].values.astype(float)
    delta = ds["delta"].values
    k = ds["unjammed"].values.astype(float)
    n = ds["n"].values.astype(float)
    out: dict[str, Any] = {"collapse": {}, "time_collapse": {}}
    for name, a in CANDIDATES.items():
        q, terms = _p_collapse(N, delta, k, n, a)
        out["collapse"][name] = {"exponent": a, "quality": q, "terms": terms}
        qt, tt = _time_collapse(N, delta, ds["median_unjammed"].values,
                                ds["median_unjammed_lo"].values,
                                ds["median_unjammed_hi"].values, a)
        out["time_collapse"][name] = {"exponent": a, "quality": qt, "terms": tt}
    if len(np.unique(N)) > 1:
        out["exponent_scan"] = exponent_scan(N, delta, k, n, bootstrap=bootstrap)
    per_N = {}
    for size in np.unique(N):
        sel = N == size
        agree, decided = int(ds["agree"].values[sel].sum()), int(ds["decided"].values[sel].sum())
        near = sel & (np.abs(delta * np.sqrt(size)) <= 0.2 + 1e-9)
        a_near, d_near = int(ds["agree"].values[near].sum()), int(ds["decided"].values[near].sum())
        pu = int(ds["predicted_unjams"].values[near].sum())
        pj = int(ds["predicted_jams"].values[near].sum())
        uu = int(ds["unjammed_predicted_unjams"].values[near].sum())
        uj = int(ds["unjammed_predicted_jams"].values[near].sum())
        entry = {"agree": agree, "decided": decided,
                 "agree_near": a_near, "decided_near": d_near,
                 "p_unjam_if_predicted_unjams": _ci_dict(uu, pu),
                 "p_unjam_if_predicted_jams": _ci_dict(uj, pj)}
        if decided:
            entry["agreement"] = _ci_dict(agree, decided)
        if d_near:
            entry["agreement_near"] = _ci_dict(a_near, d_near)
        per_N[str(int(size))] = entry
    out["agreement"] = per_N
    out["transition"] = transitions(ds)
    out["midpoint_scaling"] = midpoint_scaling(out["transition"])
    out["collapse_shifted"] = shifted_collapses(N, delta, k, n)
    out["median_growth"] = median_growth(ds)
    out["median_leave_growth"] = median_growth(ds, "median_leave")
    out["below"] = below_rho_c(ds, out["transition"])
    out["at_rho_c"] = at_rho_c(ds)
    return out


def nearest_point(ds: xr.Dataset, N: int, delta: float) -> int:
    """The point of city size N whose rho_eff - rho_c is nearest to delta."""
    sel = np.flatnonzero(ds["N"].values == N)
    return int(sel[np.argmin(np.abs(ds["delta"].values[sel] - delta))])


def _point_at(ds: xr.Dataset, N: int, delta: float) -> int | None:
    """The point of city size N whose rho_eff - rho_c is delta (to the rounding 2/(N K))."""
    i = nearest_point(ds, N, delta)
    K = int(json.loads(ds.attrs["parameters"])["K"])
    return i if abs(ds["delta"].values[i] - delta) <= 2.0 / (N * K) else None


def below_rho_c(ds: xr.Dataset, fits: dict[str, Any]) -> dict[str, Any]:
    """At the fixed distances ``Settings.delta`` below rho_c, per N: P_unjam with its
    interval, what the probit fit of that N predicts there, the median and the last
    unjamming time and the last absorption (after which no city of the point can unjam)."""
    from scipy.stats import norm

    out: dict[str, Any] = {}
    for d in json.loads(ds.attrs["parameters"]).get("delta", []):
        rows = {}
        for size in sorted(int(v) for v in np.unique(ds["N"].values)):
            i = _point_at(ds, size, d)
            if i is None:
                continue
            fit = fits.get(str(size), {}).get("observed", {})
            u = float(ds["delta"].values[i]) * math.sqrt(size)
            rows[str(size)] = {
                "delta": float(ds["delta"].values[i]), "n": int(ds["n"].values[i]),
                "unjammed": int(ds["unjammed"].values[i]),
                "p_unjam": float(ds["p_unjam"].values[i]),
                "p_unjam_ci": [float(ds["p_unjam_lo"].values[i]),
                               float(ds["p_unjam_hi"].values[i])],
                "probit_p": float(norm.cdf((u - fit["u0"]) / fit["w"]))
                if np.isfinite(fit.get("w", math.nan)) else math.nan,
                "median_unjammed": float(ds["median_unjammed"].values[i]),
                "last_unjamming": float(ds["last_unjamming"].values[i]),
                "max_absorption": float(ds["max_absorption"].values[i]),
                "undecided": int(ds["undecided"].values[i])}
        out[f"{d:g}"] = rows
    return out


def at_rho_c(ds: xr.Dataset) -> dict[str, Any]:
    """Per N, the point nearest rho_c: P_unjam and the median unjamming times."""
    out = {}
    for size in sorted(int(v) for v in np.unique(ds["N"].values)):
        i = nearest_point(ds, size, 0.0)
        out[str(size)] = {
            "delta": float(ds["delta"].values[i]), "n": int(ds["n"].values[i]),
            "p_unjam": float(ds["p_unjam"].values[i]),
            "p_unjam_ci": [float(ds["p_unjam_lo"].values[i]), float(ds["p_unjam_hi"].values[i])],
            "median_time": float(ds["median_time"].values[i]),
            "median_unjammed": float(ds["median_unjammed"].values[i]),
            "median_unjammed_ci": [float(ds["median_unjammed_lo"].values[i]),
                                   float(ds["median_unjammed_hi"].values[i])],
            "median_leave": float(ds["median_leave"].values[i]),
            "median_absorption": float(ds["median_absorption"].values[i]),
            "transit_median": float(ds["transit_median"].values[i])}
    return out


def midpoint_scaling(fits: dict[str, Any]) -> dict[str, float] | None:
    """Weighted fit of the observed midpoint, as a distance rho - rho_c = u0 N^(-1/2), to
    c N^(-b): ln(u0) = ln(c) + (1/2 - b) ln N, errors from the probit fits (points with
    u0 > 2 standard errors only)."""
    rows = []
    for size, entry in fits.items():
        f = entry["observed"]
        if np.isfinite(f["u0"]) and np.isfinite(f["u0_se"]) and f["u0"] > 2 * f["u0_se"]:
            rows.append((math.log(float(size)), math.log(f["u0"]), f["u0_se"] / f["u0"]))
    if len(rows) < 3:
        return None
    x, y, sigma = (np.array(v) for v in zip(*rows))
    A = np.vstack([np.ones_like(x), x]).T / sigma[:, None]
    coef, *_ = np.linalg.lstsq(A, y / sigma, rcond=None)
    cov = np.linalg.inv(A.T @ A)
    chi2 = float(np.sum(((y - A @ coef * sigma) / sigma) ** 2))
    return {"b": float(0.5 - coef[1]), "b_stderr": float(math.sqrt(cov[1, 1])),
            "c": float(math.exp(coef[0])), "chi2": chi2, "dof": len(rows) - 2}


def shifted_collapses(N: np.ndarray, delta: np.ndarray, k: np.ndarray, n: np.ndarray,
                      amplitudes: np.ndarray | None = None) -> dict[str, Any]:
    """Collapse residuals of P_unjam against (delta - c N^-b) N^a, the best shift amplitude c
    for each exponent a in :data:`CANDIDATES` and shift exponent b in {2/3, 1} (a shift of the
    effective jamming point at finite N; b = a would only move the whole curve)."""
    amplitudes = np.linspace(-2.0, 4.0, 121) if amplitudes is None else amplitudes
    out = {}
    for name, a in CANDIDATES.items():
        for b_name, b in (("2/3", 2.0 / 3.0), ("1", 1.0)):
            q = np.array([collapse_quality(N, (delta - c * N ** -b) * N ** a, k / n,
                                           binomial_sigma(k, n))[0] for c in amplitudes])
            i = int(np.nanargmin(q))
            out[f"a={name}, b={b_name}"] = {"a": a, "b": b, "c": float(amplitudes[i]),
                                            "quality": float(q[i])}
    return out


def transitions(ds: xr.Dataset) -> dict[str, Any]:
    """Per N, probit fits in u = (rho_eff - rho_c) N^(1/2) of the fraction of cities that
    unjam (``observed``) and of the fraction whose own start unjams under eq. (2)
    (``predicted``): midpoints u0 and widths w. If the initial city decided, the two would
    coincide; the width of the predicted curve is the spread the start alone gives."""
    out = {}
    N = ds["N"].values
    for size in np.unique(N):
        sel = N == size
        u = ds["delta"].values[sel] * math.sqrt(float(size))
        n = ds["n"].values[sel]
        entry = {"observed": probit_fit(u, ds["unjammed"].values[sel], n)}
        if int(ds["decided"].values[sel].sum()) or int(ds["predicted_unjams"].values[sel].sum()):
            entry["predicted"] = probit_fit(u, ds["predicted_unjams"].values[sel], n)
        out[str(int(size))] = entry
    return out


def _ci_dict(k: int, n: int) -> dict[str, Any]:
    if n == 0:
        return {"k": 0, "n": 0, "value": math.nan, "ci": [math.nan, math.nan]}
    e = proportion_ci(k, n)
    return {"k": k, "n": n, "value": e.value, "ci": [e.lo, e.hi]}


def median_growth(ds: xr.Dataset, which: str = "median_unjammed") -> dict[str, float] | None:
    """Weighted least-squares fit ln t_med = c + s ln N of the median unjamming time (runs
    that unjam) at the point nearest rho_c of each N, errors from the medians' intervals.
    ``which="median_leave"``: the median time the escape left the jammed band (x last above
    the criterion's upper level) instead, without the transit from there to ``lower``."""
    sizes = sorted(int(s) for s in np.unique(ds["N"].values))
    rows = [nearest_point(ds, N, 0.0) for N in sizes]
    med = ds[which].values[rows]
    lo = ds[f"{which}_lo"].values[rows]
    hi = ds[f"{which}_hi"].values[rows]
    ok = np.isfinite(med) & np.isfinite(lo) & np.isfinite(hi) & (lo > 0)
    if ok.sum() < 3:
        return None
    x = np.log(np.array(sizes, dtype=float)[ok])
    y = np.log(med[ok])
    sigma = np.maximum((np.log(hi[ok]) - np.log(lo[ok])) / (2 * 1.96), 1e-3)
    A = np.vstack([np.ones_like(x), x]).T / sigma[:, None]
    coef, *_ = np.linalg.lstsq(A, y / sigma, rcond=None)
    cov = np.linalg.inv(A.T @ A)
    chi2 = float(np.sum(((y - (coef[0] + coef[1] * x)) / sigma) ** 2))
    out = {"intercept": float(coef[0]), "slope": float(coef[1]),
           "slope_stderr": float(math.sqrt(cov[1, 1])), "chi2": chi2, "dof": int(ok.sum() - 2)}
    if ok.sum() >= 4:  # t = t0 + A N^s: an N-independent part (the transit) left free
        from scipy.optimize import curve_fit

        t_sigma = (hi[ok] - lo[ok]) / (2 * 1.96)
        try:
            p, c = curve_fit(lambda n, t0, A, s: t0 + A * n ** s, np.exp(x), med[ok],
                             p0=[0.0, float(np.exp(coef[0])), float(coef[1])], sigma=t_sigma,
                             absolute_sigma=True, maxfev=20000)
            out.update(offset=float(p[0]), offset_stderr=float(math.sqrt(c[0, 0])),
                       offset_slope=float(p[2]), offset_slope_stderr=float(math.sqrt(c[2, 2])))
        except (RuntimeError, ValueError):
            pass
    return out
