"""The package's models as sweep task kinds.

Each adapter runs one task (one parameter point, one replicate) and returns
``{"scalars": ..., "series": ...}``. Stochastic adapters run a single replicate
with the task's seed (``replicates=1, seed=task seed``), so a task is the same
computation whoever runs it. Models are imported inside the adapters: the
registry loads without them, and a model's failure only fails its own tasks.

Kinds:

- ``wellmixed.meanfield``: Model A, eq. (2) of the paper, by
  :meth:`schelling.WellMixed.mean_field` (deterministic).
- ``wellmixed.simulate``: Model A, exact stochastic simulation,
  :meth:`schelling.WellMixed.simulate`.

  Both take the move rule's keys (``T``, ``T_A``, ``T_B``, ``share``, ``share_B``,
  ``strict``, ``temperature``, ``compare``, ``push``: :func:`schelling.rules.from_options`)
  and ``phi``, the fraction of agents that are A.
- ``lattice.simulate``: the lattice model (docs/conventions.md, "Lattice rules"),
  :meth:`schelling.lattice.Lattice.simulate`.
- ``ring.simulate``: Model B, :meth:`schelling.ring.Ring.simulate`.
- ``ring.meanfield``: Model B, eq. (5), :meth:`schelling.ring.Ring.mean_field`
  from the homogeneous state with an alternating perturbation of size
  ``epsilon`` (the paper's Fig. 4 start; deterministic), with the linear growth
  rate of eq. (6) as a scalar.

The kinds that run a study's tasks (``wellmixed.unjamming``, ``lattice.regime``,
``graph.twin``) are registered by :mod:`schelling.studies.kinds`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import rule_options as _rule_options
from ..lattice import params as _lattice_params
from ..params import REQUIRED, Parameters
from ..ring import params as _ring_params
from ..wellmixed import params as _wellmixed_params
from .tasks import register_kind


def _grid_up_to(times: list[float] | None, t_max: float | None) -> np.ndarray | None:
    """The sweep's time grid, cut at t_max (the model records within [0, t_max])."""
    if times is None:
        return None
    t = np.asarray(times, dtype=float)
    if t_max is not None:
        t = t[t <= t_max * (1 + 1e-12)]
    return t if t.size else None


def _final(x: Any) -> float:
    x = np.asarray(x, dtype=float)
    return float(x[-1]) if x.size else math.nan


# ---- each kind's parameters ----------------------------------------------------------------
# Its model's declarations, read when needed (a changed declaration shows at once), with the
# defaults a sweep has always had where they differ from the command line's (a sweep names N,
# and simulates with the rejection-free engine).
def _wellmixed_meanfield_params() -> Parameters:
    """K, the rule options (schelling.rules.from_options) and phi, rho, t_max (None: to
    equilibrium), the integrator and the initial state."""
    P = _wellmixed_params.PARAMS
    return (P.select("K") + _rule_options.RULE_OPTIONS + P.select("rho")
            + [P["t_max"].replace(default=None, help="None: to equilibrium")]
            + P.select("method", "dt", "initial"))


def _wellmixed_simulate_params() -> Parameters:
    P = _wellmixed_params.PARAMS
    return (P.select("K") + _rule_options.RULE_OPTIONS
            + [P["N"].replace(default=REQUIRED)] + P.select("rho", "t_max")
            + [P["engine"].replace(default="rejection-free")]
            + P.select("record_every", "jam_threshold"))



def _lattice_simulate_params() -> Parameters:
    P, R = _lattice_params.PARAMS, _rule_options.RULE_OPTIONS
    return (P.select("L", "T", "rule", "boundary", "neighbourhood", "radius", "wanted_share",
                     "wanted_count", "rho", "t_max", "record_every", "s_every", "schedule",
                     "destination")
            + R.select("T_A", "T_B", "share", "temperature", "push")
            + [R["phi"].replace(default=None)])



def _ring_params_of(*names: str, required: tuple[str, ...] = ()) -> Parameters:
    """Model B's named declarations, those in ``required`` made required."""
    chosen = _ring_params.PARAMS.select(*names)
    for name in required:
        chosen = chosen.replace(name, default=REQUIRED)
    return chosen


# ---- Model A: mean field ----------------------------------------------------------------
def _wellmixed_model(p: dict[str, Any]) -> Any:
    from .. import rules
    from ..wellmixed import WellMixed

    options = {k: p[k] for k in rules.OPTION_KEYS if p.get(k) not in (None, False)}
    if set(options) <= {"T"} and p["phi"] == rules.DEFAULT_PHI:
        return WellMixed(p["K"], options.get("T", rules.DEFAULT_T))
    return WellMixed(p["K"], rule=rules.from_options(**options), phi=p["phi"])


def _wellmixed_check(p: dict[str, Any]) -> None:
    _wellmixed_model(p)  # what only the model knows (T against K, the rule's options together)


def wellmixed_meanfield(params: dict[str, Any], seed: int | None, *,
                        times: list[float] | None = None) -> dict[str, Any]:
    """Eq. (2): x(t), x_inf, the outcome (jammed/segregated/undecided), t_settle, R."""
    p = params
    kwargs: dict[str, Any] = {"t_max": p["t_max"], "method": p["method"], "dt": p["dt"],
                              "initial": p["initial"]}
    t_eval = _grid_up_to(times, p["t_max"])
    if t_eval is not None:
        kwargs["t_eval"] = t_eval
    traj = _wellmixed_model(p).mean_field(p["rho"], **kwargs)
    t, x = np.asarray(traj.t, dtype=float), np.asarray(traj.x, dtype=float)
    if t_eval is not None and len(t) < len(t_eval) and traj.outcome != "undecided":
        # the run stopped once settled: x stays at x_inf from then on
        x = np.concatenate([x, np.full(len(t_eval) - len(t), traj.x_inf)])
        t = t_eval
    return {
        "scalars": {"x_inf": traj.x_inf, "outcome": str(traj.outcome),
                    "t_settle": float(traj.t_settle), "t_end": float(traj.t_end),
                    "R": traj.R if traj.outcome != "undecided" else math.nan,
                    "growth_rate": float(traj.growth_rate), "steps": int(traj.steps)},
        "series": {"t": t, "x": x},
    }


register_kind(
    "wellmixed.meanfield", wellmixed_meanfield, stochastic=False, takes_times=True,
    params=_wellmixed_meanfield_params,
    check=_wellmixed_check,
    description="Model A mean field, eq. (2): x_inf, outcome, t_settle, R; series x(t)",
)


# ---- Model A: stochastic simulation ----------------------------------------------------------


def wellmixed_simulate(params: dict[str, Any], seed: int | None, *,
                       times: list[float] | None = None) -> dict[str, Any]:
    """One replicate of Model A with N patches: x(t), x at t_max, the unjamming time."""
    p = params
    kwargs: dict[str, Any] = {"engine": p["engine"], "jam_threshold": p["jam_threshold"]}
    t_eval = _grid_up_to(times, p["t_max"])
    if t_eval is not None:
        kwargs["t_eval"] = t_eval
    elif p["record_every"] is not None:
        kwargs["record_every"] = p["record_every"]
    ens = _wellmixed_model(p).simulate(N=p["N"], rho=p["rho"], t_max=p["t_max"],
                                       replicates=1, seed=seed, **kwargs)
    ds = ens.to_xarray()
    x = ds["x"].values[0]
    scalars: dict[str, Any] = {"x_final": _final(x),
                               "unjamming_time": float(ds["unjamming_time"].values[0]),
                               "rho_effective": float(ds.attrs["rho_effective"])}
    if "moves" in ds:
        scalars["moves"] = int(ds["moves"].values[0])
    return {"scalars": scalars, "series": {"t": ds["t"].values, "x": x}}


register_kind(
    "wellmixed.simulate", wellmixed_simulate, stochastic=True, takes_times=True,
    params=_wellmixed_simulate_params,
    check=_wellmixed_check,
    description="Model A simulation (one replicate per task): x_final, unjamming_time; "
                "series x(t)",
)


# ---- the lattice model ---------------------------------------------------------------------


#: The lattice's rule options, as for ``schelling simulate lattice`` (schelling.rules.from_options)
_LATTICE_RULE_KEYS = ("T_A", "T_B", "share", "temperature", "push", "phi")


def _lattice(p: dict[str, Any]) -> Any:
    from ..lattice import lattice_from_options

    kw = {k: p[k] for k in ("boundary", "neighbourhood", "radius", "wanted_share",
                            "wanted_count", "schedule", "destination", *_LATTICE_RULE_KEYS)
          if p.get(k) is not None}
    return lattice_from_options(p["L"], rule=p["rule"], T=p["T"], **kw)


def _lattice_check(p: dict[str, Any]) -> None:
    _lattice(p)  # what only the model knows (T against the preset and the neighbourhood)


def lattice_simulate(params: dict[str, Any], seed: int | None) -> dict[str, Any]:
    """One replicate on the L x L lattice: x, s, unhappy fraction over t, and at t_max."""
    p = params
    kwargs = {k: p[k] for k in ("record_every", "s_every") if p[k] is not None}
    ens = _lattice(p).simulate(p["rho"], p["t_max"], replicates=1, seed=seed, **kwargs)
    ds = ens.to_xarray()
    series = {"t": ds["t"].values}
    scalars: dict[str, Any] = {}
    for name in ("x", "s", "unhappy"):
        if name in ds:
            series[name] = ds[name].values[0]
            scalars[f"{name}_final"] = _final(series[name])
    scalars["frozen"] = int(bool(ds["frozen"].values[0]))
    scalars["t_frozen"] = float(ds["t_frozen"].values[0])
    return {"scalars": scalars, "series": series}


register_kind(
    "lattice.simulate", lattice_simulate, stochastic=True,
    params=_lattice_simulate_params,
    check=_lattice_check,
    description="lattice model simulation (one replicate per task): x, s, unhappy at t_max; "
                "their series",
)


# ---- Model B: the ring ------------------------------------------------------------------------


def _ring_check(p: dict[str, Any]) -> None:
    from ..ring import Ring

    ring = Ring(p["N"], p["tau"], p["kappa"])
    if "K" in p:
        ring.check_K(p["K"])  # T = tau K must hold an agent


def ring_simulate(params: dict[str, Any], seed: int | None) -> dict[str, Any]:
    """One replicate of Model B: <|zeta|>(t) and its value at t_max."""
    from ..ring import Ring

    p = params
    ens = Ring(p["N"], p["tau"], p["kappa"]).simulate(
        p["K"], p["rho"], p["t_max"], replicates=1, seed=seed, dt=p["dt"])
    ds = ens.to_xarray()
    zeta = ds["zeta_abs_mean"].values[0]
    return {"scalars": {"zeta_final": _final(zeta), "events": int(ds["events"].values[0][-1])},
            "series": {"t": ds["t"].values, "zeta_abs_mean": zeta}}


register_kind(
    "ring.simulate", ring_simulate, stochastic=True,
    params=lambda: _ring_params_of("N", "tau", "kappa", "K", "rho", "t_max", "dt",
                                   required=("N",)),
    check=_ring_check,
    description="Model B simulation (one replicate per task): <|zeta|> at t_max; its series",
)


def ring_meanfield(params: dict[str, Any], seed: int | None, *,
                   times: list[float] | None = None) -> dict[str, Any]:
    """Eq. (4) from the homogeneous state plus an alternating perturbation epsilon."""
    from ..ring import Ring

    p = params
    ring = Ring(p["N"], p["tau"], p["kappa"])
    alpha0, beta0 = ring.alternating_state(p["rho"], epsilon=p["epsilon"])
    t_eval = _grid_up_to(times, p["t_max"])
    kwargs: dict[str, Any] = {"method": p["method"]}
    if t_eval is not None:
        kwargs["t_eval"] = t_eval
    elif p["dt"] is not None:
        kwargs["dt"] = p["dt"]
    traj = ring.mean_field(alpha0, beta0, p["t_max"], **kwargs)
    zeta = traj.zeta_abs_mean
    return {"scalars": {"zeta_final": _final(zeta),
                        "linear_rate": float(ring.growth_rates(p["rho"]).max_rate)},
            "series": {"t": traj.t, "zeta_abs_mean": zeta}}


register_kind(
    "ring.meanfield", ring_meanfield, stochastic=False, takes_times=True,
    params=lambda: _ring_params_of("N", "tau", "kappa", "rho", "t_max", "epsilon", "dt",
                                   "method", required=("N", "t_max")),
    check=_ring_check,
    description="Model B mean field, eq. (5), from an alternating perturbation: <|zeta|> at "
                "t_max, the linear rate of eq. (6); series <|zeta|>(t)",
)
