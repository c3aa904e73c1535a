"""Finite cities of Model A near the jamming point, drawn (docs/finite-cities.md).

The data and its analysis come from :mod:`schelling.studies.finite_cities` (``compute``, re-exported
here); ``draw(ds, ax=None, panel=...) -> Axes`` draws one panel, :func:`save_images` writes every
panel as ``finite-cities-<panel>.png``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr

from ..errors import SchellingError
from ..studies.finite_cities import (
    CANDIDATES,
    FULL,
    PANELS,
    QUICK,
    RHO_C_K9_T3,
    Settings,
    analysis,
    binomial_sigma,
    collapse_quality,
    compute,
    exponent_scan,
    median_growth,
    nearest_point,
    probit_fit,
    shifted_collapses,
)
from . import _style

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["CANDIDATES", "FULL", "PANELS", "QUICK", "RHO_C_K9_T3", "Settings", "analysis",
           "binomial_sigma", "collapse_quality", "compute", "draw", "exponent_scan",
           "median_growth", "probit_fit", "save_images", "shifted_collapses"]


# ----------------------------------------------------------------------------------------
# drawing
# ----------------------------------------------------------------------------------------
def _colours(sizes: np.ndarray) -> dict[int, Any]:
    import matplotlib.pyplot as plt

    cmap = plt.get_cmap("viridis")
    sizes = sorted(int(s) for s in np.unique(sizes))
    span = max(len(sizes) - 1, 1)
    return {s: cmap(0.9 * i / span) for i, s in enumerate(sizes)}


def draw(ds: xr.Dataset, ax: Axes | None = None, *, panel: str = "collapse-1/2") -> Axes:
    """Draw one panel of the study (``panel`` in :data:`PANELS`). Returns the Axes.

    - ``survival``: S(t) at rho_c for every N, with its pointwise 95% band;
    - ``p_unjam``: P_unjam(t_max) against rho_eff - rho_c, one curve per N;
    - ``collapse-1/2``, ``collapse-2/3``: the same against (rho_eff - rho_c) N^a;
    - ``collapse-shifted``: against (rho_eff - rho_c - c N^(-2/3)) N^(1/2), c the best shift
      (:func:`shifted_collapses`);
    - ``collapse-quality``: the collapse residual against the exponent a;
    - ``agreement``: how often a city's fate is its start's eq. (2) fate, against N;
    - ``transition``: midpoint and width (in u = (rho - rho_c) N^(1/2)) of the fraction that
      unjams and of the fraction whose start unjams under eq. (2), against N;
    - ``median-time``: median unjamming time of the runs that unjam, at rho_c, against N;
    - ``below``: P_unjam against N at the fixed distances below rho_c.
    """
    if panel not in PANELS:
        raise SchellingError(f"no panel {panel!r}; the panels are {', '.join(PANELS)}")
    ax = _style.new_axes(ax)
    {"survival": _draw_survival, "p_unjam": _draw_p, "collapse-1/2": _draw_p,
     "collapse-2/3": _draw_p, "collapse-shifted": _draw_p, "collapse-quality": _draw_quality,
     "agreement": _draw_agreement, "transition": _draw_transition,
     "median-time": _draw_median,
     "below": _draw_below}[panel](ds, ax, panel)
    return _style.finish(ax)


def _draw_survival(ds: xr.Dataset, ax: Axes, panel: str) -> None:
    colours = _colours(ds["N"].values)
    t = ds["t"].values
    for N, c in colours.items():
        i = nearest_point(ds, N, 0.0)
        ax.step(t, ds["S"].values[i], where="post", color=c,
                label=f"N = {N}, $\\rho-\\rho_c$ = {ds['delta'].values[i]:.1e}")
        ax.fill_between(t, ds["S_lo"].values[i], ds["S_hi"].values[i], step="post",
                        color=c, alpha=0.15, lw=0)
    ax.set_ylim(0, 1.02)
    ax.set_xlim(0, float(t[-1]))
    ax.set_xlabel("time $t$")
    ax.set_ylabel("$S(t)$ = P(still jammed)")
    ax.legend(fontsize="xx-small", frameon=False, loc="lower left")


def _draw_p(ds: xr.Dataset, ax: Axes, panel: str) -> None:
    colours = _colours(ds["N"].values)
    analysis_ = json.loads(ds.attrs.get("analysis", "{}"))
    exponent = {"p_unjam": 0.0, "collapse-1/2": 0.5, "collapse-2/3": 2.0 / 3.0,
                "collapse-shifted": 0.5}[panel]
    shift = 0.0
    if panel == "collapse-shifted":
        best = analysis_.get("collapse_shifted", {}).get("a=1/2, b=2/3", {})
        shift = float(best.get("c", 0.0))
    for N, c in colours.items():
        sel = np.flatnonzero(ds["N"].values == N)
        sel = sel[np.argsort(ds["delta"].values[sel])]
        x = (ds["delta"].values[sel] - shift * float(N) ** (-2.0 / 3.0)) * float(N) ** exponent
        p = ds["p_unjam"].values[sel]
        err = [p - ds["p_unjam_lo"].values[sel], ds["p_unjam_hi"].values[sel] - p]
        ax.errorbar(x, p, yerr=err, fmt="o-", ms=3, lw=0.8, capsize=1.5, color=c,
                    label=f"N = {N}")
    if exponent == 0:
        ax.set_xscale("symlog", linthresh=1e-4)
        ax.set_xlabel(r"$\rho_\mathrm{eff} - \rho_c$")
    else:
        name = "1/2" if exponent == 0.5 else "2/3"
        if panel == "collapse-shifted":
            q = analysis_.get("collapse_shifted", {}).get("a=1/2, b=2/3", {}).get("quality")
            ax.set_xlabel(rf"$(\rho_\mathrm{{eff}} - \rho_c - {shift:.2g}\,N^{{-2/3}})\,"
                          r"N^{1/2}$")
        else:
            q = analysis_.get("collapse", {}).get(name, {}).get("quality")
            ax.set_xlabel(rf"$(\rho_\mathrm{{eff}} - \rho_c)\, N^{{{name}}}$")
        if q is not None:
            ax.set_title(f"collapse residual {q:.3g}", fontsize="small")
        u = json.loads(ds.attrs["parameters"]).get("u") or []
        if u:  # show the u grid (the fixed distances below rho_c may lie far to the left)
            stretch = float(np.max(ds["N"].values)) ** (exponent - 0.5)
            pad = 0.05 * stretch
            ax.set_xlim(min(u) * stretch - pad, max(u) * stretch + pad)
    ax.axvline(0.0, color="0.7", lw=0.6)
    ax.set_ylim(-0.02, 1.02)
    ax.set_ylabel(r"$P_\mathrm{unjam}(t_\mathrm{max})$")
    ax.legend(fontsize="xx-small", frameon=False, loc="upper left")


def _draw_quality(ds: xr.Dataset, ax: Axes, panel: str) -> None:
    a = json.loads(ds.attrs["analysis"])
    scan = a.get("exponent_scan")
    if scan is None:
        raise SchellingError("the collapse-quality panel needs more than one city size")
    ax.plot(scan["exponents"], scan["quality"], "-", color=_style.THEORY)
    for name, c in a["collapse"].items():
        ax.plot([c["exponent"]], [c["quality"]], "o", ms=5, label=f"a = {name}: {c['quality']:.3g}")
    lo, hi = scan["best_ci"]
    ax.axvspan(lo, hi, color="0.85", lw=0, label=f"best a = {scan['best']:.2f} "
                                                 f"[{lo:.2f}, {hi:.2f}]")
    ax.axhline(1.0, color="0.6", lw=0.6, ls="--")
    ax.set_yscale("log")
    ax.set_xlabel("exponent $a$ of $(\\rho-\\rho_c) N^a$")
    ax.set_ylabel("collapse residual")
    ax.legend(fontsize="x-small", frameon=False)


def _draw_agreement(ds: xr.Dataset, ax: Axes, panel: str) -> None:
    a = json.loads(ds.attrs["analysis"])["agreement"]
    sizes = np.array(sorted(int(k) for k in a))
    for key, label, fmt in (("agreement_near", r"$|\rho-\rho_c| N^{1/2} \leq 0.2$", "o-"),
                            ("p_unjam_if_predicted_unjams", "P(unjam | eq. (2) unjams)", "^--"),
                            ("p_unjam_if_predicted_jams", "P(unjam | eq. (2) jams)", "v--")):
        vals = [a[str(s)].get(key) for s in sizes]
        ok = [v is not None and v["n"] > 0 for v in vals]
        x = sizes[ok]
        v = np.array([vals[i]["value"] for i in range(len(vals)) if ok[i]])
        lo = np.array([vals[i]["ci"][0] for i in range(len(vals)) if ok[i]])
        hi = np.array([vals[i]["ci"][1] for i in range(len(vals)) if ok[i]])
        ax.errorbar(x, v, yerr=[v - lo, hi - v], fmt=fmt, ms=4, capsize=2, label=label)
    ax.set_xscale("log")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("city size $N$")
    ax.set_ylabel("fraction")
    ax.legend(fontsize="x-small", frameon=False)


def _draw_transition(ds: xr.Dataset, ax: Axes, panel: str) -> None:
    fits = json.loads(ds.attrs["analysis"])["transition"]
    sizes = np.array(sorted(int(k) for k in fits))
    styles = {("observed", "u0"): ("o-", "C0", "midpoint $u_0$, cities"),
              ("predicted", "u0"): ("o--", "C1", "midpoint $u_0$, own start's eq. (2)"),
              ("observed", "w"): ("s-", "C0", "width $w$, cities"),
              ("predicted", "w"): ("s--", "C1", "width $w$, own start's eq. (2)")}
    for (which, name), (fmt, colour, label) in styles.items():
        v = np.array([fits[str(s)].get(which, {}).get(name, math.nan) for s in sizes])
        e = np.array([fits[str(s)].get(which, {}).get(f"{name}_se", math.nan) for s in sizes])
        ok = np.isfinite(v)
        ax.errorbar(sizes[ok], v[ok], yerr=np.nan_to_num(e[ok]), fmt=fmt, color=colour,
                    ms=4, capsize=2, mfc="white" if name == "w" else colour, label=label)
    ax.axhline(0.0, color="0.7", lw=0.6)
    ax.set_xscale("log")
    ax.set_xlabel("city size $N$")
    ax.set_ylim(-0.012, 0.16)
    ax.set_ylabel(r"in units of $(\rho_\mathrm{eff}-\rho_c) N^{1/2}$")
    ax.legend(fontsize="xx-small", frameon=False, ncol=2, loc="upper center")


def _draw_median(ds: xr.Dataset, ax: Axes, panel: str) -> None:
    sizes = sorted(int(s) for s in np.unique(ds["N"].values))
    rows = [nearest_point(ds, N, 0.0) for N in sizes]
    series = (("median_unjammed", "o", "x falls below the lower level"),
              ("median_leave", "s", "x last above the upper level"))
    for which, marker, label in series:
        med, lo, hi = (ds[f"{which}{end}"].values[rows] for end in ("", "_lo", "_hi"))
        ok = np.isfinite(med)
        x = np.array(sizes)[ok]
        ax.errorbar(x, med[ok], yerr=[med[ok] - lo[ok], hi[ok] - med[ok]], fmt=marker,
                    color=_style.SIMULATION, mfc="white" if marker == "s" else None, capsize=2,
                    label=f"median: {label}")
        fit = median_growth(ds, which)
        if fit is not None:
            xs = np.geomspace(x.min(), x.max(), 50)
            ax.plot(xs, np.exp(fit["intercept"]) * xs ** fit["slope"], "-", color="0.6",
                    lw=0.8, label=f"$\\propto N^{{{fit['slope']:.2f} \\pm "
                                  f"{fit['slope_stderr']:.2f}}}$")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("city size $N$")
    ax.set_ylabel(r"time of cities that unjam, $\rho \approx \rho_c$")
    ax.legend(fontsize="xx-small", frameon=False)


def _draw_below(ds: xr.Dataset, ax: Axes, panel: str) -> None:
    below = json.loads(ds.attrs["analysis"]).get("below", {})
    for k, (d, rows) in enumerate(below.items()):
        sizes = np.array(sorted(int(n) for n in rows))
        if not sizes.size:
            continue
        p = np.array([rows[str(n)]["p_unjam"] for n in sizes])
        fit = np.array([rows[str(n)]["probit_p"] for n in sizes])
        ci = np.array([rows[str(n)]["p_unjam_ci"] for n in sizes])
        ax.errorbar(sizes, p, yerr=[p - ci[:, 0], ci[:, 1] - p], fmt="o-", ms=4, capsize=2,
                    color=f"C{k}", label=rf"$\rho - \rho_c = {float(d):g}$")
        ax.plot(sizes, fit, "--", color=f"C{k}", lw=0.8,
                label="its N's probit fit" if k == 0 else None)
    ax.set_xscale("log")
    ax.set_xlabel("city size $N$")
    ax.set_ylabel(r"$P_\mathrm{unjam}(t_\mathrm{max})$")
    ax.legend(fontsize="x-small", frameon=False)


def save_images(ds: xr.Dataset, directory: str | Path, *, panels: tuple[str, ...] = PANELS,
                dpi: int = 110) -> list[Path]:
    """Draw each panel and write it as ``directory/finite-cities-<panel>.png`` ('/' -> '-')."""
    import matplotlib.pyplot as plt

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for panel in panels:
        ax = draw(ds, panel=panel)
        path = directory / f"finite-cities-{panel.replace('/', '-')}.png"
        ax.figure.savefig(path, dpi=dpi)
        plt.close(ax.figure)
        paths.append(path)
    return paths
