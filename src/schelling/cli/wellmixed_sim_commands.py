"""``schelling simulate wellmixed``: exact stochastic simulation of Model A."""

from __future__ import annotations

import argparse
import math
from typing import Any

from ..wellmixed import params as _declared
from ._common import Parsers
from ._rules import add_rule_arguments
from .meanfield_commands import wellmixed_model


def _simulate(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    from ..wellmixed.stochastic import simulate

    model = wellmixed_model(args)
    ids = None
    if args.first_replicate:
        ids = list(range(args.first_replicate, args.first_replicate + args.replicates))
    runs = simulate(model, N=args.N, rho=args.rho, t_max=args.t_max,
                    replicates=None if ids else args.replicates, replicate_ids=ids,
                    seed=args.seed, engine=args.engine, record_every=args.record_every,
                    jam_threshold=args.jam_threshold, progress=args.progress)
    out = str(runs.save(args.out)) if args.out else None
    # the summary reads the arrays: no Dataset is built unless one is written
    x_final = runs.x_final
    n = runs.n_replicates
    sem = float(x_final.std(ddof=1) / math.sqrt(n)) if n > 1 else float("nan")
    unjam = runs.unjamming_times
    jammed = float(runs.jammed_fractions[-1])
    attrs = runs.attrs
    payload = {
        "model": "WellMixed", "engine": attrs["engine"], "seed": runs.seed,
        "N": args.N, "K": model.K, "T": model.T, "rule": model.rule.describe(),
        "phi": model.phi, "rho": args.rho,
        "rho_effective": runs.rho_effective, "n_A": runs.n_A, "n_B": runs.n_B,
        "t_max": args.t_max, "replicates": n,
        "replicate_ids": runs.replicate_ids,
        "jam_threshold": runs.jam_threshold,
        "x_final_mean": float(x_final.mean()), "x_final_sem": sem,
        "x_final": x_final.tolist(),
        "jammed_fraction": jammed,
        "unjamming_time": [None if math.isnan(u) else float(u) for u in unjam],
        "moves": runs.moves.tolist(),
        "out": out,
    }
    if "auto_pairs_time_fraction" in attrs:
        payload["pairs_time_fraction"] = attrs["auto_pairs_time_fraction"]
    n_unjammed = sum(1 for u in unjam if not math.isnan(u))
    lines = [
        f"Model A (well-mixed), {model.label}, N={args.N}, rho={args.rho:g} "
        f"(effective {runs.rho_effective:.6g}: {runs.n_A} A + {runs.n_B} B agents), "
        f"engine {payload['engine']}" + (
            f" ({payload['pairs_time_fraction']:.0%} of the time pairs)"
            if "pairs_time_fraction" in payload else "") + f", seed {runs.seed}",
        f"  x(t_max={args.t_max:g}) = {payload['x_final_mean']:.6g} "
        + (f"+- {sem:.2g} (sem) over {n} replicates" if n > 1 else "(1 replicate: no sem)"),
        f"  unjammed (x < {runs.jam_threshold:g}) by t_max: {n_unjammed} of {n}; "
        f"still jammed: {jammed:.3g}",
    ]
    if n_unjammed:
        lines.append("  unjamming times: " + ", ".join(
            "never" if math.isnan(u) else f"{u:.6g}" for u in unjam))
    if out:
        lines.append(f"  written to {out}")
    return "\n".join(lines), payload


def register(parsers: Parsers) -> None:
    p = parsers.command(
        "wellmixed",
        "exact stochastic simulation of Model A (well-mixed patches; paper Figs. 1-2)",
        _simulate, group="simulate")
    declared = _declared.PARAMS
    declared.add_arguments(p, "N", "K")
    add_rule_arguments(p)
    declared.add_arguments(p, "rho", "t_max", "replicates", "first_replicate", "seed", "engine",
                           "record_every", "jam_threshold")
    p.add_argument("--out", default=None, help="write the ensemble to this netCDF file (.nc)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar on stderr (default: only on a terminal)")
