"""The ``schelling`` command line.

Every command prints a readable summary by default and exactly one JSON object
on stdout with ``--json``. Bad input gives a one-line error on stderr and exit
status 2, never a traceback.

Each group of commands lives in its own module with a ``register(parsers)``
function; :data:`COMMAND_MODULES` lists them.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence

from ._common import Parsers, run_command

#: Modules that add commands; each defines ``register(parsers: Parsers)``.
COMMAND_MODULES = [
    "schelling.cli.meanfield_commands",
    "schelling.cli.wellmixed_sim_commands",
    "schelling.cli.lattice_commands",
    "schelling.cli.lattice_phase_commands",
    "schelling.cli.ring_commands",
    "schelling.cli.patches_commands",
    "schelling.cli.sweep_commands",
    "schelling.cli.unjamming_commands",
    "schelling.cli.reproduce_commands",
    "schelling.cli.explore_commands",
    "schelling.cli.study_commands",
]


def build_parser() -> Parsers:
    parsers = Parsers.new()
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(parsers)
    return parsers


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``schelling`` console script."""
    parsers = build_parser()
    try:
        args = parsers.top.parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2, one line)
        return int(exc.code or 0)
    if not hasattr(args, "handler"):
        parsers.top.print_help(sys.stderr)
        return 2
    return run_command(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
