"""``schelling reproduce`` (the paper's figures, two beyond it, and a report of its numbers
beside ours) and ``schelling figure NAME`` (one figure)."""

from __future__ import annotations

import argparse
from typing import Any

from ..figures import ALL_FIGURES
from ._common import Parsers, seed_arg, workers_arg


def _reproduce(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    from ..report import reproduce

    result = reproduce(args.out, quick=args.quick, seed=args.seed, force=args.force,
                       only=args.only, workers=args.workers,
                       progress=False if args.json else None)
    report = result.report
    lines = [f"Reproduced Rogers & McKane (2012) into {result.out} "
             f"({'quick' if args.quick else 'full'} settings, seed {args.seed}, "
             f"{result.seconds:.0f} s):"]
    for f in result.figures:
        lines.append(f"  {f.name}: {f.status:8s} {f.png}, {f.pdf}  ({f.seconds:.1f} s)")
    lines.append("")
    for r in report.rows:
        lines.append(f"  [{r.verdict:12s}] Fig. {r.figure}, {r.quantity}: ours {r.ours}; "
                     f"paper {r.paper}")
    lines.append("")
    lines.append(report.counts())
    lines.append(f"The table with its tolerances is in {result.report_md} (and "
                 f"{result.report_json}, {result.report_html}).")
    return "\n".join(lines), result.to_dict()


def _figure(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    from ..errors import SchellingError
    from ..figures import get
    from ..report import build_figure

    overrides: dict[str, Any] = {}
    if args.recompute:
        if "recompute" not in get(args.name).Settings.__dataclass_fields__:
            raise SchellingError(f"--recompute is for figures drawn from stored data "
                                 f"(phase); {args.name} is always computed")
        overrides["recompute"] = True
    f = build_figure(args.name, args.out, quick=args.quick, seed=args.seed, force=args.force,
                     workers=args.workers, progress=False if args.json else None,
                     overrides=overrides)
    return (f"{f.name}: {f.status} {f.nc}; drew {f.png} and {f.pdf} ({f.seconds:.1f} s)",
            {"name": f.name, "status": f.status, "nc": f.nc, "png": f.png, "pdf": f.pdf,
             "seconds": f.seconds})


def _common_options(p: argparse.ArgumentParser, default_out: str) -> None:
    p.add_argument("--out", default=default_out, metavar="DIR",
                   help=f"directory for the figures and their data (default: {default_out})")
    p.add_argument("--seed", type=seed_arg, default=1, help="seed of the simulations (default 1)")
    p.add_argument("--force", action="store_true",
                   help="recompute even if the saved data match the settings")
    p.add_argument("--workers", type=workers_arg, default=None,
                   help="processes for the simulations (default: all cores)")


def register(parsers: Parsers) -> None:
    p = parsers.command(
        "reproduce",
        "reproduce the paper's four figures and two beyond it (NAME.png, NAME.pdf, data "
        "NAME.nc) and a report of its numbers beside ours (report.md, report.json, "
        "report.html); its run time, measured, is in the documentation (Performance); "
        "an interrupted run resumes",
        _reproduce,
    )
    _common_options(p, "paper-figures")
    p.add_argument("--quick", action="store_true",
                   help="fewer samples and coarser grids: a preview, several times faster")
    p.add_argument("--only", default=None, metavar="FIGS",
                   help=f"comma-separated subset, e.g. fig1,fig3 (default: all of "
                        f"{', '.join(ALL_FIGURES)})")

    p = parsers.command("figure", "compute (or reuse) and draw one figure: NAME.nc, NAME.png "
                        "and NAME.pdf in --out", _figure)
    p.add_argument("name", choices=ALL_FIGURES, metavar="NAME",
                   help=f"one of {', '.join(ALL_FIGURES)}")
    _common_options(p, ".")
    p.add_argument("--quick", action="store_true",
                   help="the quick settings of schelling reproduce --quick")
    p.add_argument("--recompute", action="store_true",
                   help="phase: compute rho_c(K, T) again instead of drawing the stored data")
