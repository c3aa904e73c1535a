"""``schelling unjamming``: finite cities near the jamming point (Model A).

The survival of the jammed state in ``--replicates`` random cities: Kaplan-Meier S(t),
P_unjam(t_max) and the median unjamming time with their confidence intervals, and how
often each city's fate matches eq. (2) integrated from its own start
(:func:`schelling.wellmixed.unjamming.unjamming`).
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from ..wellmixed import params as _declared
from ._common import Parsers
from ._rules import add_rule_arguments
from .meanfield_commands import wellmixed_model


def _fmt(value: float) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "n/a"
    if math.isinf(value):
        return "inf"
    return f"{value:.4g}"


def _unjamming(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    from ..wellmixed.unjamming import UnjammingCriterion, unjamming

    model = wellmixed_model(args)
    criterion = UnjammingCriterion(args.lower, args.upper, args.settled)
    result = unjamming(model, args.N, args.rho, args.t_max, args.replicates, args.seed,
                       criterion=criterion, record_every=args.record_every,
                       predict=args.predict, progress=args.progress)
    out = str(result.save(args.out)) if args.out else None
    payload = result.summary()
    payload["out"] = out
    p = result.p_unjam
    med = result.median_time
    n = payload["replicates"]
    lines = [
        f"Model A, K={model.K}, rule {model.rule}, phi={model.phi:g}",
        f"  N={args.N}, rho={args.rho:g} (effective {payload['rho_effective']:.6g}), "
        f"t_max={args.t_max:g}, {n} cities, seed {payload['seed']}",
        f"  unjammed (x < {criterion.lower:g}, re-armed above {criterion.upper:g}): "
        f"{payload['unjammed']}; absorbed (jammed for good): {payload['absorbed']}; "
        f"still jammed at t_max: {payload['undecided']}",
        f"  P_unjam(t_max) = {p.value:.3f}  [{p.lo:.3f}, {p.hi:.3f}]  "
        f"({payload['confidence']:.0%}, {p.method})",
        f"  median unjamming time = {_fmt(med.value)}  [{_fmt(med.lo)}, {_fmt(med.hi)}]"
        + ("  (fewer than half unjam by t_max)" if math.isnan(med.value) else ""),
        f"  median among unjammed runs = {_fmt(payload['median_time_unjammed'])}  "
        f"[{_fmt(payload['median_time_unjammed_ci'][0])}, "
        f"{_fmt(payload['median_time_unjammed_ci'][1])}]",
    ]
    if "agreement" in payload:
        a = payload["agreement"]
        lines.append(f"  own start's eq. (2) fate agrees for {a['agree']} of {a['decided']} "
                     "decided cities")
    curve = result.survival
    marks = [args.t_max * f for f in (0.1, 0.25, 0.5, 1.0)]
    lines.append("  S(t): " + ", ".join(f"S({t:g}) = {float(curve(t)):.3f}" for t in marks))
    if out:
        lines.append(f"  written to {out}")
    return "\n".join(lines), payload


def register(parsers: Parsers) -> None:
    p = parsers.command(
        "unjamming",
        "survival of the jammed state in finite cities of Model A near rho_c: Kaplan-Meier "
        "S(t), P_unjam, median unjamming time, each city's own mean-field fate",
        _unjamming)
    declared = _declared.PARAMS
    declared.add_arguments(p, "N", "K", N={"help": "patches per city (default 1000)"})
    add_rule_arguments(p)
    declared.add_arguments(
        p, "rho", "t_max", "replicates", "seed",
        t_max={"help": "how long each city is followed, in units of N steps"},
        replicates={"default": 100, "help": "number of cities (default 100)"})
    _declared.UNJAMMING.add_arguments(p, "lower", "upper", "settled")
    declared.add_arguments(p, "record_every", record_every={
        "help": "time between recorded values of x (default t_max/1000)"})
    _declared.UNJAMMING.add_arguments(p, "predict")
    p.add_argument("--out", default=None, help="write the result to this netCDF file (.nc)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar on stderr (default: only on a terminal)")
