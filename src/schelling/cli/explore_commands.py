"""``schelling explore``: the interactive explorer in the browser."""

from __future__ import annotations

import argparse
import gc
from typing import Any

from ._common import Parsers


def _explore(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    from ..explore import serve
    from ..explore.limits import Limits, parse_size

    limits = Limits(max_sessions=args.max_sessions, memory=parse_size(args.memory))
    url = serve(model=args.model, host=args.host, port=args.port,
                open_browser=not args.no_browser, token=args.token, no_token=args.no_token,
                limits=limits)
    # the process ends next: spare the collector a pass over every module's objects on the
    # way out (it halves the time from Ctrl-C or SIGTERM to exit)
    gc.freeze()
    return f"schelling explore: stopped ({url})", {"url": url, "stopped": True}


def register(parsers: Parsers) -> None:
    p = parsers.command(
        "explore",
        "watch, steer and export the models live in the browser (a local web server; "
        "Ctrl-C stops it)", _explore)
    p.add_argument("--model", choices=["lattice", "wellmixed", "ring"], default="lattice",
                   help="the model a new tab opens with (default lattice)")
    p.add_argument("--port", type=int, default=8050,
                   help="port to listen on (default 8050; 0 takes a free one)")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to listen on (default 127.0.0.1: this machine only; another "
                   "address, e.g. 0.0.0.0 for a classroom, lets the network in, and then every "
                   "request needs the token in the URL the server prints)")
    p.add_argument("--token", default=None,
                   help="the token the URL must carry (?token=...); default: a random one away "
                   "from loopback, none on loopback")
    p.add_argument("--no-token", dest="no_token", action="store_true",
                   help="require no token (refused unless the host is loopback)")
    p.add_argument("--max-sessions", dest="max_sessions", type=int, default=64,
                   help="the most tabs open at once (default 64); a tab past it is told so")
    p.add_argument("--memory", default="1GB",
                   help="memory for all the tabs' videos together, e.g. 512MB or 1GB (default "
                   "1GB); past it the videos keep fewer frames, oldest first")
    p.add_argument("--no-browser", dest="no_browser", action="store_true",
                   help="print the URL but do not open a browser")
