"""Beyond the paper: the phase diagram rho_c(K, T) of Model A's mean field.

The paper (section II) notes that "further numerical results suggest that the conditions
K >= 3 and T < K/2 are sufficient" for the jamming transition. This figure shows rho_c for every
3 <= K <= 30 and 1 <= T <= K/2 (the edge T = K/2 included): bisection on the outcome of
eq. (2) from the well-mixed start, the stiff integrator (CVODE), brackets of width 1e-9
(:func:`schelling.studies.phase_diagram.phase_diagram`).

By default the figure is drawn from the data that ship with the package
(``schelling/data/phase-diagram-K30.jsonl``, computed by ``schelling phase-diagram --K-max 30``);
``recompute=True`` (``schelling figure phase --recompute``) computes them again, on every core.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from importlib import resources
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr

from ..errors import SchellingError
from ..seeds import SeedLike
from . import _style
from ._base import check_positive, figure_attrs, preset_name, resolve_settings

if TYPE_CHECKING:
    from matplotlib.axes import Axes

FIGURE = "phase"
#: Deterministic (mean field only): the data carry no seed.
STOCHASTIC = False
#: The stored data: every 3 <= K <= 30, 1 <= T <= K/2 at bracket width 1e-9.
STORED = "phase-diagram-K30.jsonl"
STORED_K_MAX = 30
STORED_TOL = 1e-9


@dataclass(frozen=True)
class Settings:
    """What the phase diagram shows: 3 <= K_min <= K <= K_max, bisection to ``tol``;
    ``recompute=False`` takes the stored data (K_max <= 30, tol = 1e-9)."""

    K_min: int = 3
    K_max: int = 30
    tol: float = STORED_TOL
    recompute: bool = False

    def validate(self) -> None:
        for name in ("K_min", "K_max"):
            check_positive(name, getattr(self, name), integer=True)
        if not 3 <= self.K_min <= self.K_max:
            raise SchellingError(f"need 3 <= K_min <= K_max; got K_min={self.K_min}, "
                                 f"K_max={self.K_max}")
        check_positive("tol", self.tol)
        if not isinstance(self.recompute, bool):
            raise SchellingError(f"recompute must be true or false; got {self.recompute!r}")
        if not self.recompute and (self.K_max > STORED_K_MAX or self.tol != STORED_TOL):
            raise SchellingError(f"the stored data cover K <= {STORED_K_MAX} at tol "
                                 f"{STORED_TOL:g}; for K_max={self.K_max}, tol={self.tol:g} "
                                 "pass recompute=True (--recompute)")


FULL = Settings()
QUICK = Settings()  # stored data: already quick


def stored_points() -> list[dict[str, Any]]:
    """The points of the stored phase diagram (one dict per (K, T), as the store holds)."""
    text = resources.files("schelling").joinpath("data", STORED).read_text(encoding="utf-8")
    return [json.loads(line) for line in text.splitlines() if line.strip()]


def compute(*, quick: bool = False, seed: SeedLike = None, progress: bool | None = None,
            workers: int | None = None, settings: Settings | None = None,
            **overrides: Any) -> xr.Dataset:
    """The phase diagram as a Dataset over (K, T): ``rho_c`` (NaN where there is none),
    ``rho_c_lo``/``rho_c_hi`` (the bisection bracket) and ``has_transition`` (1 yes, 0 no,
    -1 outside the grid T <= K/2). Deterministic: ``seed`` is not used."""
    s = resolve_settings(FIGURE, QUICK if quick else FULL, settings, overrides)
    s.validate()
    if s.recompute:
        from ..studies.phase_diagram import phase_diagram

        points = phase_diagram(s.K_max, K_min=s.K_min, tol=s.tol, workers=workers,
                               progress=progress).points
        source = "recomputed"
    else:
        points = [p for p in stored_points() if s.K_min <= p["K"] <= s.K_max]
        source = f"stored data ({STORED}, schelling {points[0]['schelling_version']})"
    method = ", ".join(sorted({str(p["method"]) for p in points}))
    Ks = np.arange(s.K_min, s.K_max + 1)
    Ts = np.arange(1, s.K_max // 2 + 1)
    rc = np.full((Ks.size, Ts.size), np.nan)
    lo, hi = rc.copy(), rc.copy()
    has = np.full((Ks.size, Ts.size), -1, dtype=np.int8)
    for p in points:
        i, j = p["K"] - s.K_min, p["T"] - 1
        has[i, j] = 1 if p["has_transition"] else 0
        if p["has_transition"]:
            rc[i, j] = p["rho_c"]
            lo[i, j], hi[i, j] = p["bracket"]
    # where the scans for a transition started (a rho_c below it would have been missed)
    scan_min = max(float(p.get("scan_min", math.nan)) for p in points)
    ds = xr.Dataset(
        {"rho_c": (("K", "T"), rc, {"long_name": "rho_c of eq. (2), well-mixed start"}),
         "rho_c_lo": (("K", "T"), lo), "rho_c_hi": (("K", "T"), hi),
         "has_transition": (("K", "T"), has,
                            {"long_name": "1 transition, 0 none, -1 outside T <= K/2"})},
        coords={"K": Ks, "T": Ts})
    ds.attrs.update(figure_attrs(
        FIGURE, s, None, preset_name(s, FULL, QUICK),
        engine=f"mean field: {method}, bisection on the outcome",
        caption=f"rho_c(K, T) of eq. (2) for {s.K_min} <= K <= {s.K_max}, 1 <= T <= K/2 "
                f"(bisection to {s.tol:g}; hatched: no transition); the paper's K = 9, T = 3 "
                "circled",
        source=source, scan_min=scan_min))
    return ds


def summary(ds: xr.Dataset) -> dict[str, Any]:
    """The numbers the report states: how many points with T < K/2 have a transition, and
    how many at T = K/2 have none."""
    K = ds["K"].values[:, None]
    T = ds["T"].values[None, :]
    has = ds["has_transition"].values
    below = (2 * T < K) & (has >= 0)
    edge = (2 * T == K) & (has >= 0)
    rc = ds["rho_c"].values
    i, j = np.unravel_index(np.nanargmin(rc), rc.shape)
    params = json.loads(ds.attrs["parameters"])
    return {"K_min": params["K_min"], "K_max": params["K_max"], "tol": params["tol"],
            "scan_min": float(ds.attrs["scan_min"]),
            "points_below_half": int(below.sum()),
            "transitions_below_half": int((has[below] == 1).sum()),
            "points_at_half": int(edge.sum()), "no_transition_at_half": int((has[edge] == 0).sum()),
            "rho_c_min": float(rc[i, j]), "K_at_min": int(ds["K"].values[i]),
            "T_at_min": int(ds["T"].values[j])}


def draw(ds: xr.Dataset, ax: Axes | None = None) -> Axes:
    """Draw rho_c over (T, K): colour where there is a transition, hatched where there is
    none (T = K/2), the claim's edge T = K/2 dashed, the paper's (K, T) = (9, 3) circled.
    Returns the Axes."""
    ax = _style.new_axes(ax, figsize=(4.6, 4.0))
    K, T = ds["K"].values, ds["T"].values
    rc = np.ma.masked_invalid(ds["rho_c"].values)
    mesh = ax.pcolormesh(T, K, rc, shading="nearest", cmap="viridis", vmin=0.0)
    none = np.argwhere(ds["has_transition"].values == 0)
    for i, j in none:
        ax.add_patch(_hatched_cell(T[j], K[i]))
    k = np.linspace(K.min() - 0.5, K.max() + 0.5, 2)
    ax.plot(k / 2, k, "--", color=_style.THEORY, lw=0.9, label="T = K/2")
    if 9 in K and 3 in T:
        ax.plot([3], [9], "o", mfc="none", mec=_style.A_COLOUR, ms=9, mew=1.5,
                label="the paper's K = 9, T = 3")
    ax.figure.colorbar(mesh, ax=ax, label=r"$\rho_c$")
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlim(T.min() - 0.5, T.max() + 0.5)
    ax.set_ylim(K.min() - 0.5, K.max() + 0.5)
    ax.set_xlabel("threshold $T$")
    ax.set_ylabel("patch size $K$")
    ax.legend(fontsize="x-small", frameon=False, loc="lower right")
    return _style.finish(ax)


def _hatched_cell(T: float, K: float) -> Any:
    from matplotlib.patches import Rectangle

    return Rectangle((T - 0.5, K - 0.5), 1.0, 1.0, fill=False, hatch="////", lw=0.0,
                     edgecolor=_style.LATTICE)
