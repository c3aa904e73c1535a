"""Beyond the paper: the lattice's phase diagram in the style of Gauvin, Vannimenus and Nadal
(2009), and where the twin lattice jams.

``compute(...) -> Dataset`` runs :func:`schelling.studies.lattice_phases.phase_diagram` (through a
resumable sweep folder when ``out`` is given); ``draw(ds, ax=None) -> Axes`` draws the regimes
over (tolerance T, vacancy density rho) with their thresholds on top. ``draw_s`` draws <s>
against T at a few densities (their Fig. 3), ``draw_fluctuations`` the fluctuations of s.
``compute_twin`` / ``draw_twin`` / ``draw_geometry``: rho_c(L) of the twin lattice and the
neighbourhood-geometry control (:mod:`schelling.studies.lattice_jamming`).
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr

from ..studies import lattice_jamming as _jamming
from ..studies import lattice_phases as _phases
from . import _style

if TYPE_CHECKING:
    from matplotlib.axes import Axes

FIGURE = "lattice_phases"
#: Regime colours: frozen grey, segregated the paper's dark red, mixed light blue.
COLOURS = ("0.8", _style.A_COLOUR, _style.B_COLOUR)


def compute(*, quick: bool = False, seed: int = _phases.DEFAULT_SEED,
            settings: _phases.PhaseSettings | None = None,
            out: str | os.PathLike[str] | None = None, workers: int | None = None,
            progress: bool | None = None, **overrides: Any) -> xr.Dataset:
    """The phase diagram's data (:func:`schelling.studies.lattice_phases.phase_diagram`): the
    ``GAUVIN`` settings (``GAUVIN_QUICK`` with ``quick``), with fields replaced by
    ``overrides``."""
    base = settings or (_phases.GAUVIN_QUICK if quick else _phases.GAUVIN)
    return _phases.phase_diagram(base.with_(**overrides), seed=seed, out=out, workers=workers,
                                 progress=progress)


def _edges(values: np.ndarray) -> np.ndarray:
    mid = (values[1:] + values[:-1]) / 2
    return np.concatenate([[values[0] - (mid[0] - values[0])], mid,
                           [values[-1] + (values[-1] - mid[-1])]])


def draw(ds: xr.Dataset, ax: Axes | None = None) -> Axes:
    """The regimes over (T, rho): each cell coloured by the regime of most of its runs;
    Gauvin et al.'s T_f (open squares) and their T_s band (hatched, between 5/7 and 3/4)."""
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    ax = _style.new_axes(ax, figsize=(6.4, 3.6))
    T = np.asarray(ds["T"].values, dtype=float)
    rho = np.asarray(ds["rho"].values, dtype=float)
    regime = np.asarray(ds["regime"].values, dtype=float)
    regime[regime < 0] = np.nan
    ax.pcolormesh(_edges(T), _edges(rho), regime, cmap=ListedColormap(COLOURS), vmin=-0.5,
                  vmax=2.5, shading="flat", edgecolors="white", linewidth=0.3)
    lo, hi = (_fraction_value(v) for v in _phases.GAUVIN_T_S)
    ax.axvspan(lo, hi, facecolor="none", edgecolor="black", hatch="///", linewidth=0)
    their_rho = [r for r in _phases.GAUVIN_T_F if rho.min() <= r <= rho.max()]
    ax.plot([_fraction_value(_phases.GAUVIN_T_F[r]) for r in their_rho], their_rho, "s",
            mfc="none", mec="black", ms=5, label="Gauvin et al.: $T_f$")
    handles = [Patch(color=c, label=n) for c, n in zip(COLOURS, _phases.REGIMES)]
    handles += [ax.lines[-1], Patch(facecolor="none", edgecolor="black", hatch="///",
                                     label="Gauvin et al.: $T_s$")]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7,
              frameon=False)
    ax.set_xlabel("tolerance $T$ (share of unlike neighbours)")
    ax.set_ylabel(r"vacancy density $\rho$")
    ax.set_xlim(_edges(T)[0], _edges(T)[-1])
    ax.set_ylim(_edges(rho)[0], _edges(rho)[-1])
    return _style.finish(ax)


def _fraction_value(text: str) -> float:
    """3/7 -> 0.428..."""
    from fractions import Fraction

    return float(Fraction(text))


def draw_s(ds: xr.Dataset, ax: Axes | None = None,
           rhos: Sequence[float] = (0.02, 0.06, 0.12, 0.18, 0.26)) -> Axes:
    """<s> (late-time mean over runs, +- standard error) against T at the densities of
    Gauvin et al.'s Fig. 3, with their values at T = 5/7."""
    ax = _style.new_axes(ax, figsize=(5.0, 3.4))
    T = np.asarray(ds["T"].values, dtype=float)
    shades = np.linspace(0.0, 0.65, len(rhos))
    for shade, r in zip(shades, rhos):
        hits = np.flatnonzero(np.isclose(ds["rho"].values, r))
        if not hits.size:
            continue
        i = int(hits[0])
        ax.errorbar(T, ds["s_mean"].values[i], yerr=ds["s_sem"].values[i], fmt="o-", ms=3,
                    lw=0.8, color=str(shade), label=fr"$\rho$ = {r:g}")
        if r in _phases.GAUVIN_FIG3_S:
            ax.plot([5 / 7], [_phases.GAUVIN_FIG3_S[r]], "s", mfc="none", mec=str(shade), ms=6)
    ax.plot([], [], "s", mfc="none", mec="black", label="Gauvin et al. at 5/7")
    ax.set_xlabel("tolerance $T$")
    ax.set_ylabel(r"segregation coefficient $\langle s \rangle$")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=7, loc="upper left")
    return _style.finish(ax)


def draw_fluctuations(ds: xr.Dataset, ax: Axes | None = None,
                      rhos: Sequence[float] = (0.02, 0.12, 0.26, 0.40)) -> Axes:
    """chi_s = N_agents var(s) against T: its peaks mark the transitions."""
    ax = _style.new_axes(ax, figsize=(5.0, 3.4))
    T = np.asarray(ds["T"].values, dtype=float)
    for shade, r in zip(np.linspace(0.0, 0.65, len(rhos)), rhos):
        hits = np.flatnonzero(np.isclose(ds["rho"].values, r))
        if hits.size:
            ax.semilogy(T, ds["chi_s"].values[int(hits[0])], "o-", ms=3, lw=0.8,
                        color=str(shade), label=fr"$\rho$ = {r:g}")
    ax.set_xlabel("tolerance $T$")
    ax.set_ylabel(r"$\chi_s = N\,\mathrm{var}(s)$")
    if ax.lines:
        ax.legend(fontsize=7)
    return _style.finish(ax)


# ---- the twin lattice -------------------------------------------------------------------------


def compute_twin(*, quick: bool = False, seed: int = _phases.DEFAULT_SEED,
                 out: str | os.PathLike[str] | None = None, workers: int | None = None,
                 progress: bool | None = None, **overrides: Any) -> xr.Dataset:
    """rho_c(L) of the twin lattice and the geometry control
    (:func:`schelling.studies.lattice_jamming.twin_jamming`), as a Dataset."""
    base = _jamming.TWIN_QUICK if quick else _jamming.TWIN
    return _jamming.twin_jamming(base.with_(**overrides), seed=seed, out=out, workers=workers,
                                 progress=progress).data


def draw_twin(ds: xr.Dataset, ax: Axes | None = None) -> Axes:
    """rho_c against 1/L for both edges, the fitted law and its large-L value, and Model A's
    mean-field rho_c."""
    ax = _style.new_axes(ax)
    L = np.asarray(ds["L"].values, dtype=float)
    ex = json.loads(ds.attrs["extrapolation"])
    xs = np.linspace(0, 1 / L.min() * 1.05, 200)[1:]
    for b, marker in zip(ds["boundary"].values, ("o", "s")):
        ax.errorbar(1 / L, ds["rho_c"].sel(boundary=b), yerr=ds["rho_c_err"].sel(boundary=b),
                    fmt=marker, mfc="white" if b == "free" else "black", color="black", ms=4,
                    label=f"lattice, {b} edges")
        if ex.get("rho_inf") is not None and str(b) in ex["amplitudes"]:
            ax.plot(xs, ex["rho_inf"] + ex["amplitudes"][str(b)] * xs ** ex["b"], "-",
                    color=_style.LATTICE, lw=0.8)
    if ex.get("rho_inf") is not None:
        ax.errorbar([0], [ex["rho_inf"]], yerr=[ex["rho_inf_err"]], fmt="D", color="black",
                    ms=4, label=r"$L \to \infty$")
    ax.axhline(_jamming.MODEL_A_RHO_C, color="black", ls="--", lw=0.8, label="Model A")
    ax.set_xlabel("$1/L$")
    ax.set_ylabel(r"$\rho_c$")
    ax.legend(fontsize=7)
    return _style.finish(ax)


def draw_geometry(ds: xr.Dataset, ax: Axes | None = None) -> Axes:
    """rho_c of the twin rule against the clustering coefficient C of the neighbourhood graph
    (blocks = Model A, C = 1; Moore, 3/7; rewired; random, about 0)."""
    ax = _style.new_axes(ax)
    markers = {"blocks": "s", "moore": "o", "rewired": "^", "random": "v"}
    sizes = sorted(set(int(v) for v in ds["graph_L"].values))
    seen = set()
    for g in range(ds.sizes["geometry"]):
        name = str(ds["graph"].values[g])
        L = int(ds["graph_L"].values[g])
        fill = "black" if L == sizes[-1] else "white"
        label = f"{name}, L={L}" if (name, L) not in seen else None
        seen.add((name, L))
        ax.errorbar([ds["clustering"].values[g]], [ds["graph_rho_c"].values[g]],
                    yerr=[ds["graph_rho_c_err"].values[g]], fmt=markers.get(name, "o"),
                    color="black", mfc=fill, ms=5, label=label)
    ax.axhline(_jamming.MODEL_A_RHO_C, color="black", ls="--", lw=0.8,
               label="Model A (mean field)")
    ax.set_xlabel("clustering coefficient $C$ of the neighbourhoods")
    ax.set_ylabel(r"$\rho_c$")
    ax.legend(fontsize=6)
    return _style.finish(ax)
