"""Commands for Model B: ``schelling ring stability``, ``schelling ring meanfield``,
``schelling simulate ring``."""

from __future__ import annotations

import argparse
import time
from typing import Any

from ..errors import SchellingError
from ..ring import params as _declared
from ._common import Parsers


def _ring(args: argparse.Namespace):
    from ..ring import Ring

    return Ring(args.N, args.tau, args.kappa)


def _model_args(p: argparse.ArgumentParser) -> None:
    _declared.PARAMS.add_arguments(p, "N", "rho", "tau", "kappa")


def _stability(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    from ..ring.linear import stability_boundary

    ring = _ring(args)
    modes = ring.growth_rates(args.rho)
    lin = modes.linearisation
    rows = [{"k": int(k), "q": float(q), "rate": float(max(rz, rg)),
             "rate_zeta": float(rz), "rate_gamma": float(rg)}
            for k, q, rz, rg in zip(modes.k, modes.q, modes.rate_zeta, modes.rate_gamma)]
    boundary = stability_boundary(ring.tau, ring.kappa)
    payload = {
        "N": ring.N, "rho": lin.rho, "tau": ring.tau, "kappa": ring.kappa,
        "max_rate": modes.max_rate, "fastest_q": modes.fastest_q,
        "fastest_k": modes.fastest_k, "fastest_field": modes.fastest_field,
        "unstable": modes.unstable, "D_zeta": lin.D_zeta, "D_gamma": lin.D_gamma,
        "rho_boundary": boundary, "modes": rows,
    }
    kind = "anti-diffusive" if lin.D_zeta < 0 else "diffusive"
    lines = [f"Model B ring, N={ring.N}, rho={lin.rho:g}, tau={ring.tau:g}, kappa={ring.kappa:g}",
             f"  zeta:  D_zeta  = {lin.D_zeta:+.6g}  ({kind})",
             f"  gamma: D_gamma = {lin.D_gamma:+.6g}",
             "     k        q     rate_zeta    rate_gamma"]
    lines += [f"  {r['k']:4d}  {r['q']:7.4f}  {r['rate_zeta']:+12.6g}  {r['rate_gamma']:+12.6g}"
              for r in rows]
    lines.append(f"  largest rate {modes.max_rate:.6g} ({modes.fastest_field}, q = "
                 f"{modes.fastest_q:.4f}): homogeneous state "
                 f"{'UNSTABLE' if modes.unstable else 'stable'}")
    lines.append(f"  stable for rho above {boundary:.6g} (at this tau, kappa)")
    return "\n".join(lines), payload


def _fit_text(fit: float, fitted: int, runs: int = 1, hint: str = "a longer --t-max") -> str:
    """The growth-rate fit for a summary line; where no run could be fitted, why."""
    if fitted == 0:
        return ("none: fewer than 3 records of <|zeta|> lie in the exponential window, from 5x "
                f"its start to 2% of saturation ({hint})")
    return f"{fit:.4g}" + (f" (mean of {fitted} of {runs} runs)" if runs > 1 else "")


def _meanfield(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    import numpy as np

    from ..ring.meanfield import fit_growth_rate
    from ..seeds import resolve_seed

    ring = _ring(args)
    seed = None
    ring.check_K(args.K)  # checked whatever the start: a bad option is never ignored
    alpha0, beta0 = ring.alternating_state(args.rho, args.epsilon)
    if args.init == "random":
        seed = resolve_seed(args.seed)
        a, b = ring.random_city(args.K, args.rho, seed=seed)
        alpha0, beta0 = a / args.K, b / args.K
    traj = ring.mean_field(alpha0, beta0, args.t_max, dt=args.dt)
    z = traj.zeta_abs_mean
    rate = ring.growth_rates(traj.rho).max_rate
    fit = fit_growth_rate(traj.t, z, 5 * z[0], 0.02 * (1 - traj.rho))
    payload: dict[str, Any] = {
        "N": ring.N, "rho": traj.rho, "tau": ring.tau, "kappa": ring.kappa,
        "init": args.init, "t_max": args.t_max, "max_rate": rate, "growth_rate_fit": fit,
        "zeta_initial": float(z[0]), "zeta_final": float(z[-1]),
        "alpha_final": traj.alpha[-1], "beta_final": traj.beta[-1],
        "t": traj.t, "zeta_abs_mean": z,
    }
    if seed is not None:
        payload.update(seed=seed, K=args.K)
    if args.out:
        from ..results import save

        payload["out"] = str(save(traj.to_xarray(), args.out))
    summary = (f"eq. (5) on N={ring.N}, rho={traj.rho:g}, tau={ring.tau:g}, kappa={ring.kappa:g}"
               f" from the {args.init} state, to t={args.t_max:g}\n"
               f"  <|zeta|>: {z[0]:.4g} -> {z[-1]:.4g}\n"
               f"  growth-rate fit {_fit_text(fit, int(np.isfinite(fit)))} "
               f"(linear theory: {rate:.4g})")
    if args.out:
        summary += f"\n  saved to {payload['out']}"
    return summary, payload


def _simulate(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    import numpy as np

    ring = _ring(args)
    start = time.perf_counter()
    ens = ring.simulate(args.K, args.rho, args.t_max, args.replicates, args.seed, dt=args.dt,
                        first_replicate=args.first_replicate, progress=args.progress or None)
    seconds = time.perf_counter() - start
    z = ens.zeta_abs_mean.values
    fits = ens.growth_rate_fit()
    rate = ring.growth_rates(float(ens.provenance["parameters"]["rho"])).max_rate
    finite = fits[np.isfinite(fits)]
    payload: dict[str, Any] = {
        "N": ring.N, "K": args.K, "rho": args.rho, "tau": ring.tau, "kappa": ring.kappa,
        "t_max": args.t_max, "replicates": ens.data["replicate"].values,
        "seed": ens.seed, "engine": ens.data.attrs["engine"],
        "zeta_final_mean": float(z[:, -1].mean()), "zeta_final": z[:, -1],
        "growth_rate_fit": float(finite.mean()) if finite.size else float("nan"),
        "growth_rate_fits": fits, "max_rate": rate,
        "events": ens.data["events"].values[:, -1], "seconds": seconds,
    }
    if args.out:
        payload["out"] = str(ens.save(args.out))
    fit_text = _fit_text(payload["growth_rate_fit"], finite.size, len(z),
                         "a longer --t-max; a larger --K starts smaller")
    summary = (f"Model B ring: N={ring.N}, K={args.K}, rho={args.rho:g}, tau={ring.tau:g}, "
               f"kappa={ring.kappa:g}, {len(z)} replicate(s), seed {ens.seed}\n"
               f"  <|zeta|>(t_max={args.t_max:g}) = {payload['zeta_final_mean']:.4g} "
               f"(mean over replicates)\n"
               f"  growth-rate fit {fit_text} "
               f"(linear theory, fastest mode: {rate:.4g})\n"
               f"  {int(payload['events'].sum())} hops in {seconds:.2f} s")
    if args.out:
        summary += f"\n  saved to {payload['out']}"
    return summary, payload


def register(parsers: Parsers) -> None:
    p = parsers.command("stability", "growth rate of every Fourier mode about the homogeneous "
                        "state of Model B (linearised eq. 5)", _stability, group="ring")
    _model_args(p)

    declared = _declared.PARAMS
    p = parsers.command("meanfield", "integrate Model B's reaction-diffusion equations (eq. 5)",
                        _meanfield, group="ring")
    _model_args(p)
    declared.add_arguments(p, "t_max", "dt", "init", "epsilon", "K", "seed",
                           dt={"help": "output interval"},
                           K={"default": 10**6,
                              "help": "patch size of the random city (--init random; default "
                                      "1e6)"},
                           seed={"help": "seed of the random city"})
    p.add_argument("--out", default=None, help="save the trajectory to this netCDF file")

    p = parsers.command("ring", "simulate Model B (ring of large patches) exactly",
                        _simulate, group="simulate")
    _model_args(p)
    declared.add_arguments(p, "K", "t_max", "dt", "replicates", "first_replicate", "seed")
    p.add_argument("--progress", action="store_true", help="show a progress bar")
    p.add_argument("--out", default=None, help="save the ensemble to this netCDF file")


__all__ = ["SchellingError", "register"]
