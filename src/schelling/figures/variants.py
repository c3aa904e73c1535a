"""Model A beyond the paper's rule (docs/rules.md), drawn: ``draw(ds, ax=None) -> Axes`` for
the data of :func:`schelling.studies.rule_variants.compute` (re-exported here, with
:data:`STUDIES`).

Not one of the paper's figures (not in :data:`schelling.figures.FIGURES`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

from ..errors import SchellingError
from ..studies.rule_variants import RHO_GRID, STUDIES, compute, json_param
from . import _style

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["RHO_GRID", "STUDIES", "compute", "draw", "json_param"]


# ----------------------------------------------------------------------------------------
# drawing
# ----------------------------------------------------------------------------------------
def _draw_curves(ax: Axes, ds: xr.Dataset, curves: dict[str, np.ndarray],
                 marks: dict[str, float]) -> None:
    colours = ["black", "#b2182b", "#2166ac", "#4d9221", "0.5", "#762a83"]
    for (label, x), colour in zip(curves.items(), colours, strict=False):
        ax.plot(ds["rho"], x, "-", color=colour, lw=1.2, label=label)
        rc = marks.get(label, math.nan)
        if math.isfinite(rc):
            ax.axvline(rc, color=colour, lw=0.7, ls=":")
    ax.set_xlabel(r"vacancy density $\rho$")
    ax.set_ylabel(r"$x_\infty$")
    ax.set_ylim(-0.02, 0.55)
    ax.legend(fontsize=7, frameon=False)


def draw(ds: xr.Dataset, ax: Axes | None = None) -> Axes:
    """Draw a study computed by :func:`compute`."""
    study = ds.attrs.get("study")
    ax = _style.new_axes(ax)
    if study == "asymmetric":
        curves = {f"$(T_A, T_B) = {p}$, $\\rho_c = {float(r):.5f}$": ds["x_inf"].sel(pair=p).values
                  for p, r in zip(ds["pair"].values, ds["rho_c"].values, strict=True)}
        marks = dict(zip(curves, ds["rho_c"].values.tolist(), strict=True))
        _draw_curves(ax, ds, curves, marks)
    elif study == "phi":
        ax.errorbar(ds["phi"], ds["rho_c"], yerr=[ds["rho_c"] - ds["rho_c_low"],
                                                  ds["rho_c_high"] - ds["rho_c"]],
                    fmt="o-", color="black", ms=4, lw=1)
        ax.set_xlabel(r"fraction of A agents $\phi$")
        ax.set_ylabel(r"$\rho_c$")
    elif study == "push":
        T = int(json_param(ds, "T_curves"))
        i = list(ds["T"].values).index(T)
        curves = {f"paper's rule, $\\rho_c = {float(ds['paper_rho_c'][i]):.7f}$":
                  ds["paper_x_inf"].values,
                  f"push moves, $\\rho_c = {float(ds['push_rho_c'][i]):.7f}$":
                  ds["push_x_inf"].values}
        marks = dict(zip(curves, (float(ds["paper_rho_c"][i]), float(ds["push_rho_c"][i])),
                         strict=True))
        _draw_curves(ax, ds, curves, marks)
        ax.set_title(f"K = {json_param(ds, 'K')}, T = {T}", fontsize=8)
    elif study == "thaw":
        inv = 1.0 / ds["temperature"].values
        ax.semilogy(inv, ds["t_segregate"], "o", color="black", ms=4, label="eq. (2)")
        slope, icpt = ds.attrs["fit_slope"], ds.attrs["fit_intercept"]
        if math.isfinite(slope):
            grid = np.linspace(inv.min(), inv.max(), 50)
            ax.semilogy(grid, np.exp(icpt + slope * grid), "-", color="#b2182b", lw=1,
                        label=f"$e^{{{icpt:.2f}}}\\, e^{{{slope:.3f}/\\tau}}$")
        ax.set_xlabel(r"$1/\tau$")
        ax.set_ylabel("time to segregate")
        ax.legend(fontsize=7, frameon=False)
    elif study == "temperature":
        curves = {(r"$\tau = 0$ (threshold rule)" if tau == 0 else f"$\\tau = {tau:g}$"):
                  ds["x_inf"].sel(temperature=tau).values for tau in ds["temperature"].values}
        _draw_curves(ax, ds, curves, {})
    else:
        raise SchellingError(f"not a study of schelling.studies.rule_variants: {study!r}")
    return _style.finish(ax)
