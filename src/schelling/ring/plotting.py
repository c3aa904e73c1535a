"""Pictures of Model B: the stability diagram, <|zeta|>(t) (paper Fig. 4, lower) and
snapshots of the ring (paper Fig. 4, upper). Each takes ``ax=None`` and returns the Axes."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .. import colours as _colours

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.axes import Axes

    from .stochastic import RingEnsemble


def _axes(ax: Axes | None) -> Axes:
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots()
    return ax


def plot_stability_diagram(ds: xr.Dataset, ax: Axes | None = None, *,
                           linthresh: float = 1e-3) -> Axes:
    """Draw :func:`schelling.ring.linear.stability_diagram`: the largest growth rate
    over (tau, rho) on a symmetric-log colour scale, the boundary rho*(tau) (solid),
    and the paper's line rho = 1 - 2 tau (dashed)."""
    from matplotlib.colors import SymLogNorm

    ax = _axes(ax)
    rate = ds["max_rate"].transpose("rho", "tau").values
    vmax = float(np.nanmax(np.abs(rate)))
    mesh = ax.pcolormesh(ds["tau"].values, ds["rho"].values, rate, cmap="RdBu_r",
                         norm=SymLogNorm(linthresh=linthresh, vmin=-vmax, vmax=vmax),
                         shading="auto")
    ax.figure.colorbar(mesh, ax=ax, label="largest growth rate")
    ax.plot(ds["tau"].values, ds["rho_boundary"].values, "k-", lw=1.5,
            label=r"stability boundary $\rho^*(\tau)$")
    ax.plot(ds["tau"].values, ds["rho_paper"].values, "k--", lw=1, label=r"$\rho = 1 - 2\tau$")
    ax.set_xlim(float(ds["tau"].min()), float(ds["tau"].max()))
    ax.set_ylim(float(ds["rho"].min()), float(ds["rho"].max()))
    ax.set_xlabel(r"$\tau$")
    ax.set_ylabel(r"$\rho$")
    ax.set_title(rf"Model B, homogeneous state, $\kappa = {ds.attrs['kappa']:g}$")
    ax.legend(loc="upper right", fontsize="small")
    return ax


def plot_zeta(ens: RingEnsemble, ax: Axes | None = None, *, replicate: int | None = None,
              linear: bool = True, meanfield: bool = True, **kwargs: Any) -> Axes:
    """<|zeta|>(t) of one replicate (default: the first) with the linear prediction
    (dashed) and eq. (5) (dotted), both from that replicate's own initial state."""
    ax = _axes(ax)
    rep = int(ens.data["replicate"].values[0]) if replicate is None else replicate
    t = ens.data["t"].values
    ax.semilogy(t, ens.zeta_abs_mean.sel(replicate=rep).values, "-", label="simulation",
                **kwargs)
    if linear:
        ax.semilogy(t, ens.linear_prediction(rep).zeta_abs_mean, "--", label="linear theory")
    if meanfield:
        ax.semilogy(t, ens.mean_field(rep).zeta_abs_mean, ":", label="eq. (5)")
    rho = float(ens.provenance["parameters"]["rho"])
    ax.set_ylim(top=1.5 * (1 - rho))
    ax.set_xlabel("t")
    ax.set_ylabel(r"$\langle|\zeta|\rangle$")
    ax.legend(fontsize="small")
    return ax


def plot_snapshot(alpha: Any, beta: Any, ax: Axes | None = None) -> Axes:
    """Stacked bars per patch: A density (dark red), B density (light blue), vacancies (white)."""
    ax = _axes(ax)
    alpha = np.asarray(alpha, dtype=float)
    beta = np.asarray(beta, dtype=float)
    i = np.arange(len(alpha))
    ax.bar(i, alpha, width=1.0, color=_colours.A, edgecolor="k", lw=0.3, label="A")
    ax.bar(i, beta, bottom=alpha, width=1.0, color=_colours.B, edgecolor="k", lw=0.3,
           label="B")
    ax.bar(i, 1 - alpha - beta, bottom=alpha + beta, width=1.0, color="white", edgecolor="k",
           lw=0.3, label="vacant")
    ax.set_xlim(-0.5, len(alpha) - 0.5)
    ax.set_ylim(0, 1)
    ax.set_xlabel("patch")
    ax.set_ylabel("density")
    return ax
