"""What every command shares: parser groups, output (summary or JSON), errors."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from .._json import jsonable
from ..errors import SchellingError
from ..params import Parameters


class _ArgumentParser(argparse.ArgumentParser):
    """argparse with one-line errors and exit status 2, in the form of every other error of
    the command line (``schelling: error: ...``), the command named for its help."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"schelling: error: {message} (see: {self.prog} --help)\n")
        sys.exit(2)

    def _get_values(self, action: argparse.Action, arg_strings: list[str]) -> Any:
        # "--opt=--" would hand the option an empty list (argparse drops the "--")
        if action.option_strings and action.nargs is None and arg_strings == ["--"]:
            self.error(f"argument {'/'.join(action.option_strings)}: expected a value, "
                       "got '--'")
        return super()._get_values(action, arg_strings)


@dataclass
class Parsers:
    """The parser tree; command modules add to it.

    ``top`` is the ``schelling`` parser. :meth:`group` returns (creating on first
    use) the sub-command parser set of a group such as ``simulate``, ``animate``,
    ``ring`` or ``sweep``, so that several modules can add to one group.
    """

    top: argparse.ArgumentParser
    commands: Any
    groups: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def new(cls) -> Parsers:
        from .. import __version__

        top = _ArgumentParser(
            prog="schelling",
            description="Schelling-type models of segregation: simulation and mean-field theory "
            "(Rogers & McKane, PRE 85, 041136, 2012).",
        )
        top.add_argument("--version", action="version", version=f"schelling {__version__}")
        commands = top.add_subparsers(title="commands", metavar="COMMAND",
                                      parser_class=_ArgumentParser)
        return cls(top=top, commands=commands)

    def command(self, name: str, help: str, handler: Callable[[argparse.Namespace], Any],
                group: str | None = None) -> argparse.ArgumentParser:
        """Add a command ``schelling [group] name`` whose ``handler(args)`` does the work.

        The handler returns ``(summary_text, json_object)``; the ``--json`` flag
        is added here and chooses which of the two is printed.
        """
        sub = self.group(group) if group else self.commands
        parser = sub.add_parser(name, help=help, description=help)
        parser.add_argument("--json", action="store_true",
                            help="print exactly one JSON object on stdout instead of a summary")
        parser.set_defaults(handler=handler)
        return parser

    def group(self, name: str, help: str | None = None) -> Any:
        if name not in self.groups:
            parser = self.commands.add_parser(name, help=help or f"{name} commands")
            self.groups[name] = parser.add_subparsers(title=f"{name} commands",
                                                      metavar="COMMAND",
                                                      parser_class=_ArgumentParser)
        return self.groups[name]


def to_jsonable(value: Any) -> Any:
    """Numpy values, tuples and non-finite floats made JSON-safe (``_json.jsonable``)."""
    return jsonable(value, finite=True)


def run_command(args: argparse.Namespace) -> int:
    """Run a parsed command: print its result, turn user errors into exit status 2."""
    try:
        summary, payload = args.handler(args)
    except SchellingError as err:
        sys.stderr.write(f"schelling: error: {err}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("schelling: interrupted\n")
        return 130
    if getattr(args, "json", False):
        sys.stdout.write(json.dumps(to_jsonable(payload)) + "\n")
    else:
        sys.stdout.write(summary.rstrip("\n") + "\n")
    return 0


def add_declared(parser: Any, params: Parameters, *names: str, title: str | None = None,
                 **overrides: dict[str, Any]) -> None:
    """Add the options of the named declared parameters (:mod:`schelling.params`) to a
    command's parser, in an argument group ``title`` if given; ``overrides[name]`` changes
    one option's default, requiredness or help for this command only."""
    target = parser.add_argument_group(title) if title else parser
    params.add_arguments(target, *names, **overrides)


def positive_float(text: str) -> float:
    value = float(text)
    if not value > 0 or not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a positive number; got {text}")
    return value


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer; got {text}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer; got {text}")
    return value


def workers_arg(text: str) -> int:
    """A number of worker processes: a positive integer, at most 16 a core."""
    from ..validation import check_workers

    value = positive_int(text)
    try:
        check_workers(value)
    except SchellingError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return value


def int_like(text: str) -> int:
    """An integer, also written as 1e6."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer; got {text}") from None
    if not value.is_integer():
        raise argparse.ArgumentTypeError(f"must be an integer; got {text}")
    return int(value)


def seed_arg(text: str) -> int:
    """A seed: a non-negative integer."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a non-negative integer; got {text}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a non-negative integer; got {text}")
    return value
