"""``schelling reproduce``: the paper's four figures and a report of its numbers beside ours."""

from __future__ import annotations

import argparse
from typing import Any

from ._common import Parsers, positive_int, seed_arg


def _handler(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    from ..report import reproduce

    result = reproduce(args.out, quick=args.quick, seed=args.seed, force=args.force,
                       only=args.only, workers=args.workers,
                       progress=False if args.json else None)
    report = result.report
    lines = [f"Reproduced Rogers & McKane (2012) into {result.out} "
             f"({'quick' if args.quick else 'full'} settings, seed {args.seed}, "
             f"{result.seconds:.0f} s):"]
    for f in result.figures:
        lines.append(f"  {f.name}: {f.status:8s} {f.png}  ({f.seconds:.1f} s)")
    lines.append("")
    for r in report.rows:
        mark = {True: "agrees", False: "DIFFERS", None: "-"}[r.agrees]
        lines.append(f"  [{mark:7s}] Fig. {r.figure}, {r.quantity}: ours {r.ours}; "
                     f"paper {r.paper}")
    lines.append("")
    lines.append(f"{report.agreed} agree, {report.disagreed} differ; the table with notes is in "
                 f"{result.report_md} (and {result.report_json}).")
    return "\n".join(lines), result.to_dict()


def register(parsers: Parsers) -> None:
    p = parsers.command(
        "reproduce",
        "reproduce the paper's four figures (figN.png, data figN.nc) and a report of its "
        "numbers beside ours (report.md, report.json)",
        _handler,
    )
    p.add_argument("--out", default="paper-figures", metavar="DIR",
                   help="directory for the figures, their data and the report "
                        "(default: ./paper-figures)")
    p.add_argument("--quick", action="store_true",
                   help="fewer samples and coarser grids: a minute or two instead of ~10")
    p.add_argument("--seed", type=seed_arg, default=1, help="seed of the simulations (default 1)")
    p.add_argument("--force", action="store_true",
                   help="recompute figures even if their saved data match the settings")
    p.add_argument("--only", default=None, metavar="FIGS",
                   help="comma-separated subset, e.g. fig1,fig3 (default: all four)")
    p.add_argument("--workers", type=positive_int, default=None,
                   help="processes for the simulations (default: all cores)")
