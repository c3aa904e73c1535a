"""Commands for Model B on a graph of patches: ``schelling patches rates`` and
``schelling patches simulate``. The options are generated from the declared parameters
(:mod:`schelling.patches.params`); building the parser imports nothing numerical."""

from __future__ import annotations

import argparse
import time
from typing import Any

from ..patches.params import PARAMETERS
from ._common import Parsers

_MODEL = ("graph", "capacity", "rho", "tau", "kappa")


def _model(args: argparse.Namespace):
    from ..patches import Patches

    return Patches(args.graph, tau=args.tau, kappa=args.kappa, capacity=args.capacity)


def _rates(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    import numpy as np

    model = _model(args)
    rates = model.rates(args.rho)
    base = rates.base
    graph = model.graph.summary()
    payload: dict[str, Any] = {
        "graph": graph, "rho": base.rho, "tau": model.tau, "kappa": model.kappa,
        "fastest_rate": rates.fastest_rate, "fastest_field": rates.fastest_field,
        "fastest_mode": rates.fastest_mode, "stable": rates.stable,
        "base_state": {"min": float(base.u.min()), "max": float(base.u.max()),
                       "residual": base.residual, "u": base.u},
        "rates_zeta": rates.rate_zeta[:10], "rates_gamma": rates.rate_gamma[:10],
        "method": rates.method,
        "alternating_pattern": graph["bipartite"],
    }
    if graph["regular"] and graph["equal_capacities"]:
        rz, _ = model.laplacian_rates(args.rho)
        payload["laplacian_fastest_rate"] = float(np.max(rz))
    kind = "bipartite: holds the alternating pattern" if graph["bipartite"] else \
        "not bipartite: no alternating pattern"
    summary = (f"Model B on {graph['spec']} ({graph['n_patches']} patches, {graph['n_edges']} "
               f"edges, degree {graph['degree_min']}-{graph['degree_max']}; {kind})\n"
               f"  rho={base.rho:g}, tau={model.tau:g}, kappa={model.kappa:g}\n"
               f"  base state u_i in [{base.u.min():.6g}, {base.u.max():.6g}] "
               f"(residual {base.residual:.1e})\n"
               f"  fastest mode: {rates.fastest_field}, rate {rates.fastest_rate:+.6g}: base "
               f"state {'stable' if rates.stable else 'UNSTABLE'}")
    return summary, payload


def _simulate(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    import numpy as np

    model = _model(args)
    start = time.perf_counter()
    ens = model.simulate(args.K, args.rho, args.t_max, args.replicates, args.seed,
                         init=args.init, dt=args.dt, progress=args.progress or None)
    seconds = time.perf_counter() - start
    cmp = model.compare(ens)
    fits, lin = cmp["fit_sim"].values, cmp["fit_linear"].values
    ok = np.isfinite(fits)
    n = int(ok.sum())

    def mean_sem(x: np.ndarray) -> tuple[float, float]:
        x = x[np.isfinite(x)]
        if not x.size:
            return float("nan"), float("nan")
        return float(x.mean()), float(x.std(ddof=1) / np.sqrt(x.size)) if x.size > 1 \
            else float("nan")

    g, g_sem = mean_sem(fits)
    lf, lf_sem = mean_sem(lin)
    mf_fit, mf_sem = mean_sem(cmp["fit_meanfield"].values)
    z = ens.zeta_abs_mean.values
    payload: dict[str, Any] = {
        "graph": model.graph.summary(), "K": args.K, "rho": ens.rho, "tau": model.tau,
        "kappa": model.kappa, "t_max": args.t_max, "init": args.init,
        "replicates": ens.data["replicate"].values, "seed": ens.seed,
        "engine": ens.data.attrs["engine"], "version": ens.data.attrs["schelling_version"],
        "growth_rate": g, "growth_rate_sem": g_sem, "growth_rate_fits": fits,
        "fitted_replicates": n, "linear_rate": float(cmp.attrs["fastest_rate"]),
        "linear_fit": lf, "linear_fit_sem": lf_sem,
        "meanfield_fit": mf_fit, "meanfield_fit_sem": mf_sem,
        "zeta_final_mean": float(z[:, -1].mean()),
        "events": ens.data["events"].values[:, -1], "seconds": seconds,
    }
    if args.out:
        payload["out"] = str(ens.save(args.out))
    pm = f" ± {g_sem:.2g}" if n > 1 else ""
    fit = (f"{g:.4g}{pm} ({n} of {len(fits)} runs)" if n else
           "none: fewer than 3 records of <|zeta|> between 5x its start and 2% of saturation "
           "(a longer --t-max; a larger --K starts smaller)")
    def num(x: float) -> str:
        return f"{x:.4g}" if np.isfinite(x) else "none (no fit)"

    summary = (f"Model B on {model.graph.spec}: K={args.K}, rho={ens.rho:g}, tau={model.tau:g}, "
               f"kappa={model.kappa:g}, {len(z)} replicate(s), seed {ens.seed}\n"
               f"  growth rate of <|zeta|>: {fit}\n"
               f"  from each run's own start, same window: linear theory {num(lf)}, mean "
               f"field {num(mf_fit)}; fastest mode {payload['linear_rate']:.4g}\n"
               f"  {int(payload['events'].sum())} hops in {seconds:.2f} s")
    if args.out:
        summary += f"\n  saved to {payload['out']}"
    return summary, payload


def register(parsers: Parsers) -> None:
    parsers.group("patches", help="Model B on any graph of patches")
    p = parsers.command("rates", "growth rate and shape of every mode about the base state "
                        "of Model B on a graph (eq. P3)", _rates, group="patches")
    PARAMETERS.add_arguments(p, *_MODEL)

    p = parsers.command("simulate", "simulate Model B on a graph exactly; fitted growth rate "
                        "against the linear theory", _simulate, group="patches")
    PARAMETERS.add_arguments(p, *_MODEL, "K", "t_max", "dt", "replicates", "seed", "init")
    p.add_argument("--progress", action="store_true", help="show a progress bar")
    p.add_argument("--out", default=None, help="save the ensemble to this netCDF file")
