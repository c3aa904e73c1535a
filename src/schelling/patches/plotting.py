"""Pictures of Model B on a graph: Fig. 4's lower panel on any graph, and the graph drawn as
a map coloured by a field per patch (e.g. zeta = alpha - beta). Each takes ``ax=None`` and
returns the Axes."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.axes import Axes

    from .graphs import Graph


def _axes(ax: Axes | None) -> Axes:
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots()
    return ax


def plot_compare(cmp: xr.Dataset, ax: Axes | None = None, *, replicate: int | None = None
                 ) -> Axes:
    """``<|zeta|>(t)`` of one run (default: the first) beside the linear theory (dashed) and
    the mean field (dotted) from its own start: :meth:`Patches.compare`'s result."""
    ax = _axes(ax)
    rep = int(cmp["replicate"].values[0]) if replicate is None else replicate
    one = cmp.sel(replicate=rep)
    t = cmp["t"].values
    ax.semilogy(t, one["zeta_sim"].values, "-", label="simulation")
    ax.semilogy(t, one["zeta_linear"].values, "--", label="linear theory (P3)")
    ax.semilogy(t, one["zeta_meanfield"].values, ":", label="mean field (P1)")
    top = float(np.nanmax(one["zeta_sim"].values))
    ax.set_ylim(0.5 * float(one["zeta_sim"].values[0]), 2.0 * top)
    ax.set_xlabel("t")
    ax.set_ylabel(r"$\langle|\zeta|\rangle$")
    ax.legend(loc="lower right", fontsize="small")
    return ax


def plot_map(graph: Graph, values: Any, ax: Axes | None = None, *, cmap: str = "RdBu_r",
             vmax: float | None = None, label: str = r"$\zeta = \alpha - \beta$") -> Axes:
    """The graph as a map: its polygons (a map) or its nodes at their positions with the
    edges drawn (a lattice), coloured by ``values`` (one per patch) on a symmetric scale."""
    from matplotlib.collections import LineCollection, PolyCollection

    ax = _axes(ax)
    values = np.asarray(values, dtype=float)
    top = float(np.nanmax(np.abs(values))) if vmax is None else float(vmax)
    top = top or 1.0
    if graph.polygons is not None:
        rings, colours = [], []
        for patch, parts in enumerate(graph.polygons):
            for part in parts:
                rings.append(part)
                colours.append(values[patch])
        art = PolyCollection(rings, array=np.array(colours), cmap=cmap, edgecolors="k",
                             linewidths=0.3)
        art.set_clim(-top, top)
        ax.add_collection(art)
        ax.autoscale_view()
    else:
        pos = graph.positions
        if pos is None:
            raise ValueError("this graph has no positions to draw it with")
        e = graph.edges()
        short = np.linalg.norm(pos[e[:, 0]] - pos[e[:, 1]], axis=1) <= 1.5 * np.median(
            np.linalg.norm(pos[e[:, 0]] - pos[e[:, 1]], axis=1))  # no wrap-around edges
        ax.add_collection(LineCollection(pos[e[short]], colors="0.7", linewidths=0.5))
        art = ax.scatter(pos[:, 0], pos[:, 1], c=values, cmap=cmap, vmin=-top, vmax=top,
                         s=max(4.0, 4000.0 / graph.n), zorder=2)
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.figure.colorbar(art, ax=ax, label=label, shrink=0.8)
    return ax
