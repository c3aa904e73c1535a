"""Below the jamming point: how the chance that a finite city unjams falls with its size N.

At a fixed distance delta = rho - rho_c < 0 below the jamming point of eq. (2) (K = 9, T = 3),
a finite city of Model A either unjams (a fluctuation carries it past the bottleneck) or is
absorbed for good (docs/finite-cities.md). Two laws for P_unjam(N) at fixed delta are compared,
by binomial maximum likelihood on the counts of cities that unjam:

- **activation**, an escape over a barrier that grows like N: ``P = A_delta exp(-c_delta N)``,
  with A and c free at every delta (:func:`p_activation`);
- **the Gaussian tail** of the finite-size transition in u = delta N^(1/2), whose width w is
  constant in u and whose midpoint moves like N^(-2/3) in rho:
  ``P = Phi((delta N^(1/2) - a N^(-1/6)) / w)``, with w and a shared by every delta
  (:func:`p_tail`).

The declared grid (:func:`grid`) is one sweep of the kind ``wellmixed.unjamming`` per
(delta, N), with the engine pinned in the recipe, run (resumably) by :func:`compute`.
:func:`summarise` reduces the stored cities to counts per (delta, N) (the shipped
``docs/data/activation.json``); :func:`analysis` fits both laws to those counts and compares
them; :func:`markdown` writes the tables.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SchellingError
from ..seeds import SeedLike, resolve_seed
from ..wellmixed.stochastic import agents_per_type
from . import kinds as _kinds  # noqa: F401  (registers wellmixed.unjamming)

__all__ = [
    "ENGINE", "FULL", "QUICK", "RHO_C_K9_T3", "SEED", "Fit", "Point", "analysis", "compare",
    "compute", "fit_activation", "fit_tail", "grid", "load_summary", "markdown", "matched_N",
    "p_activation", "p_tail", "page_table", "save_summary", "summarise",
]

#: rho_c for K = 9, T = 3, by bisection on eq. (2) to a bracket of 7.5e-10
#: (:func:`schelling.wellmixed.jamming.jamming_point`).
RHO_C_K9_T3 = 0.07961448468
K, T = 9, 3
T_MAX = 1e4
#: The engine every city of the study is drawn with (pinned: each engine draws its own cities
#: from one seed, see :func:`schelling.wellmixed.stochastic.simulate`).
ENGINE = "rejection-free"
SEED = 20261224
#: where the summary of the full run ships
DATA = Path("docs") / "data" / "activation.json"


@dataclass(frozen=True)
class Point:
    """One point of the grid: ``replicates`` cities of N patches at rho = rho_c + delta."""

    delta: float
    N: int
    replicates: int

    def key(self) -> str:
        return f"d{self.delta:+.4f}_N{self.N}"


def matched_N(target: float, delta: float, rho_c: float = RHO_C_K9_T3, *,
              spread: float = 0.04) -> int:
    """The city size within ``spread`` of ``target`` whose realised vacancy density
    1 - 2 round((1 - rho)/2 N K)/(N K) lies closest to rho_c + delta (at N = 100 the
    realised density moves in steps of 2/(N K) = 2.2e-3, comparable to delta itself)."""
    lo, hi = max(2, math.floor(target * (1 - spread))), math.ceil(target * (1 + spread))
    rho = rho_c + delta

    def miss(N: int) -> float:
        return abs(1.0 - 2.0 * agents_per_type(N, K, rho) / (N * K) - rho)

    return min(range(lo, hi + 1), key=lambda N: (miss(N), abs(N - target)))


def _line(delta: float, N_min: float, N_max: float, planned: Sequence[int]) -> list[Point]:
    targets = np.geomspace(N_min, N_max, len(planned))
    return [Point(delta, matched_N(float(n), delta), int(r)) for n, r in zip(targets, planned)]


#: The full grid: three distances below rho_c, each over a factor 32 in N (1.5 decades),
#: 7 sizes each. Cities per point: planned (from the probit law of docs/finite-cities.md,
#: w = 0.105 and midpoint 0.17 N^(-2/3) in rho) to expect at least ~15 cities that unjam
#: where P_unjam > 2e-3, between 3000 and 8000 per point. The plan sets only the counts;
#: the analysis never uses it.
FULL: tuple[Point, ...] = (
    *_line(-0.006, 100, 3200, (3000, 3000, 3000, 3000, 3000, 7000, 8000)),
    *_line(-0.004, 200, 6400, (3000, 3000, 3000, 3000, 3000, 4000, 8000)),
    *_line(-0.0025, 500, 17500, (3000, 3000, 3000, 3000, 3000, 4000, 8000)),
)
#: A small grid with the same structure (under two minutes on two cores).
QUICK: tuple[Point, ...] = (
    *_line(-0.006, 100, 1000, (300, 300, 300)),
    *_line(-0.004, 200, 2000, (300, 300, 300)),
)


def _points(quick: bool, points: Sequence[Point] | None) -> tuple[Point, ...]:
    chosen = tuple(points) if points is not None else (QUICK if quick else FULL)
    if not chosen:
        raise SchellingError("the grid needs at least one point")
    for p in chosen:
        if not isinstance(p, Point):
            raise SchellingError(f"grid points must be Point(delta, N, replicates); got {p!r}")
        if not (-RHO_C_K9_T3 < p.delta < 0):
            raise SchellingError(f"delta must lie in (-rho_c, 0) (below the jamming point); "
                                 f"got delta={p.delta}")
        if isinstance(p.N, bool) or not isinstance(p.N, int) or p.N < 2:
            raise SchellingError(f"N must be an integer >= 2; got N={p.N!r}")
        if isinstance(p.replicates, bool) or not isinstance(p.replicates, int) \
                or p.replicates < 1:
            raise SchellingError(f"replicates must be a positive integer; got {p.replicates!r}")
    if len({(p.delta, p.N) for p in chosen}) != len(chosen):
        raise SchellingError("the grid repeats a (delta, N) point")
    return chosen


def grid(*, quick: bool = False, seed: SeedLike = SEED, engine: str = ENGINE,
         points: Sequence[Point] | None = None) -> dict[str, Any]:
    """The declared grid: one :class:`~schelling.sweep.SweepSpec` of the kind
    ``wellmixed.unjamming`` per (delta, N), keyed by :meth:`Point.key` (the sub-folder it runs
    into). Every sweep has the same seed (each city's seed is drawn from it, its parameters and
    its replicate number), ``predict=False`` (no eq. (2) integration), t_max = 1e4 and the
    engine pinned in its fixed parameters, so the recipe records it."""
    from ..sweep import SweepSpec

    seed = resolve_seed(seed)
    out = {}
    for p in _points(quick, points):
        data = {"sweep": {"kind": "wellmixed.unjamming", "replicates": p.replicates,
                          "seed": seed, "name": f"activation below rho_c, {p.key()}"},
                "fixed": {"K": K, "T": T, "N": p.N, "t_max": T_MAX, "predict": False,
                          "engine": engine},
                "grid": {"rho": [round(RHO_C_K9_T3 + p.delta, 12)]}}
        out[p.key()] = SweepSpec.from_dict(data)
    return out


def compute(out: str | Path, *, quick: bool = False, seed: SeedLike = SEED,
            engine: str = ENGINE, points: Sequence[Point] | None = None,
            workers: int | None = 2, progress: bool | None = None) -> dict[str, Any]:
    """Run (or resume) every sweep of :func:`grid` into ``out/<key>`` and return
    :func:`summarise` of the folder. A rerun skips every city already stored; a grid with
    more replicates at a point extends it (the first cities are the same)."""
    from ..sweep import run

    root = Path(out)
    specs = grid(quick=quick, seed=seed, engine=engine, points=points)
    for key, spec in specs.items():
        status = run(spec, root / key, workers=workers, progress=progress)
        if status.failed:
            raise SchellingError(f"{status.failed} cities of {root / key} failed; see "
                                 "`schelling sweep status` there")
    return summarise(root, keys=list(specs))


def summarise(out: str | Path, keys: Sequence[str] | None = None) -> dict[str, Any]:
    """Counts per (delta, N) from the sweep folders under ``out``: cities, unjammed, absorbed,
    undecided (still jammed at t_max), the realised vacancy density, the median unjamming time
    of the cities that unjam and the median absorption time; with the recipe's engine, seed,
    t_max, criterion and the package version that ran the cities."""
    from ..sweep.collection import build

    root = Path(out)
    if not root.is_dir():
        raise SchellingError(f"no sweep folder {root}: run the study there first")
    keys = sorted(p.name for p in root.iterdir() if (p / "sweep.json").exists()) \
        if keys is None else list(keys)
    if not keys:
        raise SchellingError(f"no sweep folder under {root}")
    rows, meta = [], set()
    versions: set[str] = set()
    for key in keys:
        table, _, prov = build(root / key)
        sweep = prov["sweep"]
        fixed = sweep["fixed"]
        done = table[table["status"] == "done"]
        fate = done["fate"].astype(str).to_numpy()
        unj = done["unjamming_time"].to_numpy(dtype=float)[fate == "unjammed"]
        t_abs = done["absorption_time"].to_numpy(dtype=float)[fate == "absorbed"]
        rho = float(sweep["grid"]["rho"][0])
        rho_eff = np.unique(np.round(done["rho_effective"].to_numpy(dtype=float), 14))
        if rho_eff.size != 1:
            raise SchellingError(f"{root / key}: cities at one rho must share one rho_eff")
        rows.append({
            "delta": round(rho - RHO_C_K9_T3, 10), "N": int(fixed["N"]), "rho": rho,
            "rho_effective": float(rho_eff[0]),
            "delta_effective": float(rho_eff[0]) - RHO_C_K9_T3,
            "cities": len(done), "unjammed": int((fate == "unjammed").sum()),
            "absorbed": int((fate == "absorbed").sum()),
            "undecided": int((fate == "jammed").sum()),
            "failed": int(len(table) - len(done)),
            "median_unjamming_time": float(np.median(unj)) if unj.size else None,
            "median_absorption_time": float(np.median(t_abs)) if t_abs.size else None,
        })
        meta.add(json.dumps({"engine": fixed.get("engine", "auto"), "seed": sweep["sweep"]["seed"],
                             "t_max": float(fixed["t_max"]), "K": fixed.get("K", K),
                             "T": fixed.get("T", T), "predict": fixed.get("predict", True),
                             "criterion": {k: fixed.get(k, d) for k, d in
                                           (("lower", 0.25), ("upper", 0.40),
                                            ("settled", 0.10))}}, sort_keys=True))
        versions.update(prov["task_versions"])
    if len(meta) != 1:
        raise SchellingError(f"the sweeps under {root} differ in engine, seed or t_max")
    rows.sort(key=lambda r: (r["delta"], r["N"]))
    return {"study": "activation below rho_c", "rho_c": RHO_C_K9_T3, **json.loads(meta.pop()),
            "schelling_version": sorted(versions),
            "recipe": "schelling.studies.activation.compute(out, seed=SEED, engine=ENGINE)",
            "points": rows}


def save_summary(summary: dict[str, Any], path: str | Path) -> Path:
    """Write the summary as JSON (sorted keys, one point a line)."""
    path = Path(path)
    head = {k: v for k, v in summary.items() if k != "points"}
    lines = [json.dumps(r, sort_keys=True) for r in summary["points"]]
    text = json.dumps(head, sort_keys=True, indent=1)[:-2] + ',\n "points": [\n  ' + \
        ",\n  ".join(lines) + "\n ]\n}\n"
    json.loads(text)  # the file must read back
    path.write_text(text, encoding="utf-8")
    return path


def load_summary(path: str | Path) -> dict[str, Any]:
    """Read a summary written by :func:`save_summary`."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise SchellingError(f"cannot read the activation summary {path}: {exc}") from None
    if "points" not in data:
        raise SchellingError(f"{path} is not an activation summary (no 'points')")
    return data


# ----------------------------------------------------------------------------------------
# the two laws
# ----------------------------------------------------------------------------------------
#: the midpoint of the transition moves like N^(-2/3) in rho, so like N^(-1/6) in u
MIDPOINT_POWER = -1.0 / 6.0


def p_activation(theta: Sequence[float], N: np.ndarray) -> np.ndarray:
    """Activation at one delta: ``P = A exp(-c N)``, ``theta = (ln A, c)`` (c per 1000
    patches), capped just below 1."""
    lnA, c = theta
    return np.exp(np.minimum(lnA - c * np.asarray(N, dtype=float) / 1000.0, -1e-12))


def _tail_z(theta: Sequence[float], delta: np.ndarray, N: np.ndarray) -> np.ndarray:
    w, a = theta
    N = np.asarray(N, dtype=float)
    return (np.asarray(delta, dtype=float) * np.sqrt(N) - a * N ** MIDPOINT_POWER) / w


def p_tail(theta: Sequence[float], delta: np.ndarray, N: np.ndarray) -> np.ndarray:
    """The Gaussian tail of the transition: ``P = Phi((delta N^(1/2) - a N^(-1/6)) / w)``,
    ``theta = (w, a)`` shared by every delta (delta: the realised rho_eff - rho_c)."""
    from scipy.special import ndtr

    return ndtr(_tail_z(theta, delta, N))


def _nll(k: np.ndarray, n: np.ndarray, logp: np.ndarray, logq: np.ndarray) -> float:
    """Binomial negative log-likelihood (without the constant ln C(n, k))."""
    return float(-np.sum(k * logp + (n - k) * logq))


def _nll_saturated(k: np.ndarray, n: np.ndarray) -> float:
    p = k / n
    with np.errstate(divide="ignore", invalid="ignore"):
        return _nll(k, n, np.where(k > 0, np.log(p), 0.0), np.where(k < n, np.log1p(-p), 0.0))


@dataclass(frozen=True)
class Fit:
    """A maximum-likelihood fit: parameter values and Fisher standard errors, the negative
    log-likelihood, the fitted probabilities, and its goodness of fit (deviance G^2 against
    the saturated model, Pearson chi^2, degrees of freedom, asymptotic p-values)."""

    model: str
    names: tuple[str, ...]
    values: np.ndarray
    errors: np.ndarray
    nll: float
    p: np.ndarray
    deviance: float
    pearson: float
    dof: int

    @property
    def n_params(self) -> int:
        return len(self.values)

    @property
    def aic(self) -> float:
        return 2.0 * self.nll + 2.0 * self.n_params

    def gof_p(self, which: str = "deviance") -> float:
        from scipy.stats import chi2

        x = self.deviance if which == "deviance" else self.pearson
        return float(chi2.sf(x, self.dof)) if self.dof > 0 else math.nan


def _binomial_nll(k: np.ndarray, n: np.ndarray, p: np.ndarray) -> float:
    p = np.clip(p, 1e-300, 1.0 - 1e-16)
    return _nll(k, n, np.log(p), np.log1p(-p))


def _score_fit(model: Any, theta0: Sequence[float], k: np.ndarray, n: np.ndarray,
               valid: Any = None) -> np.ndarray:
    """Maximise the binomial likelihood of ``p, dp/dtheta = model(theta)`` by Fisher scoring
    (Newton's method with the expected information), halving a step until the likelihood
    rises; Nelder-Mead from the end point if scoring stalls."""
    theta = np.asarray(theta0, dtype=float)
    ok = (lambda th: True) if valid is None else valid
    p, grad = model(theta)
    f = _binomial_nll(k, n, p)
    for _ in range(200):
        weight = n / np.clip(p * (1.0 - p), 1e-300, None)
        score = grad.T @ ((k - n * p) / np.clip(p * (1.0 - p), 1e-300, None))
        info = (grad * weight[:, None]).T @ grad
        try:
            step = np.linalg.solve(info, score)
        except np.linalg.LinAlgError:
            break
        for _halving in range(40):
            trial = theta + step
            if ok(trial):
                p_t, g_t = model(trial)
                f_t = _binomial_nll(k, n, p_t)
                if f_t <= f:
                    break
            step = step / 2.0
        else:
            break
        converged = f - f_t < 1e-11 and np.all(np.abs(step) < 1e-9 * (1 + np.abs(theta)))
        theta, p, grad, f = trial, p_t, g_t, f_t
        if converged:
            return theta
    from scipy.optimize import minimize

    def nll(th: np.ndarray) -> float:
        return _binomial_nll(k, n, model(th)[0]) if ok(th) else math.inf

    res = minimize(nll, theta, method="Nelder-Mead",
                   options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 20000})
    return res.x if res.fun <= f else theta


def _fisher_errors(grad: np.ndarray, p: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Standard errors from the expected Fisher information of binomial counts,
    I = sum_i n_i / (p_i (1 - p_i)) dp_i/dtheta dp_i/dtheta^T (grad: points x params)."""
    weight = n / np.clip(p * (1.0 - p), 1e-300, None)
    info = (grad * weight[:, None]).T @ grad
    try:
        cov = np.linalg.inv(info)
    except np.linalg.LinAlgError:
        return np.full(grad.shape[1], math.nan)
    return np.sqrt(np.clip(np.diag(cov), 0.0, None))


def _gof(k: np.ndarray, n: np.ndarray, p: np.ndarray, nll: float) -> tuple[float, float]:
    expected = n * p
    pearson = float(np.sum((k - expected) ** 2 / np.clip(expected * (1 - p), 1e-300, None)))
    return 2.0 * (nll - _nll_saturated(k, n)), pearson


def fit_activation(groups: np.ndarray, N: np.ndarray, k: np.ndarray, n: np.ndarray) -> Fit:
    """Maximum-likelihood fit of ``P = A_g exp(-c_g N)``, A and c free in every group g (one
    group per delta). Parameters ``lnA[g]``, ``c[g]`` (c per 1000 patches), in the order of
    ``np.unique(groups)``."""
    groups, N, k, n = (np.asarray(v) for v in (groups, N, k, n))
    k, n, N = k.astype(float), n.astype(float), N.astype(float)
    names, values, errors = [], [], []
    p = np.empty_like(k)
    for g in np.unique(groups):
        sel = groups == g
        Ng, kg, ng = N[sel], k[sel], n[sel]
        y = np.log((kg + 0.5) / (ng + 1.0))
        if np.unique(Ng).size > 1:
            slope, icpt = np.polyfit(Ng / 1000.0, y, 1)
        else:  # one size: the law is not identified (singular information, NaN errors)
            slope, icpt = 0.0, float(y.mean())

        def model(th: np.ndarray, Ng: np.ndarray = Ng) -> tuple[np.ndarray, np.ndarray]:
            pg = p_activation(th, Ng)
            return pg, np.column_stack([pg, -Ng / 1000.0 * pg])

        th = _score_fit(model, (icpt, -slope), kg, ng)
        pg, grad = model(th)
        p[sel] = pg
        names += [f"lnA[{g:g}]", f"c[{g:g}]"]
        values += list(th)
        errors += list(_fisher_errors(grad, pg, ng))
    logp = np.log(p)
    nll = _nll(k, n, logp, np.log1p(-p))
    dev, pearson = _gof(k, n, p, nll)
    return Fit("activation", tuple(names), np.array(values), np.array(errors), nll, p, dev,
               pearson, int(k.size - len(values)))


def fit_tail(delta: np.ndarray, N: np.ndarray, k: np.ndarray, n: np.ndarray,
             start: Sequence[float] = (0.105, 0.17)) -> Fit:
    """Maximum-likelihood fit of ``P = Phi((delta N^(1/2) - a N^(-1/6)) / w)`` with one w and
    one a for every point (``delta``: each point's realised rho_eff - rho_c)."""
    from scipy.special import log_ndtr, ndtr

    delta, N, k, n = (np.asarray(v, dtype=float) for v in (delta, N, k, n))

    def model(th: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        z = _tail_z(th, delta, N)
        phi = np.exp(-0.5 * z * z) / math.sqrt(2.0 * math.pi)
        return ndtr(z), np.column_stack([-phi * z / th[0], -phi * N ** MIDPOINT_POWER / th[0]])

    th = _score_fit(model, start, k, n, valid=lambda th: th[0] > 0)
    p, grad = model(th)
    z = _tail_z(th, delta, N)
    nll = _nll(k, n, log_ndtr(z), log_ndtr(-z))
    dev, pearson = _gof(k, n, p, nll)
    return Fit("Gaussian tail", ("w", "a"), th, _fisher_errors(grad, p, n), nll, p, dev,
               pearson, int(k.size - 2))


def _arrays(points: Sequence[dict[str, Any]]) -> dict[str, np.ndarray]:
    return {"group": np.array([p["delta"] for p in points], dtype=float),
            "delta": np.array([p["delta_effective"] for p in points], dtype=float),
            "N": np.array([p["N"] for p in points], dtype=float),
            "k": np.array([p["unjammed"] for p in points], dtype=float),
            "n": np.array([p["cities"] for p in points], dtype=float)}


def _fit_both(d: dict[str, np.ndarray], k: np.ndarray) -> tuple[Fit, Fit]:
    return (fit_activation(d["group"], d["N"], k, d["n"]),
            fit_tail(d["delta"], d["N"], k, d["n"]))


def compare(points: Sequence[dict[str, Any]], *, bootstrap: int = 200,
            seed: int = 1) -> dict[str, Any]:
    """Fit both laws to the counts and compare them.

    ``D = nll(activation) - nll(tail)``: positive where the tail describes the counts better;
    ``delta_aic = AIC(activation) - AIC(tail)`` adds the parameter counts. The laws are not
    nested, so D is calibrated by parametric bootstrap (Cox's test): counts are drawn
    ``bootstrap`` times from each fitted law, both laws are refitted, and
    ``p_if_tail`` = P(D* <= D | the tail is true), ``p_if_activation`` = P(D* >= D | activation
    is true) (each with the +1 rule). The bootstrap also gives each law's goodness-of-fit
    p-value from its deviance (``p_gof_boot``), which the asymptotic chi^2 law gives only
    roughly when expected counts are small.
    """
    d = _arrays(points)
    act, tail = _fit_both(d, d["k"])
    D = act.nll - tail.nll
    out: dict[str, Any] = {"activation": act, "tail": tail, "D": D,
                           "delta_aic": act.aic - tail.aic, "bootstrap": int(bootstrap)}
    if bootstrap > 0:
        rng = np.random.default_rng(seed)
        n = d["n"].astype(np.int64)
        sims: dict[str, dict[str, list[float]]] = {}
        for name, truth in (("tail", tail), ("activation", act)):
            Ds, dev_self = [], []
            for _ in range(bootstrap):
                kb = rng.binomial(n, truth.p).astype(float)
                a_b, t_b = _fit_both(d, kb)
                Ds.append(a_b.nll - t_b.nll)
                dev_self.append((t_b if name == "tail" else a_b).deviance)
            sims[name] = {"D": Ds, "deviance": dev_self}
        Dt, Da = np.array(sims["tail"]["D"]), np.array(sims["activation"]["D"])
        out["p_if_tail"] = float((1 + np.sum(Dt <= D)) / (bootstrap + 1))
        out["p_if_activation"] = float((1 + np.sum(Da >= D)) / (bootstrap + 1))
        out["p_gof_boot"] = {
            "tail": float((1 + np.sum(np.array(sims["tail"]["deviance"]) >= tail.deviance))
                          / (bootstrap + 1)),
            "activation": float((1 + np.sum(np.array(sims["activation"]["deviance"])
                                            >= act.deviance)) / (bootstrap + 1))}
        out["D_if_tail"] = [float(np.percentile(Dt, q)) for q in (2.5, 50, 97.5)]
        out["D_if_activation"] = [float(np.percentile(Da, q)) for q in (2.5, 50, 97.5)]
    return out


# ----------------------------------------------------------------------------------------
# from the stored results to tables
# ----------------------------------------------------------------------------------------
def _c_power(groups: np.ndarray, c: np.ndarray, se: np.ndarray) -> dict[str, float]:
    """Weighted least squares ln c = ln kappa + s ln|delta| over the groups (s: how the
    activation rate's N-coefficient scales with the distance to rho_c)."""
    ok = np.isfinite(se) & (c > 0) & (se > 0)
    if ok.sum() < 2:
        return {"s": math.nan, "s_se": math.nan, "s_se_scaled": math.nan, "chi2": math.nan,
                "dof": 0}
    x, y, sy = np.log(np.abs(groups[ok])), np.log(c[ok]), se[ok] / c[ok]
    A = np.column_stack([np.ones_like(x), x]) / sy[:, None]
    coef, *_ = np.linalg.lstsq(A, y / sy, rcond=None)
    cov = np.linalg.inv(A.T @ A)
    chi2 = float(np.sum(((y - coef[0] - coef[1] * x) / sy) ** 2))
    dof = int(ok.sum() - 2)
    se = float(math.sqrt(cov[1, 1]))
    # the error scaled by the scatter about the power law, where that exceeds the errors
    scaled = se * math.sqrt(max(chi2 / dof, 1.0)) if dof > 0 else math.nan
    return {"s": float(coef[1]), "s_se": se, "s_se_scaled": scaled, "chi2": chi2, "dof": dof}


def _leave_one_out(points: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """delta AIC (activation - tail) with each point left out in turn: how much the verdict
    rests on one point."""
    out = []
    for i, p in enumerate(points):
        rest = [q for j, q in enumerate(points) if j != i]
        if len({q["delta"] for q in rest}) < len({q["delta"] for q in points}):
            continue  # leaving out a distance's only point changes the activation law itself
        d = _arrays(rest)
        act, tail = _fit_both(d, d["k"])
        out.append({"delta": p["delta"], "N": p["N"], "delta_aic": act.aic - tail.aic})
    return out


def analysis(summary: dict[str, Any], *, bootstrap: int = 200, seed: int = 1
             ) -> dict[str, Any]:
    """The tables of the study from its summary (:func:`summarise` or the shipped JSON).

    ``rows``: one dict per (delta, N): the counts, P_unjam with its Wilson interval, both
    laws' fitted P, the median times. ``fits``: one dict per law: parameters with Fisher errors,
    deviance and Pearson chi^2 with their degrees of freedom and p-values, AIC.
    ``comparison``: D, delta AIC and the bootstrap p-values (:func:`compare`). ``c_scaling``:
    the activation fit's c against |delta|, and the c the fitted tail's own probabilities give
    under the activation law (what the tail predicts for c over the same sizes)."""
    from ..wellmixed.unjamming import proportion_ci

    points = summary["points"]
    if not points:
        raise SchellingError("the summary holds no point")
    cmp_ = compare(points, bootstrap=bootstrap, seed=seed)
    act, tail = cmp_["activation"], cmp_["tail"]
    rows = []
    for i, p in enumerate(points):
        e = proportion_ci(int(p["unjammed"]), int(p["cities"]))
        rows.append({"delta": p["delta"], "N": p["N"], "delta_effective": p["delta_effective"],
                     "cities": p["cities"], "unjammed": p["unjammed"],
                     "absorbed": p["absorbed"], "undecided": p["undecided"],
                     "p_unjam": e.value, "p_lo": e.lo, "p_hi": e.hi,
                     "p_activation": float(act.p[i]), "p_tail": float(tail.p[i]),
                     "residual_activation": _residual(p, float(act.p[i])),
                     "residual_tail": _residual(p, float(tail.p[i])),
                     "median_unjamming_time": p.get("median_unjamming_time"),
                     "median_absorption_time": p.get("median_absorption_time")})
    fits = []
    for f in (act, tail):
        fits.append({"model": f.model, "params": dict(zip(f.names, f.values.tolist())),
                     "errors": dict(zip(f.names, f.errors.tolist())), "n_params": f.n_params,
                     "nll": f.nll, "deviance": f.deviance, "pearson": f.pearson, "dof": f.dof,
                     "p_deviance": f.gof_p("deviance"), "p_pearson": f.gof_p("pearson"),
                     "p_deviance_boot": cmp_.get("p_gof_boot", {}).get(
                         "tail" if f is tail else "activation"),
                     "aic": f.aic})
    d = _arrays(points)
    groups = np.unique(d["group"])
    c = act.values[1::2]
    c_se = act.errors[1::2]
    implied = fit_activation(d["group"], d["N"], d["n"] * tail.p, d["n"]).values[1::2]
    comparison = {k: v for k, v in cmp_.items() if k not in ("activation", "tail")}
    comparison["leave_one_out"] = _leave_one_out(points)
    return {"rows": rows, "fits": fits, "comparison": comparison,
            "c_scaling": {"delta": groups.tolist(), "c": c.tolist(), "c_se": c_se.tolist(),
                          "c_from_tail": implied.tolist(), **_c_power(groups, c, c_se)},
            "engine": summary.get("engine"), "seed": summary.get("seed"),
            "schelling_version": summary.get("schelling_version")}


def _residual(point: dict[str, Any], p: float) -> float:
    """Pearson residual (k - n p) / sqrt(n p (1 - p)) of one point under a fitted law."""
    n, k = float(point["cities"]), float(point["unjammed"])
    return (k - n * p) / math.sqrt(n * p * (1.0 - p))


def _g(x: float | None, digits: int = 2) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x:.{digits}g}"


def _pm(value: float, error: float, digits: int) -> str:
    return f"{value:.{digits}f} ± {error:.{digits}f}"


def markdown(result: dict[str, Any]) -> str:
    """The study's tables in Markdown: the counts and both laws' P per (delta, N), then the
    fits and their comparison."""
    lines = ["| ρ − ρ_c | N | cities | unjammed | absorbed | undecided | P_unjam [95%] "
             "| activation fit (residual) | tail fit (residual) | median t: unjam / absorbed |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in result["rows"]:
        lines.append(
            f"| {r['delta']:g} | {r['N']} | {r['cities']} | {r['unjammed']} | "
            f"{r['absorbed']} | {r['undecided']} | {_g(r['p_unjam'])} "
            f"[{_g(r['p_lo'])}, {_g(r['p_hi'])}] | {_g(r['p_activation'])} "
            f"({r['residual_activation']:+.1f}) | {_g(r['p_tail'])} "
            f"({r['residual_tail']:+.1f}) | {_g(r['median_unjamming_time'], 3)} / "
            f"{_g(r['median_absorption_time'], 3)} |")
    lines += ["", "| law | parameters (Fisher errors) | deviance G² / dof (p) "
              "| Pearson χ² / dof (p) | bootstrap p of G² | AIC |", "|---|---|---|---|---|---|"]
    aic0 = min(f["aic"] for f in result["fits"])
    for f in result["fits"]:
        if f["model"] == "activation":
            groups = sorted({n.split("[")[1].rstrip("]") for n in f["params"]}, key=float)
            par = "; ".join(
                f"{g}: c = {_pm(f['params'][f'c[{g}]'], f['errors'][f'c[{g}]'], 2)}, "
                f"ln A = {_pm(f['params'][f'lnA[{g}]'], f['errors'][f'lnA[{g}]'], 2)}"
                for g in groups) + " (c per 1000 patches)"
        else:
            par = (f"w = {_pm(f['params']['w'], f['errors']['w'], 4)}, "
                   f"a = {_pm(f['params']['a'], f['errors']['a'], 3)}")
        boot = f.get("p_deviance_boot")
        lines.append(f"| {f['model']} ({f['n_params']} parameters) | {par} | "
                     f"{f['deviance']:.1f} / {f['dof']} ({f['p_deviance']:.2g}) | "
                     f"{f['pearson']:.1f} / {f['dof']} ({f['p_pearson']:.2g}) | "
                     f"{_g(boot)} | {f['aic'] - aic0:+.1f} |")
    c = result["comparison"]
    lines += ["", f"ΔAIC = AIC(activation) − AIC(tail) = {c['delta_aic']:.1f}; "
              f"D = ln L(tail) − ln L(activation) = {c['D']:.2f}."]
    loo = c.get("leave_one_out") or []
    if loo:
        lo, hi = min(loo, key=lambda r: r["delta_aic"]), max(loo, key=lambda r: r["delta_aic"])
        lines.append(f"Leaving out one point at a time, ΔAIC runs from {lo['delta_aic']:.1f} "
                     f"(without ρ − ρ_c = {lo['delta']:g}, N = {lo['N']}) to "
                     f"{hi['delta_aic']:.1f} (without ρ − ρ_c = {hi['delta']:g}, "
                     f"N = {hi['N']}).")
    if c.get("bootstrap"):
        lines.append(
            f"Parametric bootstrap ({c['bootstrap']} draws from each fitted law): "
            f"D would be {c['D_if_tail'][1]:.2f} [{c['D_if_tail'][0]:.2f}, "
            f"{c['D_if_tail'][2]:.2f}] if the tail were true (p = {c['p_if_tail']:.3g} for "
            f"D this low) and {c['D_if_activation'][1]:.2f} [{c['D_if_activation'][0]:.2f}, "
            f"{c['D_if_activation'][2]:.2f}] if activation were true (p = "
            f"{c['p_if_activation']:.3g} for D this high).")
    s = result["c_scaling"]
    cs = ", ".join(f"{d:g}: {c_:.3g} ± {e:.2g} (tail: {t:.3g})" for d, c_, e, t in
                   zip(s["delta"], s["c"], s["c_se"], s["c_from_tail"]))
    lines.append(f"Activation rate c per 1000 patches by ρ − ρ_c: {cs}; c ∝ |ρ − ρ_c|^s with "
                 f"s = {s['s']:.2f} ± {s['s_se']:.2f} (χ² = {s['chi2']:.1f} for {s['dof']} "
                 f"dof; ± {_g(s['s_se_scaled'])} with the error scaled by √(χ²/dof)).")
    return "\n".join(lines) + "\n"


def page_table(root: str | Path = ".") -> str:
    """The Markdown of the shipped summary (``docs/data/activation.json`` under ``root``), as
    docs/finite-cities.md shows it (bootstrap of 200 draws, seed 1)."""
    return markdown(analysis(load_summary(Path(root) / DATA)))
