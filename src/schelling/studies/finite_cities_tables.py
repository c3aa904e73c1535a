"""The shipped data of the finite-cities study and the tables of docs/finite-cities.md.

:func:`summarise` reduces the study's Dataset (:func:`.finite_cities.compute`) to what the page
needs: the per-point variables, the survival curves, the study's analysis and a few totals
over the cities (``docs/data/finite-cities.nc``, :data:`DATA`). :func:`markdown_tables` makes
every table of the page from it; the docs build calls the per-region functions
(``docs/_ext/generated.py``), and ``tests/test_docs_numbers.py`` checks that the page shows
what the data give.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from .finite_cities import analysis as _analysis
from .finite_cities import nearest_point

#: where the summary of the full run ships
DATA = Path("docs") / "data" / "finite-cities.nc"
#: The seed of the full run (the study's recipe: ``compute(seed=SEED, engine=ENGINE)``).
SEED = 20120412
#: The engine the shipped cities were followed with.
ENGINE = "rejection-free"


# ---- the shipped data -----------------------------------------------------------------------


def summarise(ds: xr.Dataset) -> xr.Dataset:
    """The per-point part of the study's Dataset (the ``run`` dim dropped), with totals over
    the cities in ``attrs["totals"]`` (JSON): cities, moves, undecided cities and their sizes,
    re-armed triggers, the last absorption and unjamming below rho_c."""
    runs = {k: ds[k].values for k in ds.data_vars if k.startswith("run_")}
    N, status = ds["run_N"].values, ds["run_status"].values
    below = ds["run_rho_effective"].values < float(ds.attrs["rho_c"])
    absorbed, unjammed = status == "absorbed", status == "unjammed"
    undecided = ~(absorbed | unjammed)
    totals = {
        "cities": int(N.size), "points": int(ds.sizes["point"]),
        "moves": int(runs["run_moves"].sum()),
        "undecided": int(undecided.sum()),
        "undecided_N": sorted({int(v) for v in N[undecided]}),
        "rearmed": int(runs["run_rejammed"].sum()),
        "below": {"cities": int(below.sum()), "absorbed": int((below & absorbed).sum()),
                  "unjammed": int((below & unjammed).sum()),
                  "undecided": int((below & undecided).sum()),
                  "last_absorption": _nanmax(
                      np.where(below & absorbed, runs["run_absorption_time"], np.nan)),
                  "last_unjamming": _nanmax(
                      np.where(below & unjammed, runs["run_unjamming_time"], np.nan))},
    }
    out = ds.drop_vars([k for k in ds.variables if k.startswith("run_") or k == "run"])
    out.attrs["totals"] = json.dumps(totals, sort_keys=True)
    return out


def save_summary(ds: xr.Dataset, path: str | Path = DATA) -> Path:
    """Write :func:`summarise` of the study's Dataset (compressed netCDF)."""
    from ..results import save

    summary = summarise(ds)
    for name in summary.data_vars:
        summary[name].encoding.update(zlib=True, complevel=6)
    return save(summary, path)


def load_summary(path: str | Path = DATA) -> xr.Dataset:
    from ..results import load

    return load(path)


# ---- formatting ---------------------------------------------------------------------------


def _size(N: int) -> str:
    return f"10^{round(math.log10(N))}" if N >= 10**4 and math.log10(N).is_integer() else str(N)


def _se(value: float, se: float, digits: int = 3) -> str:
    """0.098(3): the standard error in the last digit."""
    if not math.isfinite(value):
        return "-"
    value = value + 0.0 if round(value, digits) != 0 else 0.0  # no "-0.000"
    if not math.isfinite(se):
        return f"{value:.{digits}f}"
    return f"{value:.{digits}f}({round(se * 10**digits):d})"


def _nanmax(values: np.ndarray) -> float:
    values = values[np.isfinite(values)]
    return float(values.max()) if values.size else math.nan


def _nanmin(values: np.ndarray) -> float:
    values = values[np.isfinite(values)]
    return float(values.min()) if values.size else math.nan


def _p_ci(p: float, lo: float, hi: float) -> str:
    if p == 0:
        return f"0 [0, {hi:.3f}]"
    d = 2 if lo >= 0.1 else 3
    return f"{p:.{d}f} [{lo:.{d}f}, {hi:.{d}f}]"


def _small(p: float) -> str:
    if p >= 1e-3:
        return f"{p:.3f}"
    return f"{p:.4f}" if p >= 5e-5 else "0"


def _sig2(x: float) -> str:
    mantissa, exponent = f"{x:.1e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def _t(x: float) -> str:
    return "-" if not math.isfinite(x) else f"{x:.0f}"


def _shift(c: float) -> str:
    return f"{'-' if c >= 0 else '+'} {abs(c):.2f}"


def _row(name: str, cells: list[str]) -> str:
    return "| " + " | ".join([name, *cells]) + " |"


def _header(sizes: list[int], first: str = "N") -> list[str]:
    return [_row(first, [_size(N) for N in sizes]), "|" + "---|" * (len(sizes) + 1)]


# ---- the tables ---------------------------------------------------------------------------


def _sizes(ds: xr.Dataset) -> list[int]:
    return sorted(int(v) for v in np.unique(ds["N"].values))


def agreement_table(ds: xr.Dataset, a: dict[str, Any]) -> str:
    sizes = _sizes(ds)
    ag = [a["agreement"][str(N)] for N in sizes]
    lines = [*_header(sizes),
        _row("agreement", [f"{e['agreement_near']['value']:.3f}" for e in ag]),
        _row("95% interval", [f"[{e['agreement_near']['ci'][0]:.3f}, "
                              f"{e['agreement_near']['ci'][1]:.3f}]" for e in ag]),
        _row("P(unjam \\| start unjams)",
             [f"{e['p_unjam_if_predicted_unjams']['value']:.2f}" for e in ag]),
        _row("P(unjam \\| start jams)",
             [f"{e['p_unjam_if_predicted_jams']['value']:.3f}" for e in ag])]
    return "\n".join(lines) + "\n"


def transition_table(ds: xr.Dataset, a: dict[str, Any]) -> str:
    sizes = _sizes(ds)
    fits = [a["transition"][str(N)] for N in sizes]
    lines = _header(sizes)
    for name, key in (("w", "w"), ("u0", "u0")):
        for who, part in (("cities", "observed"), ("own start", "predicted")):
            lines.append(_row(f"{name}, {who}", [_se(f[part][key], f[part][f"{key}_se"])
                                                 for f in fits]))
    return "\n".join(lines) + "\n"


def collapse_table(ds: xr.Dataset, a: dict[str, Any]) -> str:
    c, sh = a["collapse"], a["collapse_shifted"]
    b23, b1 = sh["a=1/2, b=2/3"], sh["a=1/2, b=1"]
    best23 = min(sh["a=2/3, b=2/3"]["quality"], sh["a=2/3, b=1"]["quality"])
    scan = a["exponent_scan"]
    lines = ["| scaling variable | residual | terms |", "|---|---|---|",
             f"| (rho - rho_c) N^(1/2) | {c['1/2']['quality']:.1f} | {c['1/2']['terms']} |",
             f"| (rho - rho_c) N^(2/3) | {c['2/3']['quality']:.1f} | {c['2/3']['terms']} |",
             f"| (rho - rho_c {_shift(b23['c'])} N^(-2/3)) N^(1/2) | {b23['quality']:.2f} | |",
             f"| (rho - rho_c {_shift(b1['c'])} N^(-1)) N^(1/2) | {b1['quality']:.2f} | |",
             f"| (rho - rho_c - c N^(-b)) N^(2/3), best c, b = 2/3 or 1 | {best23:.1f} | |",
             "",
             f"Best exponent a of (rho - rho_c) N^a: {scan['best']:.2f}, parametric bootstrap "
             f"interval [{scan['best_ci'][0]:.2f}, {scan['best_ci'][1]:.2f}] "
             f"({scan['bootstrap']} resamplings)."]
    m = a["midpoint_scaling"]
    if m:
        lines.append(f"Midpoint u0 N^(-1/2) = c N^(-b): b = {m['b']:.3f} +- {m['b_stderr']:.3f}, "
                     f"c = {m['c']:.2f} (chi^2 = {m['chi2']:.1f} for {m['dof']} dof).")
    tc = a["time_collapse"]
    lines.append(f"Median unjamming times, ln t - (a/2) ln N against (rho - rho_c) N^a: "
                 f"residual {tc['1/2']['quality']:.1f} for a = 1/2, "
                 f"{tc['2/3']['quality']:.1f} for a = 2/3.")
    return "\n".join(lines) + "\n"


def below_table(ds: xr.Dataset, a: dict[str, Any]) -> str:
    sizes = _sizes(ds)
    lines = [_row("rho - rho_c", [f"N = {_size(sizes[0])}", *map(_size, sizes[1:])]),
             "|" + "---|" * (len(sizes) + 1)]
    for d, rows in sorted(a["below"].items(), key=lambda kv: -float(kv[0])):
        cells = [rows.get(str(N)) for N in sizes]
        lines.append(_row(f"{float(d):g}: P_unjam", [
            _p_ci(r["p_unjam"], *r["p_unjam_ci"]) if r else "" for r in cells]))
        lines.append(_row("probit of that N", [_small(r["probit_p"]) if r else ""
                                               for r in cells]))
        if float(d) == max(float(k) for k in a["below"]):
            lines.append(_row("median time of those that unjam",
                              [_t(r["median_unjammed"]) if r else "" for r in cells]))
    t = json.loads(ds.attrs["totals"])["below"]
    lines += ["", f"Below rho_c: {t['cities']} cities, {t['absorbed']} absorbed, "
                  f"{t['unjammed']} unjammed, {t['undecided']} undecided at t_max; the last "
                  f"absorption at t = {t['last_absorption']:.0f}, the last unjamming at "
                  f"t = {t['last_unjamming']:.0f}."]
    return "\n".join(lines) + "\n"


def _fit_cell(g: dict[str, float] | None, offset: bool) -> str:
    if not g:
        return ""
    if offset:
        if "offset" not in g:
            return ""
        return (f"s = {g['offset_slope']:.2f} +- {g['offset_slope_stderr']:.2f}, "
                f"t0 = {g['offset']:.0f} +- {g['offset_stderr']:.0f}")
    return (f"s = {g['slope']:.3f} +- {g['slope_stderr']:.3f} "
            f"(chi^2 {g['chi2']:.1f} for {g['dof']} dof)")


def at_rho_c_table(ds: xr.Dataset, a: dict[str, Any]) -> str:
    sizes = _sizes(ds)
    at = [a["at_rho_c"][str(N)] for N in sizes]
    idx = [nearest_point(ds, N, 0.0) for N in sizes]
    lo, hi = ds["median_unjammed_lo"].values[idx], ds["median_unjammed_hi"].values[idx]
    lines = [*_header(sizes),
        _row("rho_eff - rho_c", [_sig2(e["delta"]) for e in at]),
        _row("P_unjam(t_max)", [f"{e['p_unjam']:.2f} [{e['p_unjam_ci'][0]:.2f}, "
                                f"{e['p_unjam_ci'][1]:.2f}]" for e in at]),
        _row("median unjamming time (those that unjam)",
             [f"{_t(e['median_unjammed'])} [{_t(lo_)}, {_t(hi_)}]"
              for e, lo_, hi_ in zip(at, lo, hi)]),
        _row("median time the escape left x > 0.40", [_t(e["median_leave"]) for e in at]),
        _row("median absorption time", [_t(e["median_absorption"]) for e in at]),
        "", "Fits of the medians against N:", "",
        "| fit | unjamming time | leave time |", "|---|---|---|",
        f"| power law N^s | {_fit_cell(a['median_growth'], False)} | "
        f"{_fit_cell(a['median_leave_growth'], False)} |",
        f"| t0 + A N^s | {_fit_cell(a['median_growth'], True)} | "
        f"{_fit_cell(a['median_leave_growth'], True)} |"]
    return "\n".join(lines) + "\n"


def criterion_text(ds: xr.Dataset, a: dict[str, Any]) -> str:
    """The checks of the unjamming criterion over all the cities of the study."""
    t = json.loads(ds.attrs["totals"])
    sizes = _sizes(ds)
    N = ds["N"].values
    x_min = ds["x_absorbed_min"].values
    i_min = int(np.nanargmin(x_min))
    big = _nanmin(np.where(N >= 1000, x_min, np.nan))
    at = [nearest_point(ds, n, 0.0) for n in sizes]
    plateau = ", ".join(f"{ds['x_absorbed_mean'].values[i]:.3f} "
                        f"(sd {ds['x_absorbed_sd'].values[i]:.3f}) at N = {_size(n)}"
                        for n, i in zip(sizes, at))
    spread = ds["x0_sd"].values * np.sqrt(N)
    transit = ", ".join(f"{_t(ds['transit_median'].values[i])} at N = {_size(n)}"
                        for n, i in zip(sizes, at))
    undecided = ", ".join(_size(n) for n in t["undecided_N"]) or "none"
    lines = [
        f"- {t['cities']} cities at {t['points']} distinct (N, rho_eff) points, "
        f"{t['moves']:.2g} moves.",
        f"- Cities neither absorbed nor unjammed by t_max: {t['undecided']} (at N = "
        f"{undecided}). Triggers re-armed: {t['rearmed']}.",
        f"- Lowest x of an absorbed city: {x_min[i_min]:.3f} (N = {_size(int(N[i_min]))}); "
        f"at N >= 1000: {big:.3f}.",
        f"- Mean x of the absorbed cities at the point nearest rho_c: {plateau}.",
        f"- Spread of x between random starts, x0 sd N^(1/2): {_nanmin(spread):.3f} to "
        f"{_nanmax(spread):.3f} over all points.",
        f"- Median transit from `upper` to `lower` at the point nearest rho_c: {transit}.",
    ]
    return "\n".join(lines) + "\n"


TABLES: dict[str, Callable[[xr.Dataset, dict[str, Any]], str]] = {
    "criterion": criterion_text, "agreement": agreement_table,
    "transition": transition_table, "collapse": collapse_table, "below": below_table,
    "at-rho-c": at_rho_c_table,
}


def markdown_tables(ds: xr.Dataset) -> dict[str, str]:
    """Every table of the page, by name (:data:`TABLES`), from the summary ``ds``."""
    a = json.loads(ds.attrs["analysis"])
    return {name: make(ds, a) for name, make in TABLES.items()}


def reanalyse(ds: xr.Dataset) -> dict[str, Any]:
    """The analysis made afresh from the per-point variables of the summary (what the stored
    ``attrs["analysis"]`` must equal)."""
    params = json.loads(ds.attrs["parameters"])
    return json.loads(json.dumps(_analysis(ds, bootstrap=int(params.get("bootstrap", 200)))))


def page_table(name: str) -> Callable[[str | Path], str]:
    """The docs-build source of one region (``finite-cities.NAME``)."""
    def source(root: str | Path = ".") -> str:
        return markdown_tables(load_summary(Path(root) / DATA))[name]
    source.__name__ = f"{name.replace('-', '_')}_table"
    return source


criterion_region = page_table("criterion")
agreement_region = page_table("agreement")
transition_region = page_table("transition")
collapse_region = page_table("collapse")
below_region = page_table("below")
at_rho_c_region = page_table("at-rho-c")


# ---- the page's summary ---------------------------------------------------------------------


def _ci(e: dict[str, Any], digits: int = 3) -> str:
    return f"{e['value']:.{digits}f} [{e['ci'][0]:.{digits}f}, {e['ci'][1]:.{digits}f}]"


def _in_short_start(ds: xr.Dataset, a: dict[str, Any]) -> str:
    sizes = _sizes(ds)
    near = [a["agreement"][str(N)]["agreement_near"] for N in sizes]
    values = [e["value"] for e in near]
    fits = [a["transition"][str(N)] for N in sizes]
    w_obs = np.mean([f["observed"]["w"] for f in fits])
    w_start = np.mean([f["predicted"]["w"] for f in fits])
    return (f"1. *How much the start decides.* A city's own start, integrated with eq. (2), "
            f"predicts its fate for {min(values):.0%}-{max(values):.0%} of the cities near the "
            f"transition (|u| <= 0.2) over N = {_size(sizes[0])} to {_size(sizes[-1])} "
            f"({_ci(near[0])} at N = {_size(sizes[0])}, {_ci(near[-1])} at "
            f"N = {_size(sizes[-1])}). Measured as widths of the transition in "
            f"u = (rho - rho_c) N^(1/2), the start's width is {w_start:.3f} against the "
            f"cities' {w_obs:.3f} (means over N), a share (w_start/w)^2 = "
            f"{(w_start / w_obs) ** 2:.2f} of the spread.")


def _in_short_collapse(a: dict[str, Any]) -> str:
    c, scan, m = a["collapse"], a["exponent_scan"], a["midpoint_scaling"]
    shifted = a["collapse_shifted"]["a=1/2, b=2/3"]
    text = (f"2. *The collapse.* Collapse residual {c['1/2']['quality']:.1f} for (rho - rho_c) "
            f"N^(1/2) against {c['2/3']['quality']:.1f} for N^(2/3) (about 1 is a collapse "
            f"within the error bars); the best exponent is {scan['best']:.2f} "
            f"[{scan['best_ci'][0]:.2f}, {scan['best_ci'][1]:.2f}]. With the midpoint shift "
            f"c N^(-2/3) the N^(1/2) collapse has residual {shifted['quality']:.2f}.")
    if m:
        text += f" The midpoint itself falls like N^(-{m['b']:.3f} +- {m['b_stderr']:.3f})."
    return text


def _in_short_below(ds: xr.Dataset, activation: dict[str, Any]) -> str:
    t = json.loads(ds.attrs["totals"])["below"]
    cmp, fits = activation["comparison"], {f["model"]: f for f in activation["fits"]}
    act, tail = fits["activation"], fits["Gaussian tail"]
    loo = [r["delta_aic"] for r in cmp["leave_one_out"]]
    cities = sum(r["cities"] for r in activation["rows"])
    return (f"3. *Below rho_c a finite city is absorbed, after which it cannot unjam.* Of "
            f"{t['cities']} cities below rho_c in the main study, {t['absorbed']} were absorbed "
            f"(the last at t = {t['last_absorption']:.0f}) and {t['unjammed']} unjammed; "
            f"{t['undecided']} {'was' if t['undecided'] == 1 else 'were'} undecided at t_max. "
            f"Whether the chance to unjam first falls "
            f"like exp(-c N) (activation) or as the Gaussian tail of the transition, a separate "
            f"run of {cities} cities at three fixed distances below rho_c cannot tell: "
            f"activation's deviance is {act['deviance']:.1f} for {act['dof']} dof "
            f"(p = {act['p_deviance']:.2f}), the tail's {tail['deviance']:.1f} for "
            f"{tail['dof']} (p = {tail['p_deviance']:.3f}); AIC(activation) - AIC(tail) = "
            f"{cmp['delta_aic']:.1f}, and {min(loo):+.1f} to {max(loo):+.1f} with any one "
            f"point left out; the parametric bootstrap finds the observed likelihood ratio "
            f"unusual under either law (p = {cmp['p_if_tail']:.3f} if the tail were true, "
            f"{cmp['p_if_activation']:.3f} if activation were); section 3, *Activation*.")


def _in_short_at_rho_c(ds: xr.Dataset, a: dict[str, Any]) -> str:
    sizes = _sizes(ds)
    g = a["median_growth"]
    at = [a["at_rho_c"][str(N)] for N in sizes]
    p = [e["p_unjam"] for e in at]
    text = (f"4. *At rho_c the median unjamming time grows like N^({g['slope']:.2f} +- "
            f"{g['slope_stderr']:.2f})*, from {at[0]['median_unjammed']:.0f} at "
            f"N = {_size(sizes[0])} to {at[-1]['median_unjammed']:.0f} at "
            f"N = {_size(sizes[-1])}.")
    if "offset_slope" in g:
        text += (f" With an N-independent offset left free, the exponent is "
                 f"{g['offset_slope']:.2f} +- {g['offset_slope_stderr']:.2f}.")
    if max(p) < 0.5:
        text += (f" Fewer than half the cities unjam at rho_c at any N (P_unjam "
                 f"{min(p):.2f}-{max(p):.2f}), so the median over all cities does not exist "
                 f"there.")
    return text


def in_short_text(root: str | Path = ".") -> str:
    """The page's summary, its numbers from the shipped summaries of this study and of the
    activation study (docs/data/activation.json)."""
    from . import activation as _activation

    ds = load_summary(Path(root) / DATA)
    a = json.loads(ds.attrs["analysis"])
    act = _activation.analysis(_activation.load_summary(Path(root) / _activation.DATA))
    return "\n".join([_in_short_start(ds, a), _in_short_collapse(a), _in_short_below(ds, act),
                      _in_short_at_rho_c(ds, a)]) + "\n"
