"""Commands of Model A's mean field: meanfield, jamming, relaxation, phase-diagram."""

from __future__ import annotations

import argparse
import math

from ..errors import SchellingError
from ..rule_options import DEFAULT_PHI, DEFAULT_T
from ..validation import check_at_most, check_meanfield
from ..wellmixed import params as _declared
from ._common import Parsers, positive_float, positive_int, workers_arg
from ._rules import add_rule_arguments, is_paper_model, phi_from_args, rule_from_args

PAPER_RHO_C = 0.079615
#: Widest bisection bracket asked for (declared with tol).
MAX_TOL = _declared.MAX_TOL
#: Most values of rho - rho_c in one relaxation run.
MAX_POINTS = 1000


def _check_tol(tol: float) -> None:
    _declared.PARAMS["tol"].check(tol)


def wellmixed_model(args: argparse.Namespace):
    """Model A from ``--K`` and the rule options: ``WellMixed(K, T)`` for the paper's rule."""
    from ..wellmixed.model import WellMixed

    if is_paper_model(args):
        return WellMixed(K=args.K, T=DEFAULT_T if args.T is None else args.T)
    return WellMixed(K=args.K, rule=rule_from_args(args), phi=phi_from_args(args))


def _add_model(p: argparse.ArgumentParser) -> None:
    _declared.PARAMS.add_arguments(p, "K")
    add_rule_arguments(p)


def _rule_payload(model) -> dict:
    return {"rule": model.rule.describe(), "phi": model.phi}


def _add_integrator(p: argparse.ArgumentParser) -> None:
    # no default here: each command chooses its own (the mean field Dormand-Prince, the
    # searches for rho_c the stiff integrator)
    _declared.PARAMS.add_arguments(p, "method", "dt", method={"default": None})


def _meanfield(args: argparse.Namespace):
    from ..wellmixed.meanfield import integrate
    from ..wellmixed.steady import end_state

    model = wellmixed_model(args)
    check_meanfield(model.K, args.t_max, args.dt)
    tr = integrate(model, args.rho, t_max=args.t_max, method=args.method or "adaptive",
                   dt=args.dt, initial=args.initial, progress=None)
    if args.out:
        tr.save(args.out)
    slowest = None
    if tr.outcome != "undecided":
        slowest = end_state(tr).slowest_rate
    payload = {"K": model.K, "T": model.T, **_rule_payload(model), "rho": tr.rho,
               "method": tr.method, "dt": tr.dt, "initial": args.initial, "x_inf": tr.x_inf,
               "x_pairs_inf": float(tr.x_pairs[-1]), "outcome": tr.outcome,
               "t_settle": tr.t_settle, "t_end": tr.t_end, "W_A": float(tr.W_A[-1]),
               "W_B": float(tr.W_B[-1]), "slowest_eigenvalue": slowest,
               "conservation_error": tr.conservation_error, "R": tr.R, "out": args.out}
    settle = ("did not settle" if math.isnan(tr.t_settle)
              else f"settled at t = {tr.t_settle:.6g}")
    lines = [
        f"Model A mean field, {model.label}, rho={tr.rho:g} "
        f"({tr.method}{f', dt={tr.dt:g}' if tr.dt else ''}, {args.initial} start)",
        f"  outcome          {tr.outcome} ({settle})",
        f"  x_inf            {tr.x_inf:.10g}   (pair-weighted {tr.x_pairs[-1]:.10g})",
        f"  W_A, W_B         {tr.W_A[-1]:.3e}, {tr.W_B[-1]:.3e}",
    ]
    if slowest is not None:
        lines.append(f"  slowest eigenvalue  {slowest:.6g}")
    lines.append(f"  conservation error  {tr.conservation_error:.2e}")
    if args.out:
        lines.append(f"  trajectory saved to {args.out}")
    return "\n".join(lines), payload


def _jamming(args: argparse.Namespace):
    from ..wellmixed.jamming import SEARCH_METHOD, jamming_point

    model = wellmixed_model(args)
    _check_tol(args.tol)
    jp = jamming_point(model, tol=args.tol, method=args.method or SEARCH_METHOD, dt=args.dt,
                       eigen=not args.no_eigen)
    payload = jp.to_dict()
    if not jp.has_transition:
        return (f"{model.label}: no jamming transition ({jp.note})", payload)
    lo, hi = jp.bracket
    lines = [
        f"Jamming point of Model A's mean field, {model.label} "
        f"({jp.method}{f', dt={jp.dt:g}' if jp.dt else ''})",
        f"  rho_c (bisection)     {jp.rho_c:.10f} +- {jp.uncertainty:.1e}",
        f"  bracket               [{lo:.10f}, {hi:.10f}]",
    ]
    if jp.eigenvalue is not None:
        lines.append(f"  eigenvalue estimate   {jp.eigenvalue.rho_c:.10f} +- "
                     f"{jp.eigenvalue.stderr:.1e}  (slowest eigenvalue^2 -> 0)")
    if (model.K, model.T, model.phi) == (9, 3, DEFAULT_PHI):
        lines.append(f"  paper (Euler)         {PAPER_RHO_C}")
    lines.append(f"  integrations          {jp.integrations}")
    return "\n".join(lines), payload


def _limit(fit, tol: float) -> dict | None:
    """The exponent as delta -> 0 (:func:`schelling.figures.fig3.limit_exponent`); rho_c's
    bracket is at most ``tol`` wide. None with fewer points than it needs."""
    from ..figures.fig3 import MIN_POINTS, limit_exponent

    if len(fit.delta) < MIN_POINTS:
        return None
    return limit_exponent(fit.delta, fit.R, tol)


def _relaxation(args: argparse.Namespace):
    from ..wellmixed.jamming import relaxation_times

    if not 0 < args.delta_min < args.delta_max < 1:
        raise SchellingError("need 0 < --delta-min < --delta-max < 1 (rho_c + delta is a "
                             "vacancy density)")
    if args.points < 2:
        raise SchellingError("--points must be at least 2")
    check_at_most("--points", args.points, MAX_POINTS)
    _check_tol(args.tol)
    model = wellmixed_model(args)
    import numpy as np

    deltas = np.geomspace(args.delta_min, args.delta_max, args.points)
    fit = relaxation_times(model, deltas, method=args.method or "adaptive", dt=args.dt,
                           tol=args.tol)
    limit = _limit(fit, args.tol)
    payload = {"K": model.K, "T": model.T, **_rule_payload(model), "rho_c": fit.rho_c,
               "method": fit.method,
               "exponent": fit.exponent, "exponent_stderr": fit.exponent_stderr,
               "exponent_limit": limit["exponent"] if limit else None,
               "exponent_limit_uncertainty": limit["uncertainty"] if limit else None,
               "prefactor": fit.prefactor, "points": fit.points}
    lines = [f"Relaxation time R = int (x - x_inf) dt, {model.label}, "
             f"rho_c = {fit.rho_c:.10f}",
             "  rho - rho_c        R"]
    lines += [f"  {p['delta']:<12.4e}  {p['R']:.6g}" for p in fit.points]
    if limit:
        lines.append(f"  exponent as delta -> 0  {limit['exponent']:.5f} +- "
                     f"{limit['uncertainty']:.1e} (limit of the local slopes; paper: -1/2)")
    lines.append(f"  straight line through all points  {fit.exponent:.4f} (biased by the "
                 "correction to the power law)")
    return "\n".join(lines), payload


def _phase_diagram(args: argparse.Namespace):
    from ..studies.phase_diagram import phase_diagram
    from ..wellmixed.jamming import SEARCH_METHOD

    _check_tol(args.tol)
    check_meanfield(args.K_max, dt=args.dt)
    options = {k: v for k, v in (("push", args.push), ("temperature", args.temperature),
                                 ("compare", args.compare), ("strict", args.strict))
               if v not in (None, False)}
    phi = phi_from_args(args)
    method = args.method or SEARCH_METHOD
    pdg = phase_diagram(args.K_max, tol=args.tol, method=method, dt=args.dt,
                        workers=args.workers, store=args.store, K_min=args.K_min,
                        rule_options=options, phi=phi)
    payload = {"K_max": args.K_max, "tol": args.tol, "method": method,
               "rule_options": options, "phi": phi, "store": args.store, "points": pdg.points}
    variant = ", ".join([*(f"{k}={v}" for k, v in options.items()),
                         *([f"phi={phi:g}"] if phi != DEFAULT_PHI else [])])
    lines = [f"Jamming point rho_c(K, T) of Model A's mean field (tol {args.tol:g}"
             f"{'; ' + variant if variant else ''}); '-' = no transition", "   K \\ T " + "".join(
                 f"{T:>9d}" for T in range(1, args.K_max // 2 + 1))]
    by_K: dict[int, dict[int, dict]] = {}
    for p in pdg.points:
        by_K.setdefault(p["K"], {})[p["T"]] = p
    for K in sorted(by_K):
        row = "".join(f"{by_K[K][T]['rho_c']:9.5f}" if by_K[K][T]["rho_c"] is not None
                      else f"{'error' if 'error' in by_K[K][T] else '-':>9}"
                      for T in sorted(by_K[K]))
        lines.append(f"  {K:>3d}    {row}")
    errors = [p for p in pdg.points if "error" in p]
    claim_fail = [p for p in pdg.points if 2 * p["T"] < p["K"] and p["has_transition"] is False]
    lines.append("  paper's claim (K >= 3, T < K/2 suffice): "
                 + ("holds on this grid" if not claim_fail else
                    "fails at " + ", ".join(f"(K={p['K']},T={p['T']})" for p in claim_fail)))
    for p in errors:
        lines.append(f"  K={p['K']}, T={p['T']} failed (rerun to retry): {p['error']}")
    if args.store:
        lines.append(f"  results kept in {args.store}")
    return "\n".join(lines), payload


def register(parsers: Parsers) -> None:
    declared = _declared.PARAMS
    p = parsers.command("meanfield", "integrate Model A's master equation (eq. 2) to "
                        "equilibrium or to a given time", _meanfield)
    _add_model(p)
    declared.add_arguments(p, "rho")
    _add_integrator(p)
    declared.add_arguments(p, "t_max", "initial", t_max={
        "required": False, "default": None,
        "help": "stop at this time (default: run to equilibrium)"})
    p.add_argument("--out", default=None, help="save the trajectory to this netCDF file")

    p = parsers.command("jamming", "the jamming point rho_c of Model A's mean field", _jamming)
    _add_model(p)
    _add_integrator(p)
    declared.add_arguments(p, "tol")
    p.add_argument("--no-eigen", action="store_true",
                   help="skip the eigenvalue-extrapolation estimate")

    p = parsers.command("relaxation", "the relaxation time R(rho) just above rho_c "
                        "and its power law (Fig. 3)", _relaxation)
    _add_model(p)
    _add_integrator(p)
    p.add_argument("--delta-min", type=positive_float, default=1e-6)
    p.add_argument("--delta-max", type=positive_float, default=1e-2)
    p.add_argument("--points", type=positive_int, default=13)
    declared.add_arguments(p, "tol", tol={"default": 1e-10})

    p = parsers.command("phase-diagram", "rho_c over (K, T) for 3 <= K <= K-max, "
                        "1 <= T <= K/2", _phase_diagram)
    p.add_argument("--K-max", type=positive_int, default=30)
    p.add_argument("--K-min", type=positive_int, default=3)
    declared.add_arguments(p, "tol", tol={"default": 1e-9})
    _add_integrator(p)
    add_rule_arguments(p, count_threshold=False, share=False)
    p.add_argument("--workers", type=workers_arg, default=None,
                   help="worker processes (default: every core)")
    p.add_argument("--store", default="phase-diagram.jsonl",
                   help="JSON-lines file keeping finished points (default "
                        "phase-diagram.jsonl); a rerun resumes from it")
