"""``schelling sweep run|status|collect|kinds``: parameter sweeps from the command line.

A sweep is a TOML file (see ``examples/``), or the same options given here::

    schelling sweep run examples/sweep_meanfield.toml --out runs/mf
    schelling sweep run --kind wellmixed.simulate --set K=9 --set T=3 --set N=200 \\
        --set t_max=50 --grid 'rho=[0.05, 0.1]' --replicates 4 --seed 1 --out runs/wm
    schelling sweep status runs/wm
    schelling sweep collect runs/wm --format csv

Values take TOML syntax (``0.5``, ``"euler"`` or just ``euler``, ``[1, 2]``,
``{start = 0, stop = 1, num = 11}``); ``START:STOP:NUM`` is a range of NUM
values from START to STOP inclusive.
"""

from __future__ import annotations

import argparse
import tomllib
from pathlib import Path
from typing import Any

from ..errors import SchellingError
from ..sweep.limits import MAX_TASKS
from ._common import Parsers, positive_int, seed_arg, workers_arg


def _value(text: str) -> Any:
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def _range_or_value(text: str) -> Any:
    parts = text.split(":")
    if len(parts) in (3, 4) and ":" in text and not text.strip().startswith(("[", "{", '"')):
        start, stop, num = (_value(p) for p in parts[:3])
        out: dict[str, Any] = {"start": start, "stop": stop, "num": num}
        if len(parts) == 4:
            if parts[3] != "log":
                raise SchellingError(f"a range is START:STOP:NUM or START:STOP:NUM:log; "
                                     f"got {text!r}")
            out["log"] = True
        return out
    return _value(text)


def _assignments(items: list[str] | None, option: str, grid: bool) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items or []:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise SchellingError(f"{option} takes NAME=VALUE; got {item!r}")
        out[name] = _range_or_value(text.strip()) if grid else _value(text.strip())
    return out


def _spec(args: argparse.Namespace):
    from ..studies import register_kinds
    from ..sweep.spec import SweepSpec, parse_toml, read_sweep_file, spec_from_options
    register_kinds()  # the studies' sweep kinds

    overrides = {
        "kind": args.kind,
        "fixed": _assignments(args.set, "--set", grid=False),
        "grid": _assignments(args.grid, "--grid", grid=True),
        "replicates": args.replicates,
        "seed": args.seed,
        "record": args.record,
        "times": _range_or_value(args.times) if args.times else None,
    }
    has_options = any(v for k, v in overrides.items() if k != "kind") or args.kind
    if args.file is None:
        if not has_options:
            raise SchellingError("give a sweep FILE, or the sweep as options (--kind ... "
                                 "--grid NAME=VALUES ...)")
        data = spec_from_options(None, **overrides)
        return SweepSpec.from_dict(data)
    path = Path(args.file)
    text = read_sweep_file(path)
    spec = parse_toml(text, path=str(path))  # the file alone must be valid
    if not has_options:
        return spec
    data = spec_from_options(tomllib.loads(text), **overrides)
    merged = SweepSpec.from_dict(data)
    # what ran is the file changed by the options: record that, not the file alone
    return SweepSpec.from_dict(data, source=merged.to_toml(),
                               source_path=f"{path} with command-line options")


def _run(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    from ..sweep import run
    from ..sweep.runners import check_backend

    check_backend(args.workers, args.scheduler)
    spec = _spec(args)
    result = run(spec, args.out, workers=args.workers, scheduler=args.scheduler,
                 retry_failed=args.retry_failed, yes=args.yes,
                 progress=False if args.no_progress or args.json else None,
                 limit=args.limit)
    return result.summary(), result.to_dict()


def _status(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    from ..studies import register_kinds
    from ..sweep import status
    register_kinds()  # the studies' sweep kinds

    result = status(args.directory)
    return result.summary(), result.to_dict()


def _collect(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    from ..studies import register_kinds
    from ..sweep import collect
    register_kinds()  # the studies' sweep kinds

    result = collect(args.directory, format=args.format)
    return result.summary(), result.to_dict()


def _kinds(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    from ..studies import register_kinds
    from ..sweep.tasks import REQUIRED, kinds
    register_kinds()  # the studies' sweep kinds

    lines = []
    payload = {}
    for name, kind in sorted(kinds().items()):
        if ":" in name:
            continue
        params = {}
        for pname, p in (kind.params or {}).items():
            params[pname] = {"type": p.type.__name__.lower(),
                             "required": p.default is REQUIRED,
                             "default": None if p.default is REQUIRED else p.default}
        payload[name] = {"stochastic": kind.stochastic, "description": kind.description,
                         "params": params}
        shown = ", ".join(pname if info["required"] else f"{pname}={info['default']!r}"
                          for pname, info in params.items())
        lines.append(f"{name} ({'stochastic' if kind.stochastic else 'deterministic'}): "
                     f"{kind.description}\n    params: {shown}")
    return "\n".join(lines), {"kinds": payload}


def register(parsers: Parsers) -> None:
    """Add ``schelling sweep run|status|collect|kinds``."""
    p = parsers.command("run", "run a parameter sweep into a folder (resumes one that "
                        "was stopped)", _run, group="sweep")
    p.add_argument("file", nargs="?", metavar="FILE", help="the sweep file (TOML)")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="the sweep folder: one file per finished task; rerun to resume")
    p.add_argument("--workers", type=workers_arg, default=None, metavar="N",
                   help="local worker processes (default: every core; 1: in this process); "
                        "with --scheduler local, the LocalCluster's workers")
    p.add_argument("--scheduler", default=None, metavar="local|tcp://HOST:PORT",
                   help="run on Dask: 'local' starts a LocalCluster on 127.0.0.1, an address "
                        "uses an existing dask.distributed scheduler")
    p.add_argument("--retry-failed", action="store_true",
                   help="run the tasks that failed before again")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--yes", action="store_true",
                   help=f"run a sweep of more than {MAX_TASKS:,} tasks (refused without it)")
    p.add_argument("--limit", type=positive_int, default=None, metavar="N",
                   help="run at most N tasks of those left, then stop")
    g = p.add_argument_group("the sweep as options (over or instead of FILE)")
    g.add_argument("--kind", default=None, help="the task kind (see `schelling sweep kinds`)")
    g.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="a fixed parameter (repeat for more)")
    g.add_argument("--grid", action="append", metavar="NAME=VALUES",
                   help="a swept parameter: [v1, v2, ...] or START:STOP:NUM[:log] (repeat)")
    g.add_argument("--replicates", type=positive_int, default=None, metavar="N")
    g.add_argument("--seed", type=seed_arg, default=None, help="the sweep seed")
    g.add_argument("--record", choices=["final", "series"], default=None)
    g.add_argument("--times", default=None, metavar="START:STOP:NUM",
                   help="the time grid of recorded series")

    p = parsers.command("status", "what a sweep folder holds: done, left, failures",
                        _status, group="sweep")
    p.add_argument("directory", metavar="DIR")

    p = parsers.command("collect", "gather a sweep folder into one tidy table and one "
                        "Dataset, with provenance", _collect, group="sweep")
    p.add_argument("directory", metavar="DIR")
    p.add_argument("--format", choices=["parquet", "csv"], default="parquet",
                   help="the table's format (default parquet); the Dataset is netCDF")

    parsers.command("kinds", "the task kinds a sweep can run, and their parameters",
                    _kinds, group="sweep")
