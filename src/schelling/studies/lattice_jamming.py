"""Where the twin lattice jams: rho_c(L), its extrapolation to large L, and the control on
other neighbourhood graphs that says why it differs from Model A's rho_c = 0.0796.

The twin preset (T = 3, Moore; docs/conventions.md, "Lattice rules") started from a random
city either *freezes* (no agent can move anywhere, detected exactly by the engine) or escapes
to a segregated city, where vacancies inside the domains keep moves possible. The fraction of
runs that freeze falls from 1 to 0 as the vacancy density rho grows. **The jamming point
rho_c(L) is where that fraction is 1/2** (runs of length ``t_max``; a run neither frozen nor
segregated by then is counted as not frozen and reported as *undecided*). It is located in
stages, each a resumable sweep: a coarse grid of rho, a fine grid around the coarse
estimate, and finer grids inside the bracketing gap while the transition falls between grid
points (:func:`two_stage`); a logistic curve P(frozen) = 1 / (1 + exp((rho - rho_c) / w)) is
fitted to all the runs by maximum likelihood, and rho_c's error is the standard deviation of
the fit over bootstrap resamples of the runs (resampled within each rho).

:func:`twin_jamming` does this for every L and both edges, fits rho_c(L) = rho_inf + a L^-b
to extrapolate, and measures rho_c for the same rule on the graphs of
:mod:`.neighbourhoods` (Model A's closed blocks, the Moore lattice, rewired lattices, random
graphs), with the clustering coefficient of each.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..errors import SchellingError
from .lattice_phases import FROZEN, MIXED, X_SEGREGATED, run_sweep

#: Model A's mean-field jamming point for K = 9, T = 3 (converged integrator).
MODEL_A_RHO_C = 0.0796145


@dataclass(frozen=True)
class TwinSettings:
    """What the twin-jamming study computes (see the module docstring)."""

    Ls: tuple[int, ...] = (25, 35, 50, 71, 100, 141, 200)
    boundaries: tuple[str, ...] = ("periodic", "free")
    T: int = 3
    coarse: tuple[float, ...] = (0.09, 0.10, 0.11, 0.12, 0.13, 0.14, 0.15)
    coarse_replicates: int = 12
    fine_points: int = 9
    replicates: int = 30
    t_max: float = 1000.0
    record_every: float = 10.0
    geometry_Ls: tuple[int, ...] = (48, 99)
    rewire: tuple[float, ...] = (0.02, 0.1, 0.3)
    geometry_coarse: tuple[float, ...] = (0.06, 0.09, 0.12, 0.15, 0.18, 0.21, 0.24)

    def validate(self) -> None:
        if not self.Ls or any(isinstance(L, bool) or not isinstance(L, int) or L < 5
                              for L in self.Ls):
            raise SchellingError(f"Ls must be integers of at least 5; got {self.Ls!r}")
        for b in self.boundaries:
            if b not in ("periodic", "free"):
                raise SchellingError(f"boundaries are 'periodic' or 'free'; got {b!r}")
        if len(self.coarse) < 3 or any(not 0 < r < 0.5 for r in self.coarse):
            raise SchellingError("coarse needs at least 3 densities in (0, 0.5)")
        for name in ("coarse_replicates", "replicates", "fine_points"):
            if getattr(self, name) < 2:
                raise SchellingError(f"{name} must be at least 2")
        if not 0 < self.record_every <= self.t_max / 4:
            raise SchellingError("need 0 < record_every <= t_max / 4")
        if any(L % 3 for L in self.geometry_Ls):
            raise SchellingError(f"geometry_Ls must be multiples of 3 (Model A's 3 x 3 "
                                 f"blocks); got {self.geometry_Ls!r}")

    def with_(self, **changes: Any) -> TwinSettings:
        return replace(self, **{k: tuple(v) if isinstance(v, list) else v
                                for k, v in changes.items()})

    def to_dict(self) -> dict[str, Any]:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


TWIN = TwinSettings()
TWIN_QUICK = TwinSettings(Ls=(25, 50, 100), coarse=(0.09, 0.11, 0.13, 0.15),
                          coarse_replicates=6, fine_points=7, replicates=10, t_max=500.0,
                          geometry_Ls=(48,), rewire=(0.1,),
                          geometry_coarse=(0.06, 0.1, 0.14, 0.18, 0.22))


# ---- locating a jamming point from runs --------------------------------------------------


@dataclass(frozen=True)
class JammingPoint:
    """rho_c +- rho_c_err (logistic fit, bootstrap error), the fitted width w, the
    interpolated crossing of 1/2 (a check), and the runs behind them."""

    rho_c: float
    rho_c_err: float
    width: float
    rho_c_interp: float
    n_runs: int
    undecided: int

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def _repr_html_(self) -> str:  # a notebook shows it so
        from ..display import lattice_jamming_point_html
        return lattice_jamming_point_html(self)


def _logistic_nll(params: np.ndarray, rho: np.ndarray, k: np.ndarray, n: np.ndarray
                  ) -> float:
    """-log likelihood of k frozen runs out of n at each density rho."""
    centre, log_w = params
    z = (rho - centre) / math.exp(log_w)
    # P(frozen) = 1 / (1 + e^z): -log P = log(1 + e^z), -log(1 - P) = log(1 + e^-z)
    return float(np.sum(k * np.logaddexp(0, z) + (n - k) * np.logaddexp(0, -z)))


def fit_logistic(rho: Sequence[float], frozen: Sequence[bool], *, min_width: float = 2e-4
                 ) -> tuple[float, float]:
    """Maximum-likelihood (rho_c, w) of P(frozen) = 1 / (1 + exp((rho - rho_c) / w)),
    w >= ``min_width`` (a perfect step has no finite maximum)."""
    from scipy.optimize import minimize

    r = np.asarray(rho, dtype=float)
    f = np.asarray(frozen, dtype=bool)
    if r.size < 2 or f.all() or not f.any():
        return math.nan, math.nan
    start = _interp_crossing(r, f)
    if not math.isfinite(start):
        start = float(np.mean(r))
    grid, where = np.unique(r, return_inverse=True)
    k = np.bincount(where, weights=f, minlength=grid.size)
    n = np.bincount(where, minlength=grid.size).astype(float)
    best = None
    for w0 in (0.002, 0.01):
        res = minimize(_logistic_nll, np.array([start, math.log(w0)]), args=(grid, k, n),
                       method="Nelder-Mead", options={"xatol": 1e-7, "fatol": 1e-9})
        if best is None or res.fun < best.fun:
            best = res
    centre, log_w = best.x
    if math.exp(log_w) < min_width:  # refit at the floor: only the centre is free
        res = minimize(lambda c: _logistic_nll(np.array([c[0], math.log(min_width)]), grid,
                                               k, n),
                       np.array([centre]), method="Nelder-Mead")
        return float(res.x[0]), min_width
    return float(centre), float(math.exp(log_w))


def _interp_crossing(rho: np.ndarray, frozen: np.ndarray) -> float:
    """Where the frozen fraction per density first falls through 1/2 (linear interpolation)."""
    grid = np.unique(rho)
    frac = np.array([np.mean(frozen[rho == g]) for g in grid])
    for k in range(1, grid.size):
        if frac[k - 1] >= 0.5 > frac[k]:
            return float(grid[k - 1] + (frac[k - 1] - 0.5) * (grid[k] - grid[k - 1])
                         / (frac[k - 1] - frac[k]))
    return math.nan


def locate(rows: Sequence[Mapping[str, Any]], *, n_boot: int = 200, seed: int = 0
           ) -> JammingPoint:
    """The jamming point of a set of runs (dicts with ``rho`` and ``regime``)."""
    rho = np.array([float(r["rho"]) for r in rows])
    frozen = np.array([r["regime"] == FROZEN for r in rows])
    undecided = sum(r["regime"] == MIXED for r in rows)
    if frozen.any() and not frozen.all() and rho[frozen].max() < rho[~frozen].min():
        # a clean step: every run below the gap froze, none above. The likelihood has no
        # finite width; all we know is that rho_c lies in the gap (uniform: sd gap / sqrt 12)
        lo, hi = float(rho[frozen].max()), float(rho[~frozen].min())
        return JammingPoint(rho_c=(lo + hi) / 2, rho_c_err=(hi - lo) / math.sqrt(12),
                            width=math.nan, rho_c_interp=_interp_crossing(rho, frozen),
                            n_runs=int(rho.size), undecided=int(undecided))
    centre, width = fit_logistic(rho, frozen)
    rng = np.random.default_rng(seed)
    groups = [np.flatnonzero(rho == g) for g in np.unique(rho)]
    boot = []
    for _ in range(n_boot if math.isfinite(centre) else 0):
        idx = np.concatenate([g[rng.integers(0, g.size, g.size)] for g in groups])
        c, _w = fit_logistic(rho[idx], frozen[idx])
        boot.append(c)
    boot_arr = np.array(boot)
    boot_arr = boot_arr[np.isfinite(boot_arr)]
    err = float(np.std(boot_arr)) if boot_arr.size > 1 else math.nan
    return JammingPoint(rho_c=centre, rho_c_err=err, width=width,
                        rho_c_interp=_interp_crossing(rho, frozen), n_runs=int(rho.size),
                        undecided=int(undecided))


def fine_grid(point: JammingPoint, coarse: Sequence[float], n_points: int) -> list[float]:
    """The second-stage densities: ``n_points`` around the coarse estimate, spaced by 1.5 w
    (between 0.001 and 0.005), rounded to 1e-4."""
    centre = point.rho_c if math.isfinite(point.rho_c) else float(np.median(coarse))
    width = point.width if math.isfinite(point.width) else point.rho_c_err
    width = width if math.isfinite(width) else 0.005
    step = min(max(1.5 * width, 0.001), 0.005)
    half = (n_points - 1) / 2
    values = sorted({round(centre + (k - half) * step, 4) for k in range(n_points)})
    return [v for v in values if 0 < v < 1]


#: Refined grids stop once neighbouring densities are this close.
MIN_SPACING = 0.0005
#: At most this many refinement stages after the fine one.
MAX_REFINEMENTS = 2


def unresolved_gap(rows: Sequence[Mapping[str, Any]]) -> tuple[float, float] | None:
    """The densities that bracket the crossing if the grid resolves it poorly: fewer than two
    densities with some runs frozen and some not. Returns (lo, hi): the largest density where
    (almost) every run froze below the crossing and the smallest above it where (almost) none
    did; None if the transition is resolved or the gap is already below 2 MIN_SPACING."""
    rho = np.array([float(r["rho"]) for r in rows])
    frozen = np.array([r["regime"] == FROZEN for r in rows])
    grid = np.unique(rho)
    frac = np.array([np.mean(frozen[rho == g]) for g in grid])
    inside = (frac > 0.05) & (frac < 0.95)
    if inside.sum() >= 2:
        return None
    crossing = _interp_crossing(rho, frozen)
    if not math.isfinite(crossing):
        return None
    below = grid[(grid < crossing) & ~inside]
    above = grid[(grid > crossing) & ~inside]
    if not below.size or not above.size:
        return None
    lo, hi = float(below.max()), float(above.min())
    return None if hi - lo <= 2 * MIN_SPACING else (lo, hi)


def refined_grid(lo: float, hi: float, n_points: int) -> list[float]:
    """``n_points`` densities evenly inside (lo, hi), rounded to 1e-4."""
    values = {round(lo + (hi - lo) * (k + 1) / (n_points + 1), 4) for k in range(n_points)}
    return sorted(v for v in values if lo < v < hi)


def two_stage(spec_for: Callable[[list[float], int], Any], coarse: Sequence[float],
              coarse_replicates: int, fine_points: int, replicates: int, out: Path | None,
              *, workers: int | None, progress: bool | None, seed: int, n_boot: int = 200
              ) -> tuple[JammingPoint, list[dict[str, Any]]]:
    """Locate a jamming point: the sweep ``spec_for(rhos, replicates)`` on the coarse grid
    (folder ``out/coarse``), then on a fine grid around its estimate (``out/fine``), then, while
    fewer than two densities fall inside the transition, on a grid inside the gap that brackets
    it (``out/fine2``, ``out/fine3``). Every grid follows from the runs before it, so a rerun
    resumes the same sweeps."""
    def folder(name: str) -> Path | None:
        return None if out is None else out / name

    rows = run_sweep(spec_for(list(coarse), coarse_replicates), folder("coarse"),
                     workers=workers, progress=progress)
    grid = fine_grid(locate(rows, n_boot=0), coarse, fine_points)
    rows += run_sweep(spec_for(grid, replicates), folder("fine"), workers=workers,
                      progress=progress)
    for stage in range(2, 2 + MAX_REFINEMENTS):
        gap = unresolved_gap(rows)
        if gap is None:
            break
        rows += run_sweep(spec_for(refined_grid(*gap, fine_points), replicates),
                          folder(f"fine{stage}"), workers=workers, progress=progress)
    return locate(rows, n_boot=n_boot, seed=seed), rows


# ---- the sweeps ------------------------------------------------------------------------------


def _lattice_spec(settings: TwinSettings, L: int, boundary: str, seed: int
                  ) -> Callable[[list[float], int], Any]:
    from ..sweep import SweepSpec

    def spec(rhos: list[float], replicates: int) -> Any:
        fixed = {"L": L, "T": settings.T, "rule": "twin", "boundary": boundary,
                 "t_max": float(settings.t_max), "record_every": float(settings.record_every),
                 "x_segregated": X_SEGREGATED}
        return SweepSpec.from_dict({"sweep": {"kind": "lattice.regime", "seed": seed,
                                              "replicates": replicates,
                                              "name": f"twin jamming L={L} {boundary}"},
                                    "fixed": fixed, "grid": {"rho": rhos}})
    return spec


def _graph_spec(settings: TwinSettings, graph: str, L: int, rewire: float, seed: int
                ) -> Callable[[list[float], int], Any]:
    from ..sweep import SweepSpec

    def spec(rhos: list[float], replicates: int) -> Any:
        fixed = {"graph": graph, "L": L, "rewire": float(rewire), "T": settings.T,
                 "t_max": float(settings.t_max), "record_every": float(settings.record_every)}
        return SweepSpec.from_dict({"sweep": {"kind": "graph.twin", "seed": seed,
                                              "replicates": replicates,
                                              "name": f"twin rule on {graph} graph L={L}"},
                                    "fixed": fixed, "grid": {"rho": rhos}})
    return spec


def graph_run(params: Mapping[str, Any], seed: int | None) -> dict[str, Any]:
    """One run of the twin rule on a graph of :mod:`.neighbourhoods` (sweep kind
    ``graph.twin``): the graph (random ones drawn from the run's seed), then the run;
    the regime as for the lattice (frozen; else segregated if the late unlike-pair fraction
    is below 1/4; else mixed, i.e. undecided)."""
    from ..lattice.neighbourhoods import make_graph, simulate_twin
    from .lattice_phases import classify

    rng = np.random.default_rng(seed)
    graph = make_graph(params["graph"], int(params["L"]), rewire=float(params["rewire"]),
                       seed=rng)
    run = simulate_twin(graph, float(params["rho"]), float(params["t_max"]),
                        T=int(params["T"]), record_every=float(params["record_every"]),
                        seed=rng)
    t, x = run.t, run.x
    if t.size < 2:  # frozen at once
        t, x = np.array([0.0, 1e-9]), np.repeat(x, 2)
    reg = classify(t, x, x, run.frozen)  # no s on a graph: the x series stands in for it
    return {"regime": reg.regime, "frozen": int(run.frozen), "t_frozen": run.t_frozen,
            "x_late": reg.x_late, "x_final": float(run.x[-1])}


# ---- the study -------------------------------------------------------------------------------


@dataclass
class TwinJamming:
    """The result of :func:`twin_jamming`: ``data`` holds rho_c over (boundary, L), the
    geometry control over ``geometry``, and the extrapolation in its attrs."""

    data: xr.Dataset

    @property
    def extrapolation(self) -> dict[str, Any]:
        return json.loads(self.data.attrs["extrapolation"])

    def save(self, path: str | os.PathLike[str]) -> Path:
        from ..results import save

        return save(self.data, path)

    def to_dict(self) -> dict[str, Any]:
        ds = self.data
        rows = [{"L": int(L), "boundary": str(b),
                 **{k: float(ds[k].sel(L=L, boundary=b)) for k in
                    ("rho_c", "rho_c_err", "width", "rho_c_interp")},
                 "n_runs": int(ds["n_runs"].sel(L=L, boundary=b)),
                 "undecided": int(ds["undecided"].sel(L=L, boundary=b))}
                for b in ds["boundary"].values for L in ds["L"].values]
        geometry = [{k: (ds[v].values[g].item() if ds[v].dtype.kind != "U"
                         else str(ds[v].values[g]))
                     for k, v in (("graph", "graph"), ("L", "graph_L"), ("rewire", "rewire"),
                                  ("clustering", "clustering"), ("rho_c", "graph_rho_c"),
                                  ("rho_c_err", "graph_rho_c_err"),
                                  ("undecided", "graph_undecided"))}
                    for g in range(ds.sizes["geometry"])]
        return {"rho_c": rows, "extrapolation": self.extrapolation, "geometry": geometry,
                "model_a_rho_c": MODEL_A_RHO_C}

    def summary(self) -> str:
        d = self.to_dict()
        lines = ["Where the twin lattice (T = 3, Moore) jams: rho_c(L), the density at which "
                 "half the runs freeze",
                 "     L   periodic               free"]
        by = {(r["L"], r["boundary"]): r for r in d["rho_c"]}
        for L in sorted({r["L"] for r in d["rho_c"]}):
            cells = []
            for b in ("periodic", "free"):
                r = by.get((L, b))
                cells.append(f"{r['rho_c']:.4f} +- {r['rho_c_err']:.4f}" if r else "-")
            lines.append(f"  {L:4d}   {cells[0]:<21}  {cells[1]}")
        ex = d["extrapolation"]
        if ex.get("rho_inf") is not None:
            lines.append(f"  large L: rho_c = {ex['rho_inf']:.4f} +- {ex['rho_inf_err']:.4f} "
                         f"({ex['form']}; chi2/dof {ex['chi2_dof']:.2f}); "
                         f"Model A: {MODEL_A_RHO_C:.4f}")
        lines.append("  the same rule on other neighbourhoods (clustering C: how closed a "
                     "neighbourhood is)")
        for g in d["geometry"]:
            label = g["graph"] + (f" {g['rewire']:g}" if g["graph"] == "rewired" else "")
            lines.append(f"    {label:<14} L={g['L']:<4d} C={g['clustering']:.3f}  rho_c = "
                         f"{g['rho_c']:.4f} +- {g['rho_c_err']:.4f}")
        undecided = sum(r["undecided"] for r in d["rho_c"])
        lines.append(f"  undecided runs (neither frozen nor segregated at t_max): {undecided}")
        return "\n".join(lines)


def extrapolate(L: np.ndarray, rho_c: np.ndarray, err: np.ndarray, boundary: np.ndarray
                ) -> dict[str, Any]:
    """Fit rho_c(L) = rho_inf + a_edge L^(-b) with one rho_inf and one exponent b for both
    edges and an amplitude a for each (weighted least squares); returns rho_inf and its
    error (the covariance, scaled by chi2/dof when that exceeds 1), b, the amplitudes."""
    from scipy.optimize import curve_fit

    ok = np.isfinite(rho_c) & np.isfinite(err) & (err > 0)
    L, rho_c, err, boundary = L[ok], rho_c[ok], err[ok], boundary[ok]
    kinds = sorted(set(boundary.tolist()))
    if L.size < len(kinds) + 3:
        return {"form": "too few points", "rho_inf": None}
    which = np.array([kinds.index(b) for b in boundary])

    def model(_x: np.ndarray, rho_inf: float, b: float, *amps: float) -> np.ndarray:
        return rho_inf + np.array(amps)[which] * L ** (-b)

    p0 = [float(np.min(rho_c)), 1.0] + [0.0] * len(kinds)
    popt, pcov = curve_fit(model, L, rho_c, p0=p0, sigma=err, absolute_sigma=True,
                           maxfev=20000)
    chi2 = float(np.sum(((model(L, *popt) - rho_c) / err) ** 2))
    dof = max(1, L.size - len(popt))
    scale = max(1.0, chi2 / dof)
    perr = np.sqrt(np.diag(pcov) * scale)
    return {"form": "rho_inf + a L^-b (one rho_inf and b for both edges)",
            "rho_inf": float(popt[0]), "rho_inf_err": float(perr[0]),
            "b": float(popt[1]), "b_err": float(perr[1]),
            "amplitudes": {k: float(popt[2 + i]) for i, k in enumerate(kinds)},
            "chi2_dof": chi2 / dof, "dof": dof}


def twin_jamming(settings: TwinSettings = TWIN, *, seed: int = 2009,
                 out: str | os.PathLike[str] | None = None, workers: int | None = None,
                 progress: bool | None = None) -> TwinJamming:
    """rho_c(L) of the twin preset for every L and edge, the extrapolation, and the geometry
    control (sweep folders under ``out``: ``L{L}-{edge}/`` and ``graph-{name}-L{L}/``)."""
    from ..lattice.neighbourhoods import make_graph
    from ..results import provenance

    settings.validate()
    base = None if out is None else Path(out)

    def sub(name: str) -> Path | None:
        return None if base is None else base / name

    Ls, bnds = list(settings.Ls), list(settings.boundaries)
    fields = ("rho_c", "rho_c_err", "width", "rho_c_interp", "n_runs", "undecided")
    table = {k: np.full((len(bnds), len(Ls)), np.nan) for k in fields}
    for i, b in enumerate(bnds):
        for j, L in enumerate(Ls):
            point, _ = two_stage(_lattice_spec(settings, L, b, seed), settings.coarse,
                                 settings.coarse_replicates, settings.fine_points,
                                 settings.replicates, sub(f"L{L}-{b}"), workers=workers,
                                 progress=progress, seed=seed)
            for k in fields:
                table[k][i, j] = getattr(point, k)
    LL, BB = np.meshgrid(Ls, bnds)
    ex = extrapolate(LL.ravel().astype(float), table["rho_c"].ravel(),
                     table["rho_c_err"].ravel(), BB.ravel())

    geometries = [(g, L, 0.0) for L in settings.geometry_Ls for g in ("blocks", "moore",
                                                                       "random")]
    geometries += [("rewired", settings.geometry_Ls[-1], p) for p in settings.rewire]
    graph_rows = []
    for g, L, p in geometries:
        point, _ = two_stage(_graph_spec(settings, g, L, p, seed), settings.geometry_coarse,
                             settings.coarse_replicates, settings.fine_points,
                             settings.replicates, sub(f"graph-{g}-{p:g}-L{L}"),
                             workers=workers, progress=progress, seed=seed)
        clustering = make_graph(g, L, rewire=p, seed=np.random.default_rng(seed)).clustering()
        graph_rows.append((g, L, p, clustering, point))
    data = {k: (("boundary", "L"), v) for k, v in table.items()}
    data.update({
        "graph": ("geometry", [r[0] for r in graph_rows]),
        "graph_L": ("geometry", [r[1] for r in graph_rows]),
        "rewire": ("geometry", [r[2] for r in graph_rows]),
        "clustering": ("geometry", [r[3] for r in graph_rows]),
        "graph_rho_c": ("geometry", [r[4].rho_c for r in graph_rows]),
        "graph_rho_c_err": ("geometry", [r[4].rho_c_err for r in graph_rows]),
        "graph_width": ("geometry", [r[4].width for r in graph_rows]),
        "graph_undecided": ("geometry", [r[4].undecided for r in graph_rows]),
    })
    attrs = provenance(model="lattice.twin_jamming", parameters=settings.to_dict(), seed=seed,
                       engine="schelling.lattice (numba pairs); lattice.neighbourhoods graphs",
                       extrapolation=json.dumps(ex), model_a_rho_c=MODEL_A_RHO_C)
    ds = xr.Dataset(data, coords={"boundary": bnds, "L": Ls,
                                  "geometry": np.arange(len(graph_rows))}, attrs=attrs)
    return TwinJamming(ds)


# ---- where the twin lattice jams: one value per stated setup (generated on the pages) -----
#: The study's shipped data (docs/images/lattice-phases-twin.nc) and the full report's
#: numbers (docs/data/report.json), under the repository's root.
SHIPPED = Path("docs") / "images" / "lattice-phases-twin.nc"
REPORT = Path("docs") / "data" / "report.json"


def _pm(value: float, err: float) -> str:
    return f"{value:.4f} ± {err:.4f}" if math.isfinite(err) else f"{value:.4f}"


def setups_table(root: str | Path = ".") -> str:
    """Where the twin lattice (T = 3, Moore) jams, one row per setup (city size, edges,
    criterion), from the shipped data: the report's x = 1/4 crossing (its ± adds the runs and
    the interpolation's bias), and the frozen-half points of :func:`twin_jamming` with their
    extrapolation in L. The criteria differ, so the rows are not estimates of one number."""
    root = Path(root)
    rows = ["| setup | criterion | ρ where it jams |", "|---|---|---|"]
    report = root / REPORT
    if report.exists():
        data = json.loads(report.read_text(encoding="utf-8"))
        row = next((r for r in data["rows"] if r["key"] == "lattice_transition"), None)
        if row is not None and row.get("ours_value") is not None:
            settings = json.loads(data["figures"].get("fig1", {}).get("parameters", "{}"))
            rows.append(
                f"| L = {settings.get('lattice_L', '?')}, periodic, t = "
                f"{settings.get('lattice_t_max', '?'):g}, {settings.get('lattice_samples', '?')}"
                f" cities a point, grid step 0.01 (`schelling reproduce`, Fig. 1) | mean x falls "
                f"through 1/4 (linear crossing; ± the runs and the interpolation's bias) | "
                f"{_pm(row['ours_value'], row.get('ours_uncertainty') or math.nan)} |")
    with xr.open_dataset(root / SHIPPED) as ds:
        params = json.loads(ds.attrs["parameters"])
        ext = json.loads(ds.attrs["extrapolation"])
        for boundary in ("periodic", "free"):
            L = 100 if 100 in ds["L"].values else int(ds["L"].values[-1])
            rc = float(ds["rho_c"].sel(boundary=boundary, L=L))
            err = float(ds["rho_c_err"].sel(boundary=boundary, L=L))
            rows.append(f"| L = {L}, {boundary}, t = {params['t_max']:g} | half the runs freeze "
                        f"(logistic fit; ± bootstrap) | {_pm(rc, err)} |")
        Ls = ds["L"].values
        rows.append(f"| L → ∞ (fit over L = {Ls.min()}–{Ls.max()}, both edges, "
                    f"χ²/dof = {ext['chi2_dof']:.2f}) | half the runs freeze | "
                    f"{_pm(ext['rho_inf'], ext['rho_inf_err'])} |")
    return "\n".join(rows) + "\n"
