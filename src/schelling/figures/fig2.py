"""Paper Fig. 2: x(t) just above the jamming point, theory against ten simulation runs.

Model A, K = 9, T = 3, rho = 0.08 (just above rho_c = 0.0796): eq. (2) from the well-mixed
start (black line, converged adaptive integrator) and ``runs`` stochastic runs on N = 1000
patches (grey lines, the default engine, auto). The theory lingers near the jammed state and
then drops; the finite cities drop at random times, or stay jammed (paper section II).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr

from ..seeds import SeedLike, resolve_seed
from ..wellmixed import WellMixed
from ..wellmixed.meanfield import integrate
from ..wellmixed.params import JAM_THRESHOLD
from . import _style
from ._base import (
    check_positive,
    figure_attrs,
    preset_name,
    resolve_settings,
    seed_for,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes

FIGURE = "fig2"
STOCHASTIC = True
#: x below which a run counts as unjammed (as :mod:`schelling.wellmixed.stochastic`)
UNJAMMED_LEVEL = JAM_THRESHOLD


@dataclass(frozen=True)
class Settings:
    """What Fig. 2 computes."""

    K: int = 9
    T: int = 3
    rho: float = 0.08
    N: int = 1000
    runs: int = 10
    t_max: float = 5000.0
    n_t: int = 501

    def validate(self) -> None:
        WellMixed(self.K, self.T)
        for name in ("N", "runs", "n_t"):
            check_positive(name, getattr(self, name), integer=True)
        check_positive("t_max", self.t_max)
        check_positive("rho", self.rho)


FULL = Settings()
QUICK = Settings()  # already quick (about a second)


def compute(*, quick: bool = False, seed: SeedLike = 1, progress: bool | None = None,
            settings: Settings | None = None, **overrides: Any) -> xr.Dataset:
    """The data of Fig. 2: ``x_mf`` (t) and ``x_sim`` (replicate, t) on one time grid of
    ``n_t`` points from 0 to ``t_max``, with ``unjamming_time`` (replicate) and attributes
    ``mf_drop_time`` (when the theory's x falls below 1/4) and ``unjammed_runs``.

    Run ``i`` is replicate ``i`` of ``WellMixed(K, T).simulate(N=N, rho=rho, ...,
    seed=ds.attrs['simulation_seed'])``, so it can be rerun alone.
    """
    s = resolve_settings(FIGURE, QUICK if quick else FULL, settings, overrides)
    s.validate()
    seed = resolve_seed(seed)
    model = WellMixed(s.K, s.T)
    t = np.linspace(0.0, s.t_max, s.n_t)
    tr = integrate(model, s.rho, t_max=s.t_max, t_eval=t)
    sim_seed = seed_for(seed, FIGURE, "wellmixed", rho=s.rho, N=s.N)
    ens = model.simulate(N=s.N, rho=s.rho, t_max=s.t_max, replicates=s.runs, seed=sim_seed,
                         t_eval=t, jam_threshold=UNJAMMED_LEVEL, progress=progress)
    x_mf = tr.x
    below = np.flatnonzero(x_mf < UNJAMMED_LEVEL)
    t_drop = float(t[below[0]]) if below.size else math.nan
    unjam = ens.unjamming_time.values
    ds = xr.Dataset(
        {
            "x_mf": ("t", x_mf, {"long_name": "x(t) of eq. (2), well-mixed start"}),
            "x_sim": (("replicate", "t"), ens.x.values,
                      {"long_name": f"x(t), Model A, N = {s.N}"}),
            "unjamming_time": ("replicate", unjam,
                               {"long_name": f"first time x < {UNJAMMED_LEVEL} (NaN: never)"}),
        },
        coords={"t": t, "replicate": ens.data["replicate"].values},
    )
    ds.attrs.update(figure_attrs(
        FIGURE, s, seed, preset_name(s, FULL, QUICK),
        engine="mean field: adaptive Dormand-Prince; Model A: auto (micro or rejection-free)",
        caption=f"x(t) at rho = {s.rho}, K = {s.K}, T = {s.T}, from t = 0 to {s.t_max:g}: "
                f"eq. (2) (black) and {s.runs} runs on N = {s.N} patches (grey)",
        simulation_seed=str(sim_seed), mf_outcome=tr.outcome, mf_drop_time=t_drop,
        unjammed_runs=int(np.sum(np.isfinite(unjam))), rho_effective=ens.rho_effective))
    return ds


def summary(ds: xr.Dataset) -> dict[str, Any]:
    """The numbers of Fig. 2 that the report shows."""
    unjam = ds["unjamming_time"].values
    done = unjam[np.isfinite(unjam)]
    params = json.loads(ds.attrs["parameters"])
    return {
        "rho": params["rho"], "N": params["N"],
        "runs": int(ds.sizes["replicate"]),
        "unjammed_runs": int(done.size),
        "unjamming_time_min": float(done.min()) if done.size else math.nan,
        "unjamming_time_max": float(done.max()) if done.size else math.nan,
        "mf_drop_time": float(ds.attrs.get("mf_drop_time", math.nan)),
        "t_max": float(ds["t"].values[-1]),
        "x_jammed_runs_end": float(ds["x_sim"].values[~np.isfinite(unjam), -1].mean())
        if (~np.isfinite(unjam)).any() else math.nan,
    }


def draw(ds: xr.Dataset, ax: Axes | None = None) -> Axes:
    """Draw Fig. 2: the runs in grey, the theory in black on top. Returns the Axes."""
    ax = _style.new_axes(ax)
    params = json.loads(ds.attrs["parameters"])
    t = ds["t"].values
    for i, x in enumerate(ds["x_sim"].values):
        ax.plot(t, x, "-", color=_style.RUNS, lw=0.8,
                label=f"simulations, N = {params['N']}" if i == 0 else None)
    ax.plot(t, ds["x_mf"].values, "-", color=_style.THEORY, lw=1.6, label="theory, eq. (2)")
    ax.set_xlim(0, float(t[-1]))
    ax.set_ylim(-0.02, 0.55)
    ax.set_xlabel("time $t$")
    ax.set_ylabel("interface density $x$")
    ax.set_title(rf"$\rho = {params['rho']}$, $K = {params['K']}$, $T = {params['T']}$",
                 fontsize="small")
    ax.legend(fontsize="x-small", frameon=False, loc="lower left")
    return _style.finish(ax)
