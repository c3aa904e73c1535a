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
- ``wellmixed.unjamming``: one random city of Model A followed until it is absorbed or
  unjams (or t_max), with eq. (2) from its own start,
  :func:`schelling.wellmixed.unjamming.follow_city`.
- ``lattice.simulate``: the lattice model (docs/conventions.md, "Lattice rules"),
  :meth:`schelling.lattice.Lattice.simulate`.
- ``lattice.regime``: one lattice run's regime (frozen, segregated, mixed),
  :func:`schelling.lattice.phases.run_regime` (the lattice phase diagrams).
- ``graph.twin``: the twin rule on another neighbourhood graph,
  :func:`schelling.lattice.jamming.graph_run` (why the lattice jams elsewhere).
- ``ring.simulate``: Model B, :meth:`schelling.ring.Ring.simulate`.
- ``ring.meanfield``: Model B, eq. (5), :meth:`schelling.ring.Ring.mean_field`
  from the homogeneous state with an alternating perturbation of size
  ``epsilon`` (the paper's Fig. 4 start; deterministic), with the linear growth
  rate of eq. (6) as a scalar.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .tasks import Number, Param, register_kind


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


# ---- Model A: mean field ----------------------------------------------------------------

#: The move-rule keys of Model A's kinds (schelling.rules.from_options), and phi.
_RULE_PARAMS = {
    "T": Param(int, None, "tolerance threshold of both types (default 3)"),
    "T_A": Param(int, None, "the A agents' threshold"),
    "T_B": Param(int, None, "the B agents' threshold"),
    "share": Param(float, None, "tolerated unlike share (instead of a count threshold)"),
    "share_B": Param(float, None, "the B agents' tolerated share"),
    "strict": Param(bool, None, "unlike < T (true) or <= T (false)"),
    "temperature": Param(float, None, "logit moves at this temperature"),
    "compare": Param(str, None, "logit moves: 'tolerance' (default) or 'origin'"),
    "push": Param(bool, False, "only unhappy agents leave"),
    "phi": Param(float, 0.5, "fraction of agents that are A"),
}


def _wellmixed_model(p: dict[str, Any]) -> Any:
    from .. import rules
    from ..wellmixed import WellMixed

    options = {k: p[k] for k in rules.OPTION_KEYS if p.get(k) not in (None, False)}
    if set(options) <= {"T"} and p["phi"] == rules.DEFAULT_PHI:
        return WellMixed(p["K"], options.get("T", rules.DEFAULT_T))
    return WellMixed(p["K"], rule=rules.from_options(**options), phi=p["phi"])


def _wellmixed_check(p: dict[str, Any]) -> None:
    from ..validation import check_rho

    _wellmixed_model(p)
    check_rho(p["rho"])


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
    params={"K": Param(int, 9), **_RULE_PARAMS, "rho": Param(float),
            "t_max": Param(float, None, "None: to equilibrium"),
            "method": Param(str, "adaptive"), "dt": Param(float, 0.01),
            "initial": Param(str, "well-mixed")},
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


def _wellmixed_sim_check(p: dict[str, Any]) -> None:
    from ..errors import SchellingError

    _wellmixed_check(p)
    if p["N"] < 1:
        raise SchellingError(f"N (the number of patches) must be positive; got N={p['N']}")
    if not p["t_max"] > 0:
        raise SchellingError(f"t_max must be positive; got t_max={p['t_max']}")


register_kind(
    "wellmixed.simulate", wellmixed_simulate, stochastic=True, takes_times=True,
    params={"K": Param(int, 9), **_RULE_PARAMS, "N": Param(int), "rho": Param(float),
            "t_max": Param(float), "engine": Param(str, "rejection-free"),
            "record_every": Param(float, None), "jam_threshold": Param(float, 0.25)},
    check=_wellmixed_sim_check,
    description="Model A simulation (one replicate per task): x_final, unjamming_time; "
                "series x(t)",
)


# ---- Model A: one finite city near the jamming point ------------------------------------------


def wellmixed_unjamming(params: dict[str, Any], seed: int | None) -> dict[str, Any]:
    """One random city: absorbed, unjammed (when) or censored; its own start's eq. (2) fate."""
    from ..wellmixed import WellMixed
    from ..wellmixed.unjamming import UnjammingCriterion, fate_scalars, follow_city

    p = params
    model = WellMixed(p["K"], p["T"])
    criterion = UnjammingCriterion(p["lower"], p["upper"], p["settled"])
    fate = follow_city(model, p["N"], p["rho"], p["t_max"], seed=seed, criterion=criterion,
                       record_every=p["record_every"], predict=p["predict"],
                       predict_limit=p["predict_limit"])
    return {"scalars": fate_scalars(fate)}


def _wellmixed_unjamming_check(p: dict[str, Any]) -> None:
    from ..wellmixed import WellMixed
    from ..wellmixed.unjamming import UnjammingCriterion, check_city_inputs

    check_city_inputs(WellMixed(p["K"], p["T"]), p["N"], p["rho"], p["t_max"], 1)
    UnjammingCriterion(p["lower"], p["upper"], p["settled"])


register_kind(
    "wellmixed.unjamming", wellmixed_unjamming, stochastic=True,
    params={"K": Param(int, 9), "T": Param(int, 3), "N": Param(int), "rho": Param(float),
            "t_max": Param(float), "lower": Param(float, 0.25), "upper": Param(float, 0.40),
            "settled": Param(float, 0.10), "record_every": Param(float, None),
            "predict": Param(bool, True), "predict_limit": Param(float, 1e6)},
    check=_wellmixed_unjamming_check,
    description="Model A, one city near rho_c (one replicate per task): status (unjammed/"
                "absorbed/jammed), unjamming_time, absorption_time, eq. (2) verdict of its start",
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
    from ..validation import check_rho

    _lattice(p)
    check_rho(p["rho"])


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
    params={"L": Param(int), "T": Param(Number, None), "rule": Param(str, "twin"),
            "boundary": Param(str, "periodic"), "neighbourhood": Param(str, "moore"),
            "radius": Param(int, 1), "wanted_share": Param(float, None),
            "wanted_count": Param(int, None), "rho": Param(float), "t_max": Param(float),
            "record_every": Param(float, None), "s_every": Param(float, None),
            "schedule": Param(str, None), "T_A": Param(int, None), "T_B": Param(int, None),
            "share": Param(float, None), "temperature": Param(float, None),
            "push": Param(bool, False), "phi": Param(float, None),
            "destination": Param(str, "site")},
    check=_lattice_check,
    description="lattice model simulation (one replicate per task): x, s, unhappy at t_max; "
                "their series",
)


def lattice_regime(params: dict[str, Any], seed: int | None) -> dict[str, Any]:
    """One run on the lattice: its regime (frozen, segregated, mixed) and late-time s, x."""
    from ..lattice.phases import run_regime

    p = params
    return {"scalars": run_regime(_lattice(p), p["rho"], p["t_max"], seed=seed,
                                  record_every=p["record_every"], window=p["window"],
                                  x_segregated=p["x_segregated"])}


register_kind(
    "lattice.regime", lattice_regime, stochastic=True,
    params={"L": Param(int), "T": Param(Number, None), "rule": Param(str, "gauvin"),
            "boundary": Param(str, "periodic"), "neighbourhood": Param(str, "moore"),
            "radius": Param(int, 1), "rho": Param(float), "t_max": Param(float),
            "record_every": Param(float, None), "window": Param(float, 0.25),
            "x_segregated": Param(float, 0.25), "destination": Param(str, "site")},
    check=_lattice_check,
    description="one lattice run's regime (frozen / segregated / mixed) and its late-time "
                "s, x, unlike pairs (schelling.lattice.phases)",
)


def _graph_check(p: dict[str, Any]) -> None:
    from ..lattice.neighbourhoods import check_graph
    from ..validation import check_rho

    check_graph(p["graph"], p["L"], p["rewire"])
    check_rho(p["rho"])


def graph_twin(params: dict[str, Any], seed: int | None) -> dict[str, Any]:
    """One run of the twin rule on a neighbourhood graph: frozen or not, late x."""
    from ..lattice.jamming import graph_run

    return {"scalars": graph_run(params, seed)}


register_kind(
    "graph.twin", graph_twin, stochastic=True,
    params={"graph": Param(str), "L": Param(int), "rewire": Param(float, 0.0),
            "T": Param(int, 3), "rho": Param(float), "t_max": Param(float),
            "record_every": Param(float, 10.0)},
    check=_graph_check,
    description="the twin rule on a neighbourhood graph (blocks = Model A, moore, rewired, "
                "random; schelling.lattice.neighbourhoods): frozen or not, late x",
)


# ---- Model B: the ring ------------------------------------------------------------------------


def _ring_check(p: dict[str, Any]) -> None:
    from ..ring import Ring
    from ..validation import check_rho

    ring = Ring(p["N"], p["tau"], p["kappa"])
    if "K" in p:
        ring.check_K(p["K"])
    check_rho(p["rho"])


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
    params={"N": Param(int), "tau": Param(float), "kappa": Param(float), "K": Param(int),
            "rho": Param(float), "t_max": Param(float, 16.0), "dt": Param(float, None)},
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
    params={"N": Param(int), "tau": Param(float), "kappa": Param(float), "rho": Param(float),
            "t_max": Param(float), "epsilon": Param(float, 1e-3), "dt": Param(float, None),
            "method": Param(str, "DOP853")},
    check=_ring_check,
    description="Model B mean field, eq. (5), from an alternating perturbation: <|zeta|> at "
                "t_max, the linear rate of eq. (6); series <|zeta|>(t)",
)
