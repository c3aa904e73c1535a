"""The sweep task kinds that run the studies' tasks, registered when this module is imported.

- ``wellmixed.unjamming``: one random city of Model A followed until it is absorbed or unjams
  (or t_max), with eq. (2) from its own start,
  :func:`schelling.wellmixed.unjamming.follow_city` (the finite-cities study);
- ``lattice.regime``: one lattice run's regime (frozen, segregated, mixed),
  :func:`schelling.studies.lattice_phases.run_regime` (the lattice phase diagrams);
- ``graph.twin``: the twin rule on another neighbourhood graph,
  :func:`schelling.studies.lattice_jamming.graph_run` (where the lattice jams);
- ``wellmixed.jamming_point``: rho_c of eq. (2) at one (K, T) and rule, by bisection,
  :func:`schelling.wellmixed.jamming.jamming_point` (the (K, T) phase diagram, the rule
  variants);
- ``patches.simulate``: one exact run of Model B on a graph from the base state, its growth
  rate against the linear theory and, on a square torus, its pattern,
  :func:`schelling.studies.patch_patterns.run_one` (the patch-patterns study).

Each task records the name of this module, so that a worker process imports it (and with it
these kinds) before it runs one (:func:`schelling.sweep.tasks.load_kind_module`).
"""

from __future__ import annotations

import math
from typing import Any

from .. import rule_options as _rule_options
from ..lattice import params as _lattice_params
from ..params import REQUIRED, RHO, Parameters
from ..sweep.adapters import _lattice, _lattice_check
from ..sweep.tasks import Param, kinds, register_kind
from ..wellmixed import params as _wellmixed_params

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
                       predict_limit=p["predict_limit"], engine=p["engine"])
    return {"scalars": fate_scalars(fate)}


def _wellmixed_unjamming_check(p: dict[str, Any]) -> None:
    from ..wellmixed import WellMixed
    from ..wellmixed.unjamming import UnjammingCriterion, check_city_inputs

    check_city_inputs(WellMixed(p["K"], p["T"]), p["N"], p["rho"], p["t_max"], 1)
    UnjammingCriterion(p["lower"], p["upper"], p["settled"])


# ---- the lattice ------------------------------------------------------------------------------


def lattice_regime(params: dict[str, Any], seed: int | None) -> dict[str, Any]:
    """One run on the lattice: its regime (frozen, segregated, mixed) and late-time s, x."""
    from .lattice_phases import run_regime

    p = params
    return {"scalars": run_regime(_lattice(p), p["rho"], p["t_max"], seed=seed,
                                  record_every=p["record_every"], window=p["window"],
                                  x_segregated=p["x_segregated"])}


def _graph_check(p: dict[str, Any]) -> None:
    from ..lattice.neighbourhoods import check_graph
    from ..validation import check_rho

    check_graph(p["graph"], p["L"], p["rewire"])
    check_rho(p["rho"])


def graph_twin(params: dict[str, Any], seed: int | None) -> dict[str, Any]:
    """One run of the twin rule on a neighbourhood graph: frozen or not, late x."""
    from .lattice_jamming import graph_run

    return {"scalars": graph_run(params, seed)}


# ---- Model A: the jamming point of eq. (2) ---------------------------------------------------


def _jamming_model(p: dict[str, Any]) -> Any:
    from .phase_diagram import model_at

    options = {k: p[k] for k in ("push", "temperature") if p.get(k)}
    return model_at(p["K"], p["T"], options or None, p["phi"])


def wellmixed_jamming_point(params: dict[str, Any], seed: int | None) -> dict[str, Any]:
    """rho_c of eq. (2) by bisection to ``tol`` (NaN without a transition)."""
    from ..wellmixed.jamming import jamming_point

    jp = jamming_point(_jamming_model(params), tol=params["tol"], eigen=False, progress=False)
    lo, hi = jp.bracket if jp.has_transition and jp.bracket else (math.nan, math.nan)
    return {"scalars": {"rho_c": jp.rho_c if jp.has_transition else math.nan,
                        "rho_c_low": lo, "rho_c_high": hi,
                        "has_transition": int(bool(jp.has_transition))}}


def _jamming_check(p: dict[str, Any]) -> None:
    _jamming_model(p)


# ---- each kind's parameters: its model's declarations ------------------------------------
def _wellmixed_unjamming_params() -> Parameters:
    P = _wellmixed_params.PARAMS
    T = _rule_options.RULE_OPTIONS["T"].replace(default=_rule_options.DEFAULT_T)
    U = _wellmixed_params.UNJAMMING
    return Parameters(P["K"], T, P["N"].replace(default=REQUIRED), P["rho"], P["t_max"],
                      *U.select("lower", "upper", "settled"), P["record_every"],
                      *U.select("predict", "predict_limit"), P["engine"])


def _lattice_regime_params() -> Parameters:
    declared = _lattice_params.PARAMS.select(
        "L", "T", "rule", "boundary", "neighbourhood", "radius", "rho", "t_max", "record_every",
        "destination")
    return Parameters(*declared.replace("rule", default="gauvin"),
                      Param(float, 0.25).replace(name="window"),
                      Param(float, 0.25).replace(name="x_segregated"))



def _jamming_point_params() -> Parameters:
    P, R = _wellmixed_params.PARAMS, _rule_options.RULE_OPTIONS
    return Parameters(P["K"].replace(default=REQUIRED), R["T"].replace(default=REQUIRED),
                      *R.select("phi", "push", "temperature"), P["tol"].replace(default=1e-6))


# ---- Model B on a graph of patches --------------------------------------------------------


def patches_simulate(params: dict[str, Any], seed: int | None) -> dict[str, Any]:
    """One exact run of Model B from the base state: growth rate, linear fit, pattern."""
    from .patch_patterns import run_one

    return run_one(params, seed)


def _patches_check(p: dict[str, Any]) -> None:
    from ..patches import Patches

    Patches(p["graph"], tau=p["tau"], kappa=p["kappa"]).base_state(p["rho"])


def register() -> None:
    """Register the kinds (once; importing this module does it)."""
    if "lattice.regime" in kinds():
        return
    register_kind(
        "wellmixed.unjamming", wellmixed_unjamming, stochastic=True,
        params=_wellmixed_unjamming_params,
        check=_wellmixed_unjamming_check, preload=("schelling.wellmixed.unjamming",),
        description="Model A, one city near rho_c (one replicate per task): status (unjammed/"
                    "absorbed/jammed), unjamming_time, absorption_time, eq. (2) verdict of its "
                    "start",
    )
    register_kind(
        "lattice.regime", lattice_regime, stochastic=True,
        params=_lattice_regime_params,
        check=_lattice_check, preload=("schelling.studies.lattice_phases",),
        description="one lattice run's regime (frozen / segregated / mixed) and its late-time "
                    "s, x, unlike pairs (schelling.studies.lattice_phases)",
    )
    register_kind(
        "graph.twin", graph_twin, stochastic=True,
        params={"graph": Param(str), "L": Param(int), "rewire": Param(float, 0.0),
                "T": Param(int, 3), "rho": RHO, "t_max": Param(float),
                "record_every": Param(float, 10.0)},
        check=_graph_check, preload=("schelling.studies.lattice_jamming",
                                     "schelling.lattice.neighbourhoods"),
        description="the twin rule on a neighbourhood graph (blocks = Model A, moore, rewired, "
                    "random; schelling.lattice.neighbourhoods): frozen or not, late x",
    )
    register_kind(
        "wellmixed.jamming_point", wellmixed_jamming_point, stochastic=False,
        params=_jamming_point_params,
        check=_jamming_check, preload=("schelling.studies.phase_diagram",),
        description="Model A, eq. (2): rho_c at one (K, T) and rule, by bisection to tol",
    )
    register_kind(
        "patches.simulate", patches_simulate, stochastic=True,
        params={"graph": Param(str), "K": Param(int), "rho": RHO, "tau": Param(float),
                "kappa": Param(float), "t_max": Param(float), "dt": Param(float)},
        check=_patches_check, preload=("schelling.studies.patch_patterns",),
        description="Model B on a graph, one exact run from the base state: growth rate of "
                    "<|zeta|> against the linear theory from its start; on a square torus its "
                    "pattern (staggered order, structure factor peak, domain size)",
    )


register()


def page_table(root: object = None) -> str:
    """Every registered sweep kind (the models' and the studies'), its parameters and what
    one task does, as the sweeps page shows it (made from the registry, so it lists them all)."""
    from ..sweep.tasks import REQUIRED, get_kind

    rows = ["| kind | what one task does | its parameters (required in bold) |", "|---|---|---|"]
    for name in sorted(kinds()):
        kind = get_kind(name)
        if not kind.module.startswith("schelling."):  # a user's own (or a test's) kind
            continue
        params = kind.params
        names = ", ".join(f"**{p.name}**" if p.default is REQUIRED else p.name
                          for p in params) if params is not None else "any"
        rows.append(f"| `{name}` | {kind.description.replace('|', chr(92) + '|')} | {names} |")
    return "\n".join(rows) + "\n"
