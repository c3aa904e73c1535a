"""Paper Fig. 3: the relaxation time R of eq. (3) against rho - rho_c, log-log.

R = integral_0^inf (x(t) - x_inf) dt from the well-mixed start, at rho = rho_c + delta, by
integrating eq. (2) to the segregated equilibrium (converged adaptive integrator; R is
integrated along with F). rho_c is found first by bisection to ``rho_c_tol`` with the same
integrator; delta is measured from the upper end of its bracket (the first rho known to
segregate). The paper's dashed line is a power law of exponent -1/2; we draw it through the
points (prefactor fitted at fixed slope) and report the exponent fitted freely.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr

from ..errors import SchellingError
from ..seeds import SeedLike
from ..wellmixed import WellMixed
from ..wellmixed import jamming as _jamming
from . import _style
from ._base import check_positive, figure_attrs, preset_name, resolve_settings

if TYPE_CHECKING:
    from matplotlib.axes import Axes

FIGURE = "fig3"
#: Fig. 3 is deterministic (mean field only): its data carry no seed.
STOCHASTIC = False


def _geom(lo: float, hi: float, n: int) -> tuple[float, ...]:
    return tuple(float(f"{v:.6g}") for v in np.geomspace(lo, hi, n))


@dataclass(frozen=True)
class Settings:
    """What Fig. 3 computes."""

    K: int = 9
    T: int = 3
    delta: tuple[float, ...] = _geom(1e-6, 1e-2, 17)
    rho_c_tol: float = 1e-9

    def validate(self) -> None:
        WellMixed(self.K, self.T)
        d = np.asarray(self.delta, dtype=float)
        if d.ndim != 1 or d.size < 2 or np.any(d <= 0) or np.any(np.diff(d) <= 0):
            raise SchellingError(f"delta must be an increasing list of at least two positive "
                                 f"numbers; got {self.delta!r}")
        check_positive("rho_c_tol", self.rho_c_tol)
        if d[0] < 10 * self.rho_c_tol:
            raise SchellingError(f"the smallest delta ({d[0]:g}) must be at least 10 rho_c_tol "
                                 f"= {10 * self.rho_c_tol:g}, else rho_c's error shows in R")


FULL = Settings()
QUICK = Settings(delta=_geom(1e-5, 1e-2, 7), rho_c_tol=1e-8)


def compute(*, quick: bool = False, seed: SeedLike = None, progress: bool | None = None,
            settings: Settings | None = None, **overrides: Any) -> xr.Dataset:
    """The data of Fig. 3: ``R``, ``rho``, ``x_inf``, ``t_settle`` over ``delta``; attributes
    ``rho_c`` (and its bracket), ``exponent`` (free fit of log R on log delta) with
    ``exponent_stderr``, ``prefactor``, and ``prefactor_half`` (the prefactor at exponent
    -1/2). Deterministic: ``seed`` is accepted for a uniform interface and not used."""
    s = resolve_settings(FIGURE, QUICK if quick else FULL, settings, overrides)
    s.validate()
    model = WellMixed(s.K, s.T)
    jp = _jamming.jamming_point(model, tol=s.rho_c_tol, eigen=False, progress=progress)
    if not jp.has_transition or jp.bracket is None:
        raise SchellingError(f"K={s.K}, T={s.T} has no jamming transition: {jp.note}")
    rho_c = jp.bracket[1]
    fit = _jamming.relaxation_times(model, list(s.delta), rho_c=rho_c, progress=progress)
    delta = np.asarray(fit.delta)
    R = np.asarray(fit.R)
    prefactor_half = float(np.exp(np.mean(np.log(R) + 0.5 * np.log(delta))))
    ds = xr.Dataset(
        {
            "R": ("delta", R, {"long_name": "relaxation time R, eq. (3)"}),
            "rho": ("delta", np.array([p["rho"] for p in fit.points])),
            "x_inf": ("delta", np.array([p["x_inf"] for p in fit.points])),
            "t_settle": ("delta", np.array([p["t_settle"] for p in fit.points])),
        },
        coords={"delta": delta},
    )
    ds["delta"].attrs["long_name"] = "rho - rho_c"
    ds.attrs.update(figure_attrs(
        FIGURE, s, None, preset_name(s, FULL, QUICK),
        engine="mean field: adaptive Dormand-Prince, rtol 1e-10, atol 1e-30",
        caption="R against rho - rho_c (points) and a power law of exponent -1/2 (dashed)",
        rho_c=rho_c, rho_c_lo=jp.bracket[0], rho_c_hi=jp.bracket[1],
        exponent=fit.exponent, exponent_stderr=fit.exponent_stderr, prefactor=fit.prefactor,
        prefactor_half=prefactor_half))
    return ds


def summary(ds: xr.Dataset) -> dict[str, Any]:
    """The numbers of Fig. 3 that the report compares with the paper."""
    return {k: float(ds.attrs[k]) for k in ("rho_c", "exponent", "exponent_stderr",
                                            "prefactor", "prefactor_half")} | {
        "delta_min": float(ds["delta"].min()), "delta_max": float(ds["delta"].max()),
        "points": int(ds.sizes["delta"])}


def draw(ds: xr.Dataset, ax: Axes | None = None) -> Axes:
    """Draw Fig. 3: R against rho - rho_c (open circles) and the -1/2 power law (dashed).
    Returns the Axes."""
    ax = _style.new_axes(ax, figsize=(3.6, 3.0))
    delta, R = ds["delta"].values, ds["R"].values
    ax.loglog(delta, R, "o", color=_style.THEORY, mfc="white", ms=4.5,
              label=f"eq. (2); fit: exponent {float(ds.attrs['exponent']):.3f}")
    d = np.geomspace(delta.min() / 2, delta.max() * 2, 50)
    ax.loglog(d, float(ds.attrs["prefactor_half"]) * d**-0.5, "--", color=_style.THEORY,
              lw=1.0, label=r"$\propto(\rho-\rho_c)^{-1/2}$")
    params = json.loads(ds.attrs["parameters"])
    ax.set_xlabel(r"$\rho - \rho_c$")
    ax.set_ylabel(r"$R$")
    ax.set_title(rf"$K = {params['K']}$, $T = {params['T']}$, "
                 rf"$\rho_c = {float(ds.attrs['rho_c']):.7f}$", fontsize="small")
    ax.legend(fontsize="x-small", frameon=False, loc="upper right")
    return _style.finish(ax)
