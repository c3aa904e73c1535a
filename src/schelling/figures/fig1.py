"""Paper Fig. 1: the equilibrium interface density x_inf against the vacancy density rho.

Model A with K = 9, T = 3. Three data sets, as in the paper's caption:

- the theory (solid line): eq. (2) integrated to equilibrium from the well-mixed start
  (:func:`schelling.wellmixed.jamming.x_inf_curve`, converged adaptive integrator);
- stochastic simulations of Model A on N = 1000 patches (black circles): mean and one standard
  deviation of x at ``t_max`` over ``samples`` random cities (the paper: 100);
- the lattice twin of Model A (grey squares; docs/conventions.md, "Lattice rules": L x L
  sites, Moore neighbourhood, the same T), mean and standard deviation over
  ``lattice_samples`` cities.

"Equilibrium" for a finite city means x at ``t_max`` (1e4 for Model A, 2000 lattice units =
L*L steps each for the lattice): a city below the transition freezes for good (detected
exactly), one above it segregates; near rho_c a finite city unjams at a random time, hence the
large error bars there, and the segregated lattice keeps coarsening slowly (its x at 2000 is
~0.02, still falling). The FULL preset uses the paper's 100 samples for both Model A and the
lattice (whose runs cost ~50 times more; see ``schelling reproduce --help`` for the run time).

The jamming point rho_c is found by bisection on the outcome of eq. (2): with the converged
integrator (and, independently, by extrapolating the slowest eigenvalue of the jammed end
states to zero, fitted with and without its highest-order term), and with forward Euler at
each step size of ``euler_dt`` (the first, 0.01, is the paper's scheme behind its 0.079615;
the others measure how rho_c moves with the step, docs/conventions.md, "Euler step").
Where the finite systems change from jammed to segregated is read off where their mean x falls
through 1/4 (half way between the jammed x ~ 0.45 and the segregated x ~ 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr

from ..errors import SchellingError
from ..lattice import Lattice
from ..seeds import SeedLike, resolve_seed
from ..wellmixed import WellMixed
from ..wellmixed import jamming as _jamming
from ..wellmixed.params import JAM_THRESHOLD
from . import _style
from ._base import (
    Task,
    check_grid,
    check_positive,
    figure_attrs,
    first_crossing,
    preset_name,
    resolve_settings,
    run_tasks,
    seed_for,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes

FIGURE = "fig1"
STOCHASTIC = True
#: x below which a finite city counts as segregated (half way between jammed and segregated)
TRANSITION_LEVEL = JAM_THRESHOLD


def _grid(start: float, stop: float, step: float) -> tuple[float, ...]:
    n = round((stop - start) / step)
    return tuple(round(start + i * step, 10) for i in range(n + 1))


@dataclass(frozen=True)
class Settings:
    """What Fig. 1 computes. ``euler_tol=None`` skips the Euler jamming points; ``euler_dt``
    lists the Euler step sizes (the first is compared with the paper's value)."""

    K: int = 9
    T: int = 3
    rho_mf: tuple[float, ...] = _grid(0.01, 0.30, 0.002)
    rho_sim: tuple[float, ...] = _grid(0.02, 0.30, 0.01)
    N: int = 1000
    samples: int = 100
    t_max: float = 1e4
    lattice_rho: tuple[float, ...] = _grid(0.02, 0.30, 0.01)
    lattice_L: int = 95
    lattice_samples: int = 100
    lattice_t_max: float = 2000.0
    rho_c_tol: float = 1e-9
    rho_c_eigen: bool = True
    euler_dt: tuple[float, ...] = (0.01, 0.02, 0.04)
    euler_tol: float | None = 1e-7

    def validate(self) -> None:
        WellMixed(self.K, self.T)
        for name in ("rho_mf", "rho_sim", "lattice_rho"):
            check_grid(name, getattr(self, name))
        for name in ("N", "samples", "lattice_L", "lattice_samples"):
            check_positive(name, getattr(self, name), integer=True)
        for name in ("t_max", "lattice_t_max", "rho_c_tol"):
            check_positive(name, getattr(self, name))
        if self.euler_tol is not None:
            check_positive("euler_tol", self.euler_tol)
            if not self.euler_dt or len(set(self.euler_dt)) != len(self.euler_dt):
                raise SchellingError(f"euler_dt must list distinct step sizes; "
                                     f"got {self.euler_dt!r}")
            for dt in self.euler_dt:
                check_positive("euler_dt", dt)
        Lattice(self.lattice_L, T=self.T, rule="twin")


FULL = Settings()
QUICK = Settings(rho_mf=_grid(0.01, 0.30, 0.01), rho_sim=_grid(0.02, 0.30, 0.02), samples=10,
                 t_max=5e3, lattice_rho=_grid(0.02, 0.30, 0.02), lattice_samples=4,
                 lattice_t_max=1000.0, rho_c_tol=1e-7, rho_c_eigen=False, euler_tol=1e-6)


# ----------------------------------------------------------------------------------------
# tasks (module level: they may run in worker processes)
# ----------------------------------------------------------------------------------------
def _task_rho_c(K: int, T: int, method: str, dt: float, tol: float, eigen: bool
                ) -> dict[str, Any]:
    jp = _jamming.jamming_point(WellMixed(K, T), tol=tol, method=method, dt=dt, eigen=eigen,
                                progress=False)
    return {"rho_c": jp.rho_c, "bracket": jp.bracket,
            "eigen": jp.eigenvalue_estimate,
            "eigen_truncated": None if jp.eigenvalue is None else _eigen_without_last_term(
                jp.eigenvalue.rho, jp.eigenvalue.growth_rate),
            "integrations": jp.integrations}


def _eigen_without_last_term(rho: list[float], lam: list[float]) -> float:
    """rho_c from the same end states fitted without the lambda^4 term of
    :func:`schelling.wellmixed.jamming.eigenvalue_estimate`: the two fits differ by about
    the truncation error of the extrapolation."""
    lam_ = np.asarray(lam, dtype=float)
    design = np.vstack([np.ones_like(lam_), lam_**2, np.abs(lam_) ** 3]).T
    coef, *_ = np.linalg.lstsq(design, np.asarray(rho, dtype=float), rcond=None)
    return float(coef[0])


def _task_mean_field(K: int, T: int, rho: tuple[float, ...]) -> dict[str, Any]:
    ds = _jamming.x_inf_curve(WellMixed(K, T), list(rho), progress=False)
    return {"x_inf": ds["x_inf"].values, "outcome": ds["outcome"].values.astype(str),
            "t_settle": ds["t_settle"].values}


def _task_wellmixed(K: int, T: int, N: int, rho: float, t_max: float, samples: int, seed: int
                    ) -> dict[str, Any]:
    ens = WellMixed(K, T).simulate(N=N, rho=rho, t_max=t_max, replicates=samples, seed=seed,
                                   t_eval=[0.0, t_max], progress=False)
    return {"x": ens.x.values[:, -1], "rho_effective": ens.rho_effective}


def _task_lattice(L: int, T: int, rho: float, t_max: float, samples: int, seed: int
                  ) -> dict[str, Any]:
    ens = Lattice(L, T=T, rule="twin").simulate(rho, t_max, replicates=samples, seed=seed,
                                                record_every=t_max, keep_final=False,
                                                progress=False)
    return {"x": ens.x.values[:, -1], "frozen": ens.data["frozen"].values.astype(np.int8)}


# ----------------------------------------------------------------------------------------
# compute
# ----------------------------------------------------------------------------------------
def compute(*, quick: bool = False, seed: SeedLike = 1, progress: bool | None = None,
            workers: int | None = None, settings: Settings | None = None,
            **overrides: Any) -> xr.Dataset:
    """The data of Fig. 1 (see the module docstring), as one Dataset with provenance.

    ``quick`` picks the :data:`QUICK` preset (else :data:`FULL`); ``overrides`` replace single
    fields of :class:`Settings`. ``workers`` processes share the simulations (default: all
    cores); the numbers do not depend on it, since each rho point has its own seed.

    Variables: ``x_mf`` and ``outcome_mf`` over ``rho_mf``; ``x_sim`` (rho_sim, sample) with
    ``x_sim_mean``, ``x_sim_std``, ``segregated_fraction_sim``; ``x_lattice`` (rho_lattice,
    lattice_sample) with ``x_lattice_mean``, ``x_lattice_std``, ``frozen_fraction_lattice``.
    ``rho_c_euler`` with ``rho_c_euler_lo``/``_hi`` (its bracket) over ``euler_dt``.
    Attributes: ``rho_c`` (converged; ``rho_c_lo``, ``rho_c_hi`` its bracket; ``rho_c_eigen`` and
    ``rho_c_eigen_truncated``, the extrapolation fitted with and without its last term),
    ``sim_transition``, ``lattice_transition``.
    """
    s = resolve_settings(FIGURE, QUICK if quick else FULL, settings, overrides)
    s.validate()
    seed = resolve_seed(seed)
    res = run_tasks(_tasks(s, seed), workers=workers, progress=progress, desc="Fig. 1")
    ds = _dataset(s, seed, res)
    euler_dts = s.euler_dt if s.euler_tol is not None else ()
    if euler_dts:
        euler = [res[("rho_c_euler", dt)] for dt in euler_dts]
        ds["rho_c_euler"] = ("euler_dt", np.array([e["rho_c"] for e in euler]),
                             {"long_name": "rho_c of eq. (2) with forward Euler at this step"})
        ds["rho_c_euler_lo"] = ("euler_dt", np.array([e["bracket"][0] for e in euler]))
        ds["rho_c_euler_hi"] = ("euler_dt", np.array([e["bracket"][1] for e in euler]))
        ds = ds.assign_coords(euler_dt=np.array(euler_dts, dtype=float))
    ds.attrs.update(_attrs(s, seed, res["rho_c"], ds))
    return ds


def _tasks(s: Settings, seed: int) -> list[Task]:
    """The tasks of Fig. 1: rho_c, the mean-field curve, Euler's rho_c, the simulations."""
    K, T = s.K, s.T
    tasks = [Task("rho_c", _task_rho_c, dict(K=K, T=T, method="adaptive", dt=0.01,
                                             tol=s.rho_c_tol, eigen=s.rho_c_eigen), cost=15.0),
             Task("mf", _task_mean_field, dict(K=K, T=T, rho=s.rho_mf),
                  cost=0.015 * len(s.rho_mf))]
    euler_dts = s.euler_dt if s.euler_tol is not None else ()
    for dt in euler_dts:
        tasks.append(Task(("rho_c_euler", dt), _task_rho_c,
                          dict(K=K, T=T, method="euler", dt=dt, tol=s.euler_tol, eigen=False),
                          cost=0.57 / dt * math.sqrt(1e-7 / s.euler_tol)))
    for rho in s.rho_sim:
        sd = seed_for(seed, FIGURE, "wellmixed", rho=rho, N=s.N)
        tasks.append(Task(("sim", rho), _task_wellmixed,
                          dict(K=K, T=T, N=s.N, rho=rho, t_max=s.t_max, samples=s.samples,
                               seed=sd),
                          cost=s.samples * s.N * s.t_max * 2e-8 * (0.2 + rho)))
    for rho in s.lattice_rho:
        sd = seed_for(seed, FIGURE, "lattice", rho=rho, L=s.lattice_L)
        tasks.append(Task(("lattice", rho), _task_lattice,
                          dict(L=s.lattice_L, T=T, rho=rho, t_max=s.lattice_t_max,
                               samples=s.lattice_samples, seed=sd),
                          cost=s.lattice_samples * s.lattice_L**2 * s.lattice_t_max * 2e-8
                          * (1.0 if rho > 0.1 else 0.05)))
    return tasks


def _dataset(s: Settings, seed: int, res: dict[Any, Any]) -> xr.Dataset:
    """The curves and the runs of Fig. 1 as a Dataset (the Euler steps added by compute)."""
    x_sim = np.stack([res[("sim", r)]["x"] for r in s.rho_sim])
    x_lat = np.stack([res[("lattice", r)]["x"] for r in s.lattice_rho])
    frozen = np.stack([res[("lattice", r)]["frozen"] for r in s.lattice_rho])
    seg_sim = (x_sim < TRANSITION_LEVEL).mean(axis=1)
    ddof = 1 if s.samples > 1 else 0
    lddof = 1 if s.lattice_samples > 1 else 0
    ds = xr.Dataset(
        {
            "x_mf": ("rho_mf", res["mf"]["x_inf"],
                     {"long_name": "x_inf of eq. (2) from the well-mixed start"}),
            "outcome_mf": ("rho_mf", res["mf"]["outcome"]),
            "t_settle_mf": ("rho_mf", res["mf"]["t_settle"]),
            "x_sim": (("rho_sim", "sample"), x_sim,
                      {"long_name": f"x at t = {s.t_max:g}, Model A, N = {s.N}"}),
            "x_sim_mean": ("rho_sim", x_sim.mean(axis=1)),
            "x_sim_std": ("rho_sim", x_sim.std(axis=1, ddof=ddof)),
            "segregated_fraction_sim": ("rho_sim", seg_sim,
                                        {"long_name": f"fraction of runs with x < "
                                                      f"{TRANSITION_LEVEL}"}),
            "rho_effective_sim": ("rho_sim",
                                  np.array([res[("sim", r)]["rho_effective"] for r in s.rho_sim])),
            "x_lattice": (("rho_lattice", "lattice_sample"), x_lat,
                          {"long_name": f"x at t = {s.lattice_t_max:g}, twin lattice, "
                                        f"L = {s.lattice_L}"}),
            "x_lattice_mean": ("rho_lattice", x_lat.mean(axis=1)),
            "x_lattice_std": ("rho_lattice", x_lat.std(axis=1, ddof=lddof)),
            "frozen_fraction_lattice": ("rho_lattice", frozen.mean(axis=1)),
            "seed_sim": ("rho_sim", np.array([seed_for(seed, FIGURE, "wellmixed", rho=r, N=s.N)
                                              for r in s.rho_sim], dtype=np.int64)),
            "seed_lattice": ("rho_lattice",
                             np.array([seed_for(seed, FIGURE, "lattice", rho=r, L=s.lattice_L)
                                       for r in s.lattice_rho], dtype=np.int64)),
        },
        coords={"rho_mf": np.array(s.rho_mf), "rho_sim": np.array(s.rho_sim),
                "sample": np.arange(s.samples), "rho_lattice": np.array(s.lattice_rho),
                "lattice_sample": np.arange(s.lattice_samples)},
    )
    return ds


def _attrs(s: Settings, seed: int, jp: dict[str, Any], ds: xr.Dataset) -> dict[str, Any]:
    """The provenance and the numbers of Fig. 1 (rho_c and its bracket, the transitions)."""
    K, T = s.K, s.T
    extra: dict[str, Any] = {
        "rho_c": jp["rho_c"], "rho_c_lo": jp["bracket"][0], "rho_c_hi": jp["bracket"][1],
        "rho_c_eigen": jp["eigen"], "rho_c_eigen_truncated": jp["eigen_truncated"],
        "sim_transition": first_crossing(s.rho_sim, ds["x_sim_mean"].values, TRANSITION_LEVEL),
        "lattice_transition": first_crossing(s.lattice_rho, ds["x_lattice_mean"].values,
                                             TRANSITION_LEVEL),
        "transition_level": TRANSITION_LEVEL,
    }
    return figure_attrs(
        FIGURE, s, seed, preset_name(s, FULL, QUICK),
        engine="mean field: adaptive Dormand-Prince (and Euler for rho_c_euler); Model A: "
               "auto (micro or rejection-free); lattice: twin rule",
        caption=f"x_inf against rho, K = {K}, T = {T}: eq. (2) (line), Model A on N = {s.N} "
                f"patches at t = {s.t_max:g} (circles, {s.samples} runs a point), the lattice "
                f"L = {s.lattice_L} at t = {s.lattice_t_max:g} (grey squares, "
                f"{s.lattice_samples} runs a point); error bars one standard deviation",
        **extra)


# ----------------------------------------------------------------------------------------
# numbers and picture
# ----------------------------------------------------------------------------------------
def _attr(ds: xr.Dataset, name: str) -> float:
    value = ds.attrs.get(name)
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _sem(x: np.ndarray) -> np.ndarray:
    """Standard error of the mean over the last axis (NaN for one sample)."""
    n = x.shape[-1]
    return x.std(axis=-1, ddof=1) / math.sqrt(n) if n > 1 else np.full(x.shape[:-1], math.nan)


def summary(ds: xr.Dataset) -> dict[str, Any]:
    """The numbers of Fig. 1 that the report compares with the paper.

    Model A's simulations point by point (mean, standard error of the mean, the theory
    interpolated at each rho); the lattice's means and standard errors; the mean field's
    outcomes on each side of rho_c; rho_c with its brackets (converged, eigenvalue, Euler at
    each step size).
    """
    rho_c = _attr(ds, "rho_c")
    rho = ds["rho_mf"].values
    x = ds["x_mf"].values
    outcome = ds["outcome_mf"].values.astype(str)
    below, above = rho < rho_c, rho > rho_c
    params = _params(ds)
    out: dict[str, Any] = {
        "K": params["K"], "T": params["T"],
        "rho_c": rho_c, "rho_c_lo": _attr(ds, "rho_c_lo"), "rho_c_hi": _attr(ds, "rho_c_hi"),
        "rho_c_eigen": _attr(ds, "rho_c_eigen"),
        "rho_c_eigen_truncated": _attr(ds, "rho_c_eigen_truncated"),
        "x_inf_below_min": float(x[below].min()) if below.any() else math.nan,
        "x_inf_below_max": float(x[below].max()) if below.any() else math.nan,
        "x_inf_above_first": float(x[above][0]) if above.any() else math.nan,
        "rho_above_first": float(rho[above][0]) if above.any() else math.nan,
        "x_inf_above_max": float(x[above].max()) if above.any() else math.nan,
        "points_below": int(below.sum()), "points_above": int(above.sum()),
        "jammed_below": int((outcome[below] == "jammed").sum()),
        "segregated_above": int((outcome[above] == "segregated").sum()),
        "sim_N": params["N"], "sim_t_max": params["t_max"],
        "rho_sim": ds["rho_sim"].values.tolist(),
        "x_sim_mean": ds["x_sim"].values.mean(axis=1).tolist(),
        "x_sim_sem": _sem(ds["x_sim"].values).tolist(),
        "x_sim_theory": np.interp(ds["rho_sim"].values, rho, x).tolist(),
        "sim_samples": int(ds.sizes["sample"]),
        "sim_transition": _attr(ds, "sim_transition"),
        "rho_lattice": ds["rho_lattice"].values.tolist(),
        "x_lattice_mean": ds["x_lattice"].values.mean(axis=1).tolist(),
        "x_lattice_sem": _sem(ds["x_lattice"].values).tolist(),
        "lattice_samples": int(ds.sizes["lattice_sample"]),
        "lattice_L": params["lattice_L"],
        "lattice_transition": _attr(ds, "lattice_transition"),
        "transition_level": TRANSITION_LEVEL,
    }
    if "rho_c_euler" in ds:
        out.update(euler_dt=ds["euler_dt"].values.tolist(),
                   rho_c_euler=ds["rho_c_euler"].values.tolist(),
                   rho_c_euler_lo=ds["rho_c_euler_lo"].values.tolist(),
                   rho_c_euler_hi=ds["rho_c_euler_hi"].values.tolist())
    return out


def draw(ds: xr.Dataset, ax: Axes | None = None) -> Axes:
    """Draw Fig. 1: theory (black line, jammed and segregated branches), Model A simulations
    (black circles), the lattice (grey squares), error bars one standard deviation, and
    rho_c (dotted). Returns the Axes."""
    ax = _style.new_axes(ax)
    params = _params(ds)
    ax.errorbar(ds["rho_lattice"].values, ds["x_lattice_mean"].values,
                yerr=ds["x_lattice_std"].values, fmt="s", ms=3.5, color=_style.LATTICE,
                mfc=_style.LATTICE, capsize=1.5, lw=0.8,
                label=f"lattice, L = {params['lattice_L']}")
    ax.errorbar(ds["rho_sim"].values, ds["x_sim_mean"].values, yerr=ds["x_sim_std"].values,
                fmt="o", ms=3.5, color=_style.SIMULATION, mfc="white", capsize=1.5, lw=0.8,
                label=f"Model A, N = {params['N']}")
    rho, x = ds["rho_mf"].values, ds["x_mf"].values
    jammed = ds["outcome_mf"].values == "jammed"
    ax.plot(rho[jammed], x[jammed], "-", color=_style.THEORY, lw=1.4, label="theory, eq. (2)")
    ax.plot(rho[~jammed], x[~jammed], "-", color=_style.THEORY, lw=1.4)
    rho_c = _attr(ds, "rho_c")
    if math.isfinite(rho_c):
        ax.axvline(rho_c, ls=":", color=_style.THEORY, lw=0.9,
                   label=rf"$\rho_c = {rho_c:.7f}$")
    ax.set_xlim(0, float(max(rho.max(), ds["rho_sim"].values.max())) * 1.02)
    ax.set_ylim(-0.02, 0.55)
    ax.set_xlabel(r"vacancy density $\rho$")
    ax.set_ylabel(r"interface density $x_\infty$")
    ax.legend(fontsize="x-small", frameon=False, loc="upper right")
    return _style.finish(ax)


def _params(ds: xr.Dataset) -> dict[str, Any]:
    import json

    return json.loads(ds.attrs["parameters"])
