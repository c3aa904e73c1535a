"""``schelling lattice-phases``: the lattice's phase diagrams.

``--rule gauvin``: Gauvin, Vannimenus and Nadal's diagram (frozen / segregated / mixed over
tolerance and vacancy density) with our ``gauvin`` preset, beside their thresholds.
``--rule twin``: where the paper's twin lattice (T = 3, Moore) jams, rho_c(L), its
extrapolation to large L, and the neighbourhood-geometry control that explains why it differs
from Model A's 0.0796.

Both run through a sweep folder (``--out``): interrupted, the same command resumes.
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from ..errors import SchellingError
from ..lattice import params as lattice_params
from ..params import RUN
from ._common import Parsers, positive_int


def _gauvin(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    from ..results import save
    from ..studies import lattice_phases as P

    settings = P.GAUVIN_QUICK if args.quick else P.GAUVIN
    changes = {k: v for k, v in (("L", args.L), ("replicates", args.replicates),
                                 ("boundary", args.boundary)) if v is not None}
    settings = settings.with_(**changes)
    out = args.out or ("lattice-phases-gauvin-quick" if args.quick else "lattice-phases-gauvin")
    ds = P.phase_diagram(settings, seed=args.seed, out=out, workers=args.workers,
                         progress=args.progress)
    path = save(ds, f"{out}/results/lattice-phases-gauvin.nc")
    figure = None
    if args.figure:
        figure = _figure(ds, args.figure)
    comparison = json.loads(ds.attrs["comparison"])
    lines = [f"Lattice phase diagram, rule gauvin: L={settings.L} ({settings.boundary} edges), "
             f"{settings.replicates} runs a point, t_max={settings.t_max:g}, seed {args.seed}",
             "   rho    T_f  (theirs)  nature       T_s           nature      chi_s peak"]
    for i, rho in enumerate(ds["rho"].values):
        theirs = P.GAUVIN_T_F.get(round(float(rho), 10), "")
        lines.append(f"  {rho:5.2f}  {_step(ds, 'T_f', i):>5}  {theirs:>7}   "
                     f"{ds['T_f_nature'].values[i]:<11}  {_bracket(ds, i):<12}  "
                     f"{ds['T_s_nature'].values[i]:<11} {_label(ds['T_s_peak'].values[i]):>6}")
    agree = sum(r["agree"] for r in comparison)
    lines.append(f"  agreement with Gauvin et al. (judged by our 95% intervals): {agree} of "
                 f"{len(comparison)} printed thresholds")
    for r in comparison:
        if not r["agree"]:
            lines.append(f"    differs: {r['line']} at rho={r['rho']:g}: theirs {r['theirs']}, "
                         f"ours {r['ours']}")
    check = json.loads(ds.attrs.get("threshold_check", "[]"))
    for c in check:
        points = ", ".join(f"T={p['T']}: {p['moving']:.2f} [{p['moving_low']:.2f}, "
                           f"{p['moving_high']:.2f}]" for p in c["points"])
        lines.append(f"    rho={c['rho']:g}, {c['points'][0]['runs']} runs a tolerance: not "
                     f"frozen {points} -> T_f {c['ours_checked']} (theirs {c['theirs']})")
    lines.append(f"  diagram saved to {path}" + (f"; figure {figure}" if figure else ""))
    payload = {"rule": "gauvin", "settings": settings.to_dict(), "seed": args.seed,
               "out": str(out), "dataset": str(path), "figure": figure,
               "transitions": _transitions(ds), "comparison": comparison,
               "threshold_check": check}
    return "\n".join(lines), payload


def _label(T: float) -> str:
    from ..studies.lattice_phases import tolerance_label

    return tolerance_label(T) if math.isfinite(T) else "-"


def _step(ds: Any, kind: str, i: int) -> str:
    return _label(float(ds[f"{kind}_step"].values[i]))


def _bracket(ds: Any, i: int) -> str:
    step = float(ds["T_s_step"].values[i])
    if not math.isfinite(step):
        return "-"
    return f"{_label(float(ds['T_s_before'].values[i]))} -> {_label(step)}"


def _transitions(ds: Any) -> list[dict[str, Any]]:
    out = []
    for i, rho in enumerate(ds["rho"].values):
        row: dict[str, Any] = {"rho": float(rho)}
        for kind in ("T_f", "T_s"):
            for key in ("step", "before", "peak", "jump"):
                row[f"{kind}_{key}"] = float(ds[f"{kind}_{key}"].values[i])
            row[f"{kind}_nature"] = str(ds[f"{kind}_nature"].values[i])
        out.append(row)
    return out


def _figure(ds: Any, path: str) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..figures import lattice_phases

    ax = lattice_phases.draw(ds)
    ax.figure.savefig(path, dpi=150)
    plt.close(ax.figure)
    return path


def _twin(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    from ..studies import lattice_jamming as J

    settings = J.TWIN_QUICK if args.quick else J.TWIN
    changes = {k: v for k, v in (("replicates", args.replicates),) if v is not None}
    if args.L is not None:
        changes["Ls"] = (args.L,)
    if args.boundary is not None:
        changes["boundaries"] = (args.boundary,)
    settings = settings.with_(**changes)
    out = args.out or ("lattice-phases-twin-quick" if args.quick else "lattice-phases-twin")
    result = J.twin_jamming(settings, seed=args.seed, out=out, workers=args.workers,
                            progress=args.progress)
    path = result.save(f"{out}/results/lattice-phases-twin.nc")
    figure = _twin_figure(result, args.figure) if args.figure else None
    return result.summary() + f"\n  saved to {path}" + (f"; figure {figure}" if figure else ""), {
        "rule": "twin", "seed": args.seed, "out": str(out), "dataset": str(path),
        "figure": figure, **result.to_dict()}


def _twin_figure(result: Any, path: str) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..figures import lattice_phases

    ax = lattice_phases.draw_twin(result.data)
    ax.figure.savefig(path, dpi=150)
    plt.close(ax.figure)
    return path


def _run(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    if args.L is not None and args.L < 3:
        raise SchellingError(f"L must be at least 3; got --L {args.L}")
    return _gauvin(args) if args.rule == "gauvin" else _twin(args)


def register(parsers: Parsers) -> None:
    p = parsers.command(
        "lattice-phases", "the lattice's phase diagrams: Gauvin et al.'s (--rule gauvin) or "
        "where the twin lattice jams (--rule twin); resumable", _run)
    p.add_argument("--rule", choices=["gauvin", "twin"], required=True,
                   help="gauvin: frozen/segregated/mixed over (T, rho) beside Gauvin, "
                        "Vannimenus & Nadal (2009); twin: rho_c(L) of the twin lattice")
    p.add_argument("--quick", action="store_true",
                   help="small settings (a preview) instead of the full study")
    p.add_argument("--out", default=None,
                   help="sweep folder (default lattice-phases-RULE[-quick]); rerun to resume")
    p.add_argument("--workers", type=positive_int, default=None,
                   help="worker processes (default: every core)")
    # the lattice's and the runs' own declarations, with the study's defaults
    RUN.add_arguments(p, "seed", "replicates",
                      seed={"default": 2009, "help": "sweep seed (default 2009)"},
                      replicates={"default": None, "help": "runs per point"})
    lattice_params.PARAMS.add_arguments(
        p, "L", "boundary",
        L={"default": None, "required": False,
           "help": "lattice side (gauvin: default 50, quick 30; twin: one L only)"},
        boundary={"default": None, "help": "edges (gauvin: default free, theirs; twin: both)"})
    p.add_argument("--figure", default=None, help="also draw the figure to this PNG file")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar (default: when stderr is a terminal)")
