"""Patterns of Model B on graphs of patches at Fig. 4's parameters (rho = 0.1, tau = 0.45,
kappa = 0.1): the fastest linear rate on three tori, what the pattern becomes after the linear
phase on a square torus, and the base state and fastest mode on Chicago's map.

1. **Rates**: exact runs from the base state (eq. P2; agents placed at
   its occupancy with random types, so the only perturbation is the K^(-1/2) noise of the
   draw) on the square, triangular and hexagonal tori; the growth rate of <|zeta|> fitted per
   run, mean +- s.e. over runs, against the fastest rate of the linear theory (eq. P3) and the
   linear theory's own fit from each run's start over the same window.
2. **After the linear phase**: on a square torus, the staggered order
   parameter (:func:`staggered_order`), the peak of the structure factor
   (:func:`structure_factor`) and the domain size of the staggered field
   (:func:`domain_size`) against time, with a power-law fit of the domain size
   (:func:`coarsening_exponent`).
3. **Chicago** (:func:`measure_chicago`): the base state's occupancy and the fastest mode of
   the linear theory: its rate, its field and the areas where it is largest.

Each exact run is one task of the sweep kind ``patches.simulate`` (:func:`run_one`, registered
in :mod:`.kinds`); :func:`compute` runs the two sweeps of :func:`sweep_specs` through the sweep
runner and returns the summary shipped as ``docs/data/patch-patterns.json``;
:func:`markdown` writes its tables.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SchellingError
from . import kinds as _kinds  # noqa: F401  (registers patches.simulate)

__all__ = ["DATA", "FRACTIONS", "FULL", "QUICK", "SEED", "coarsening_exponent", "compute",
           "domain_size", "load_summary", "markdown", "measure_chicago", "page_tables",
           "run_one", "staggered_order", "structure_factor", "sweep_specs", "tables"]

RHO, TAU, KAPPA = 0.1, 0.45, 0.1
SEED = 20261224
DATA = Path("docs") / "data" / "patch-patterns.json"

#: The full run: rates on 6x6 tori at K = 1e6 (6 runs each); the late pattern on a 24x24
#: square torus at K = 1e4 (4 runs to t = 60).
FULL: dict[str, Any] = {"rate_graphs": ("square:6x6", "triangular:6x6", "hexagonal:6x6"),
                        "rate_K": 10**6, "rate_replicates": 6, "rate_t_max": 12.0,
                        "order_graph": (24, 24), "order_K": 10**4, "order_replicates": 4,
                        "order_t_max": 60.0, "order_dt": 0.5}
#: A tiny preset (seconds).
QUICK: dict[str, Any] = {"rate_graphs": ("square:4x4", "triangular:4x4", "hexagonal:4x4"),
                         "rate_K": 10**4, "rate_replicates": 3, "rate_t_max": 6.0,
                         "order_graph": (6, 6), "order_K": 10**3, "order_replicates": 2,
                         "order_t_max": 10.0, "order_dt": 0.5}


# ----------------------------------------------------------------------------------------
# the analysis of one field zeta_i on an N x M square torus (patch (x, y) = number x*M + y)
# ----------------------------------------------------------------------------------------
def _grid(zeta: Any, N: int, M: int) -> np.ndarray:
    z = np.asarray(zeta, dtype=float)
    if z.shape[-1] != N * M:
        raise SchellingError(f"a field on an {N}x{M} torus needs {N * M} values; "
                             f"got {z.shape[-1]}")
    return z.reshape(*z.shape[:-1], N, M)


def _sign(N: int, M: int) -> np.ndarray:
    x, y = np.meshgrid(np.arange(N), np.arange(M), indexing="ij")
    return np.where((x + y) % 2 == 0, 1.0, -1.0)


def staggered_order(zeta: Any, N: int, M: int) -> float:
    """``m_s = |mean((-1)^(x+y) zeta)| / mean|zeta|``: 1 for a perfect checkerboard, near
    ``1/sqrt(NM)`` for independent random signs (needs N and M even to be exact)."""
    z = _grid(zeta, N, M)
    scale = np.abs(z).mean()
    return float(abs((_sign(N, M) * z).mean()) / scale) if scale > 0 else math.nan


def structure_factor(zeta: Any, N: int, M: int) -> dict[str, float]:
    """The structure factor ``S(k) = |sum_x zeta_x e^(-i k.x)|^2 / (NM)`` of the field less its
    mean (the 2D FFT on the torus): its peak's wavevector ``(kx, ky)`` in [0, pi] (folded by
    the symmetry S(k) = S(-k)), its height, and its share of sum_k S(k)."""
    z = _grid(zeta, N, M)
    z = z - z.mean()
    S = np.abs(np.fft.fft2(z)) ** 2 / (N * M)
    total = S.sum()
    i, j = np.unravel_index(int(np.argmax(S)), S.shape)
    kx, ky = 2 * math.pi * i / N, 2 * math.pi * j / M
    kx, ky = min(kx, 2 * math.pi - kx), min(ky, 2 * math.pi - ky)
    return {"kx": kx, "ky": ky, "S_peak": float(S[i, j]),
            "peak_share": float(S[i, j] / total) if total > 0 else math.nan}


def domain_size(zeta: Any, N: int, M: int) -> float:
    """The mean linear size of the checkerboard's domains: ``1 / w`` with ``w`` the fraction of
    nearest-neighbour bonds across which the staggered field ``(-1)^(x+y) zeta`` changes sign
    (a domain wall). ``inf`` for one domain; 1 where every bond is a wall (stripes of
    ``zeta`` along a lattice direction give w = 1/2)."""
    phi = np.sign(_sign(N, M) * _grid(zeta, N, M))
    walls = (phi != np.roll(phi, 1, axis=0)).sum() + (phi != np.roll(phi, 1, axis=1)).sum()
    w = walls / (2.0 * N * M)
    return float(1.0 / w) if w > 0 else math.inf


def coarsening_exponent(t: Any, L: Any) -> dict[str, float]:
    """Least-squares slope of ``ln L`` against ``ln t`` (the exponent of ``L ~ t^z``) with its
    standard error, over the finite points with L > 0; NaN with fewer than three."""
    t, L = np.asarray(t, float), np.asarray(L, float)
    ok = np.isfinite(L) & (L > 0) & (t > 0)
    if ok.sum() < 3:
        return {"z": math.nan, "z_se": math.nan, "points": int(ok.sum())}
    x, y = np.log(t[ok]), np.log(L[ok])
    A = np.column_stack([np.ones_like(x), x])
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    dof = ok.sum() - 2
    s2 = float(np.sum((y - A @ coef) ** 2) / dof)
    cov = s2 * np.linalg.inv(A.T @ A)
    return {"z": float(coef[1]), "z_se": float(math.sqrt(cov[1, 1])), "points": int(ok.sum())}


# ----------------------------------------------------------------------------------------
# the measurements
# ----------------------------------------------------------------------------------------
def _sem(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(x.std(ddof=1) / math.sqrt(x.size)) if x.size > 1 else math.nan


def _mean(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(x.mean()) if x.size else math.nan


#: the band of rates below the fastest over which the order graph's modes are counted
BAND = 0.05
#: the fractions of t_max at which a run on a square torus records its pattern
FRACTIONS = (0.05, 0.1, 0.2, 0.4, 0.7, 1.0)


def _square_sides(spec: str) -> tuple[int, int] | None:
    if not spec.startswith("square:"):
        return None
    n, m = spec.split(":", 1)[1].split("x")
    return int(n), int(m)


def run_one(params: dict[str, Any], seed: int | None) -> dict[str, Any]:
    """One exact run of Model B from the base state (the sweep kind ``patches.simulate``).

    Scalars: ``zeta_start``; ``growth_rate``, the slope of ln<|zeta|> from 3 times its start to
    10% of saturation 1 - rho, and ``linear_fit`` and ``meanfield_fit``, the same fit to the
    linear theory (eq. P3) and to the mean field (eq. P1) from the run's own start;
    ``fastest_rate`` of the linear theory. On a square torus also, at each fraction q of
    t_max (:data:`FRACTIONS`, suffix ``_qNN``): ``zeta``, ``m_s``,
    ``peak_pi`` (1 if S(k) peaks at (pi, pi)), ``peak_share``, ``domain``; and ``z``, the
    domain size's exponent fitted over t >= t_max/4."""
    import schelling as sg

    p = params
    model = sg.Patches(p["graph"], tau=p["tau"], kappa=p["kappa"])
    ens = model.simulate(K=p["K"], rho=p["rho"], t_max=p["t_max"], replicates=1, seed=seed,
                         init="base", dt=p["dt"], progress=False)
    z0 = float(ens.zeta_abs_mean.values[0, 0])
    cmp_ = model.compare(ens, lower=3.0 * z0, upper=0.1 * (1.0 - p["rho"]))
    out: dict[str, Any] = {"zeta_start": z0, "growth_rate": float(cmp_["fit_sim"].values[0]),
                           "linear_fit": float(cmp_["fit_linear"].values[0]),
                           "meanfield_fit": float(cmp_["fit_meanfield"].values[0]),
                           "fastest_rate": float(cmp_.attrs["fastest_rate"])}
    sides = _square_sides(p["graph"])
    if sides is None:
        return {"scalars": out}
    N, M = sides
    zeta = ((ens.data["a"].values - ens.data["b"].values) / ens.data["K_i"].values)[0]
    t = ens.t
    L = np.array([domain_size(z, N, M) for z in zeta])
    late = t >= p["t_max"] / 4
    out["z"] = coarsening_exponent(t[late], L[late])["z"]
    for q in FRACTIONS:
        i = int(np.argmin(np.abs(t - q * t[-1])))
        sf = structure_factor(zeta[i], N, M)
        tag = f"_q{round(100 * q):02d}"
        out.update({"t" + tag: float(t[i]), "zeta" + tag: float(np.abs(zeta[i]).mean()),
                    "m_s" + tag: staggered_order(zeta[i], N, M),
                    "peak_pi" + tag: int(abs(sf["kx"] - math.pi) < 1e-9
                                         and abs(sf["ky"] - math.pi) < 1e-9),
                    "peak_k" + tag: math.hypot(sf["kx"], sf["ky"]),
                    "peak_share" + tag: sf["peak_share"], "domain" + tag: float(L[i])})
    return {"scalars": out}


def sweep_specs(quick: bool = False, seed: int = SEED) -> list[Any]:
    """The study's two sweeps of the kind ``patches.simulate``: ``rates`` (one per torus) and
    ``order`` (the square torus run on past the linear phase)."""
    from ..sweep import SweepSpec

    s = QUICK if quick else FULL
    common = {"rho": RHO, "tau": TAU, "kappa": KAPPA}
    N, M = s["order_graph"]
    return [SweepSpec.from_dict({
                "sweep": {"kind": "patches.simulate", "name": "rates", "seed": seed,
                          "replicates": s["rate_replicates"]},
                "fixed": {**common, "K": s["rate_K"], "t_max": s["rate_t_max"],
                          "dt": s["rate_t_max"] / 160},
                "grid": {"graph": list(s["rate_graphs"])}}),
            SweepSpec.from_dict({
                "sweep": {"kind": "patches.simulate", "name": "order", "seed": seed,
                          "replicates": s["order_replicates"]},
                "fixed": {**common, "K": s["order_K"], "t_max": s["order_t_max"],
                          "dt": s["order_dt"], "graph": f"square:{N}x{M}"},
                "grid": {}})]


def _rates_rows(table: Any, spec: Any) -> list[dict[str, Any]]:
    import schelling as sg

    rows = []
    for g in spec.grid["graph"]:
        d = table[table["graph"] == g]
        fs, fl = d["growth_rate"].to_numpy(float), d["linear_fit"].to_numpy(float)
        fm = d["meanfield_fit"].to_numpy(float)
        rates = sg.Patches(g, tau=TAU, kappa=KAPPA).rates(RHO, n_modes=2)
        rows.append({"graph": g, "K": int(spec.fixed["K"]), "replicates": len(d),
                     "fitted": int(np.isfinite(fs).sum()),
                     "zeta_start": float(d["zeta_start"].mean()),
                     "growth_rate": _mean(fs), "growth_rate_sem": _sem(fs),
                     "linear_fit": _mean(fl), "linear_fit_sem": _sem(fl),
                     "paired_difference": _mean(fs - fl), "paired_difference_sem": _sem(fs - fl),
                     "meanfield_fit": _mean(fm), "meanfield_fit_sem": _sem(fm),
                     "minus_meanfield": _mean(fs - fm), "minus_meanfield_sem": _sem(fs - fm),
                     "fastest_rate": rates.fastest_rate, "fastest_field": rates.fastest_field})
    return rows


def _order_summary(table: Any, spec: Any) -> dict[str, Any]:
    series = []
    for q in FRACTIONS:
        tag = f"_q{round(100 * q):02d}"
        L = table["domain" + tag].to_numpy(float)
        finite = np.where(np.isfinite(L), L, np.nan)
        series.append({"t": float(table["t" + tag].iloc[0]),
                       "zeta_abs_mean": _mean(table["zeta" + tag].to_numpy(float)),
                       "m_s": _mean(table["m_s" + tag].to_numpy(float)),
                       "m_s_sem": _sem(table["m_s" + tag].to_numpy(float)),
                       "peak_at_pi_pi": float(table["peak_pi" + tag].mean()),
                       "peak_k": _mean(table["peak_k" + tag].to_numpy(float)),
                       "peak_k_sem": _sem(table["peak_k" + tag].to_numpy(float)),
                       "peak_share": _mean(table["peak_share" + tag].to_numpy(float)),
                       "peak_share_sem": _sem(table["peak_share" + tag].to_numpy(float)),
                       "domain_size": _mean(finite), "domain_size_sem": _sem(finite),
                       "single_domain": int(np.isinf(L).sum())})
    z = table["z"].to_numpy(float)
    f = spec.fixed
    import schelling as sg

    rz = sg.Patches(f["graph"], tau=TAU, kappa=KAPPA).rates(RHO, n_modes=80).rate_zeta
    band = {"gap": BAND, "modes": int(np.sum(rz >= rz[0] - BAND)), "fastest": float(rz[0]),
            "second": float(rz[1])}
    return {"graph": f["graph"], "K": int(f["K"]), "replicates": len(table), "band": band,
            "t_max": f["t_max"], "dt": f["dt"], "series": series,
            "exponent": {"z": _mean(z), "z_sem": _sem(z), "window_from": f["t_max"] / 4,
                         "fitted": int(np.isfinite(z).sum())}}


def measure_chicago(top: int = 5) -> dict[str, Any]:
    """Chicago's map: the base state's occupancy (min, max, the densest and emptiest areas)
    and the fastest linear mode: rate, field, participation ratio
    ``(sum e^2)^2 / (n sum e^4)`` (1 for a uniform mode, 1/n for one patch) and the areas of
    its largest entries."""
    import schelling as sg

    model = sg.Patches("chicago", tau=TAU, kappa=KAPPA)
    labels = model.graph.labels
    u = model.base_state(RHO).u
    rates = model.rates(RHO, n_modes=3)
    e = np.asarray(rates.fastest_mode, float)
    order_u = np.argsort(u)
    order_e = np.argsort(-np.abs(e))
    pr = float((e @ e) ** 2 / (e.size * np.sum(e ** 4)))
    deg = model.graph.degree
    return {"graph": "chicago", "patches": int(u.size), "u_min": float(u.min()),
            "u_max": float(u.max()), "u_mean": float(u.mean()),
            "densest": [{"area": labels[i], "u": float(u[i]), "degree": int(deg[i])}
                        for i in order_u[::-1][:top]],
            "emptiest": [{"area": labels[i], "u": float(u[i]), "degree": int(deg[i])}
                         for i in order_u[:top]],
            "corr_u_degree": float(np.corrcoef(u, deg)[0, 1]),
            "fastest_rate": rates.fastest_rate, "fastest_field": rates.fastest_field,
            "second_rate": float(sorted(np.concatenate([rates.rate_zeta[:2],
                                                         rates.rate_gamma[:2]]))[-2]),
            "participation_ratio": pr,
            "mode_top": [{"area": labels[i], "amplitude": float(e[i]), "u": float(u[i]),
                          "degree": int(deg[i])} for i in order_e[:top]]}


def compute(*, quick: bool = False, seed: int = SEED, out: str | Path | None = None,
            workers: int | None = None, progress: bool | None = None,
            summary_path: str | Path | None = None) -> dict[str, Any]:
    """Run (or resume, from ``out/<sweep name>``) the study's sweeps (:func:`sweep_specs`)
    through the sweep runner, add the Chicago map's linear theory, and return the summary
    (written to ``summary_path`` as JSON if given)."""
    import tempfile

    import schelling as sg

    from ..patches.stochastic import ENGINE
    from ..sweep import load_table, run

    s = QUICK if quick else FULL
    specs = sweep_specs(quick, seed)
    tables = {}
    with tempfile.TemporaryDirectory(prefix="schelling-patch-patterns-") as tmp:
        root = Path(out) if out is not None else Path(tmp)
        for spec in specs:
            status = run(spec, root / spec.name, workers=workers, progress=progress)
            if status.failed:
                raise SchellingError(f"{status.failed} runs of {root / spec.name} failed; see "
                                     "`schelling sweep status` there")
            tables[spec.name] = load_table(root / spec.name)
    summary = {"study": "patch-patterns", "schelling_version": sg.__version__,
               "engine": ENGINE, "seed": seed, "quick": quick, "kind": "patches.simulate",
               "parameters": {"rho": RHO, "tau": TAU, "kappa": KAPPA,
                              **{k: list(v) if isinstance(v, tuple) else v
                                 for k, v in s.items()}},
               "rates": _rates_rows(tables["rates"], specs[0]),
               "order": _order_summary(tables["order"], specs[1]),
               "chicago": measure_chicago()}
    summary = _finite(summary)
    if summary_path is not None:
        Path(summary_path).write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    return summary


def _finite(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_finite(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def load_summary(path: str | Path) -> dict[str, Any]:
    p = Path(path)
    if not p.is_file():
        raise SchellingError(f"no summary at {p}: run the study first")
    return json.loads(p.read_text(encoding="utf-8"))


# ----------------------------------------------------------------------------------------
# tables
# ----------------------------------------------------------------------------------------
def _pm(v: Any, e: Any, d: int = 3) -> str:
    if v is None:
        return "-"
    return f"{v:.{d}f}" if e is None else f"{v:.{d}f} ± {e:.{d}f}"


def tables(summary: dict[str, Any]) -> dict[str, list[dict[str, Any]]]:
    """The study's tables (name -> rows) from its summary."""
    order = summary["order"]
    ch = summary["chicago"]
    return {"rates": summary["rates"], "order": order["series"],
            "exponent": [order["exponent"]],
            "chicago": [{k: v for k, v in ch.items() if not isinstance(v, list)}],
            "chicago_mode": ch["mode_top"], "chicago_densest": ch["densest"]}


def markdown(summary: dict[str, Any]) -> dict[str, str]:
    """The page's three regions (``rates``, ``order``, ``chicago``) in Markdown."""
    p = summary["parameters"]
    lines = ["| torus | runs fitted | ⟨\\|ζ\\|⟩ at start | fitted rate (runs) "
             "| linear theory, same start and window | runs − linear (paired) "
             "| mean field, same start and window | runs − mean field (paired) "
             "| fastest rate (field) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in summary["rates"]:
        lines.append(f"| {r['graph']} | {r['fitted']}/{r['replicates']} | "
                     f"{r['zeta_start']:.2g} | {_pm(r['growth_rate'], r['growth_rate_sem'])} | "
                     f"{_pm(r['linear_fit'], r['linear_fit_sem'])} | "
                     f"{_pm(r['paired_difference'], r['paired_difference_sem'])} | "
                     f"{_pm(r['meanfield_fit'], r['meanfield_fit_sem'])} | "
                     f"{_pm(r['minus_meanfield'], r['minus_meanfield_sem'])} | "
                     f"{r['fastest_rate']:.3f} ({r['fastest_field']}) |")
    lines.append(f"\nK = {p['rate_K']:.0e}, t_max = {p['rate_t_max']:g}, "
                 f"sweep seed {summary['seed']}, sweep kind patches.simulate, "
                 f"engine {summary['engine']}, schelling "
                 f"{summary['schelling_version']}.")
    rates = "\n".join(lines) + "\n"
    o = summary["order"]
    lines = ["| t | ⟨\\|ζ\\|⟩ | m_s | S(k) peak at (π, π) (share of runs) | \\|k\\|/π of the peak "
             "| peak's share of Σ S | domain size 1/w | runs with one domain |",
             "|---|---|---|---|---|---|---|---|"]
    for r in o["series"]:
        lines.append(f"| {r['t']:g} | {r['zeta_abs_mean']:.3f} | {_pm(r['m_s'], r['m_s_sem'])} "
                     f"| {r['peak_at_pi_pi']:.2f} | "
                     f"{_pm(r['peak_k'] / math.pi, r['peak_k_sem'] / math.pi, 2)} | "
                     f"{_pm(r['peak_share'], r['peak_share_sem'])} | "
                     f"{_pm(r['domain_size'], r['domain_size_sem'], 2)} | "
                     f"{r['single_domain']}/{o['replicates']} |")
    z = o["exponent"]
    lines.append(f"\n{o['graph']}, K = {o['K']:g}, {o['replicates']} runs from the base state, "
                 f"seed {summary['seed']}. Domain size ∝ t^z fitted per run over t ≥ "
                 f"{z['window_from']:g}: z = {_pm(z['z'], z['z_sem'], 2)} "
                 f"({z['fitted']} runs fitted). Linear theory on this torus: fastest rate "
                 f"{o['band']['fastest']:.4f}, next {o['band']['second']:.4f}; "
                 f"{o['band']['modes']} modes of ζ within {o['band']['gap']:g} of the fastest.")
    order = "\n".join(lines) + "\n"
    c = summary["chicago"]
    lines = [f"Base state on the {c['patches']} areas: u_i from {c['u_min']:.4f} to "
             f"{c['u_max']:.4f} (mean {c['u_mean']:.4f}); correlation of u_i with the number "
             f"of neighbours: {c['corr_u_degree']:+.2f}. Densest: "
             + ", ".join(f"{d['area']} ({d['u']:.4f}, {d['degree']} neighbours)"
                         for d in c["densest"]) + "; emptiest: "
             + ", ".join(f"{d['area']} ({d['u']:.4f}, {d['degree']} neighbours)"
                         for d in c["emptiest"]) + ".",
             "",
             f"Fastest mode: rate {c['fastest_rate']:.4f} ({c['fastest_field']}), next "
             f"{c['second_rate']:.4f}; participation ratio {c['participation_ratio']:.2f}.",
             "", "| area | mode amplitude | u_i | neighbours |", "|---|---|---|---|"]
    for m in c["mode_top"]:
        lines.append(f"| {m['area']} | {m['amplitude']:+.3f} | {m['u']:.4f} | {m['degree']} |")
    chicago = "\n".join(lines) + "\n"
    return {"rates": rates, "order": order, "chicago": chicago}


def page_tables(root: str | Path = ".") -> dict[str, str]:
    return markdown(load_summary(Path(root) / DATA))


def rates_table(root: str | Path = ".") -> str:
    return page_tables(root)["rates"]


def order_table(root: str | Path = ".") -> str:
    return page_tables(root)["order"]


def chicago_table(root: str | Path = ".") -> str:
    return page_tables(root)["chicago"]
