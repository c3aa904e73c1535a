"""``schelling study list|NAME``: run a study (its grid of sweeps) and print its tables.

    schelling study list
    schelling study phase-diagram --quick --out runs/pd
    schelling study finite-cities --out runs/fc --scheduler tcp://HOST:8786 --json

With ``--out DIR`` the study's sweeps are stored under ``DIR/sweeps`` (a rerun resumes them),
its data is written as netCDF (``DIR/NAME.nc``), or for a study of plain sweeps as each sweep's
Parquet table, netCDF Dataset and provenance (``DIR/sweeps/SWEEP/results/``), with the
provenance (seed, parameters, engine, rule, package version), and each table as
``DIR/tables/TABLE.md`` and ``DIR/tables/TABLE.json``. Without ``--out`` nothing is written.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any

from ..errors import SchellingError
from ._common import Parsers, to_jsonable, workers_arg


def _study(name: str) -> Any:
    from ..studies import STUDIES

    if name not in STUDIES:
        raise SchellingError(f"no study {name!r}; the studies are {', '.join(STUDIES)}")
    return STUDIES[name]


def _list(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    from ..studies import STUDIES

    rows = [{"name": s.name, "title": s.title} for s in STUDIES.values()]
    width = max(len(r["name"]) for r in rows)
    text = "\n".join(f"{r['name']:<{width}}  {r['title']}" for r in rows)
    return text, {"studies": rows}


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return "-" if not math.isfinite(value) else f"{value:.6g}"
    return "-" if value is None else str(value)


def markdown(rows: list[dict[str, Any]]) -> str:
    """A Markdown table of ``rows`` (the union of their keys, in order of appearance)."""
    if not rows:
        return "(no rows)\n"
    keys: list[str] = []
    for row in rows:
        keys += [k for k in row if k not in keys]
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(_cell(row.get(k)) for k in keys) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def _write_data(name: str, result: Any, out: Path) -> list[str]:
    """The study's data under ``out``: a Dataset as netCDF; a summary (a dict) as JSON; a study
    of plain sweeps as each sweep's collection (Parquet table, netCDF Dataset and provenance,
    in its folder)."""
    from ..results import save
    from ..sweep import collect

    ds = getattr(result, "data", result)
    if hasattr(ds, "to_netcdf"):
        return [str(save(ds, out / f"{name}.nc"))]
    if isinstance(result, dict):  # a study that returns its summary (a plain mapping)
        path = out / f"{name}.json"
        path.write_text(json.dumps(to_jsonable(result), indent=1) + "\n", encoding="utf-8")
        return [str(path)]
    paths = []
    for folder in result.folders.values():
        c = collect(folder)
        paths += [str(c.table_path), str(c.dataset_path), str(c.provenance_path)]
    return paths


def _write_tables(tables: dict[str, list[dict[str, Any]]], out: Path) -> list[str]:
    folder = out / "tables"
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for table, rows in tables.items():
        (folder / f"{table}.md").write_text(markdown(rows))
        (folder / f"{table}.json").write_text(json.dumps(to_jsonable(rows), indent=1) + "\n")
        paths += [str(folder / f"{table}.md"), str(folder / f"{table}.json")]
    return paths


def _run(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    from ..sweep.runners import check_backend, use_scheduler

    study = _study(args.study)
    check_backend(args.workers, args.scheduler)
    out = Path(args.out) if args.out is not None else None
    progress = False if args.json else None
    t0 = time.perf_counter()
    with use_scheduler(args.scheduler):
        result = study.run(quick=args.quick, out=None if out is None else out / "sweeps",
                           workers=args.workers, progress=progress)
    tables = study.analyse(result)
    data: list[str] = []
    if out is not None:
        data = _write_data(study.name, result, out)
        _write_tables(tables, out)
    seconds = time.perf_counter() - t0
    text = [f"study {study.name}: {study.title} ({'quick' if args.quick else 'full'}, "
            f"{seconds:.1f} s)"]
    for table, rows in tables.items():
        text += ["", f"{table}:", markdown(rows)]
    if data:
        text += [f"data: {', '.join(data)}; tables in {out / 'tables'}"]
    payload = {"study": study.name, "quick": bool(args.quick), "tables": tables, "data": data,
               "seconds": seconds}
    return "\n".join(text), payload


def register(parsers: Parsers) -> None:
    """Add ``schelling study list`` and ``schelling study NAME``."""
    from ..studies import STUDIES

    parsers.group("study", help="run a study: its grid of sweeps, then its tables")
    parsers.command("list", "list the studies", _list, group="study")
    for study in STUDIES.values():
        p = parsers.command(study.name, study.title, _run, group="study")
        p.set_defaults(study=study.name)
        p.add_argument("--quick", action="store_true",
                       help="the study's small preset (minutes, not hours)")
        p.add_argument("--out", default=None, metavar="DIR",
                       help="store the sweeps (resumable), the data and the tables here "
                            "(default: nothing is written)")
        p.add_argument("--workers", type=workers_arg, default=None,
                       help="local worker processes (default: every core)")
        p.add_argument("--scheduler", default=None, metavar="local|tcp://HOST:PORT",
                       help="run on Dask: 'local' starts a LocalCluster, an address uses an "
                            "existing scheduler (needs the dask extra)")
