"""Parameters declared once: name, type, default, range, unit, help and the equation each enters.

A model declares its parameters as :class:`Parameter` objects gathered in a
:class:`Parameters` set. Every interface is generated from that one declaration:

- the validation at construction (:meth:`Parameter.check`, :meth:`Parameters.check`), with
  messages a person can act on ("rho (the vacancy density) must lie strictly between 0 and 1;
  got rho=1.5");
- the command line (:meth:`Parameter.add_argument`, :meth:`Parameters.add_arguments`): the
  option's type, default and help text, with the range and the equation in the help;
- the sweep keys and their checks (:meth:`Parameters.check` on a task's point);
- the explorer's controls (:meth:`Parameter.to_json`), with their ranges and help.

Nothing else repeats a range or a default: change one here and every interface follows.
This module is core: it imports nothing from the models or above (and nothing heavy, so that
building a command line costs no numerical import).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from .errors import SchellingError


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


#: Default of a parameter that must be given.
REQUIRED: Any = _Required()


class Number(float):
    """Marker type of a parameter that may be an integer or a float (kept as given), e.g. the
    lattice's ``T``: a count for one preset, a share for another."""


_TYPE_NAMES = {int: "an integer (a whole number)", float: "a number", str: "a string",
               bool: "true or false", Number: "a number"}


def _plain(value: Any) -> Any:
    """A numpy scalar as the Python value it holds (anything else unchanged)."""
    item = getattr(value, "item", None)
    if item is not None and type(value).__module__ == "numpy" and getattr(value, "ndim", 1) == 0:
        return item()
    return value


@dataclass(frozen=True)
class Parameter:
    """One declared parameter.

    ``minimum``/``maximum`` bound the value (``open_minimum``/``open_maximum``: strictly);
    ``choices`` lists the allowed strings; ``default`` is :data:`REQUIRED`, ``None`` (optional:
    the caller decides) or a value. ``equation`` names where the parameter enters the paper's
    equations ("eq. (2)"). ``label`` is the short name shown by the explorer, ``flag`` the
    command-line option (default ``--`` + name, underscores as dashes), ``log`` and ``step``
    shape the explorer's slider. ``too_large`` is the message for a value above ``maximum``
    when the bound is a limit of the tool rather than of the model (``{value}`` is replaced).
    ``note`` adds a detail to the command-line help only.
    """

    name: str
    type: type = float
    default: Any = REQUIRED
    help: str = ""
    minimum: float | None = None
    maximum: float | None = None
    open_minimum: bool = False
    open_maximum: bool = False
    choices: tuple[str, ...] = ()
    unit: str = ""
    equation: str = ""
    label: str = ""
    flag: str | None = None
    log: bool = False
    step: float | None = None
    too_large: str | None = None
    note: str = ""

    # ---- validation -------------------------------------------------------------------
    def check(self, value: Any, *, strict: bool = False) -> Any:
        """``value`` converted to the declared type and checked against the declared range;
        a :class:`SchellingError` naming the parameter, its range and what was given.

        ``strict``: an integer parameter refuses a float even with a whole value (the Python
        API: ``WellMixed(K=9.0)`` is a mistake; the command line and sweep files write
        ``1e6``)."""
        value = _plain(value)
        if value is None and self.default is None:
            return None
        if self.choices:
            if value not in self.choices:
                raise SchellingError(f"{self.name} must be one of {', '.join(self.choices)}; "
                                     f"got {value!r}")
            return value
        value = self.coerce(value, strict=strict)
        if self.type in (int, float, Number):
            self._check_range(value)
        return value

    def coerce(self, value: Any, *, strict: bool = False) -> Any:
        """``value`` in the declared type, its range not checked (a sweep's canonical value:
        equal values give equal task identities); ``None`` kept where the default is."""
        value = _plain(value)
        if value is None and self.default is None:
            return None
        kind = self.type
        ok: bool
        if kind is bool:
            ok = isinstance(value, bool)
        elif kind is int:
            if isinstance(value, float) and value.is_integer() and not strict:
                value = int(value)
            ok = isinstance(value, int) and not isinstance(value, bool)
        elif kind is Number:
            ok = isinstance(value, int | float) and not isinstance(value, bool)
        elif kind is float:
            ok = isinstance(value, int | float) and not isinstance(value, bool)
            if ok:
                value = float(value)
        elif kind is str:
            ok = isinstance(value, str)
        else:  # a declared class: accept its instances
            ok = isinstance(value, kind)
        if not ok:
            raise SchellingError(f"{self.name} must be {_TYPE_NAMES.get(kind, kind)}; "
                                 f"got {self.name}={value!r}")
        return value

    def _check_range(self, value: float) -> None:
        lo, hi = self.minimum, self.maximum
        below = lo is not None and (value <= lo if self.open_minimum else value < lo)
        above = hi is not None and (value >= hi if self.open_maximum else value > hi)
        if not math.isfinite(value) and not (above or below):
            below = above = True
        if above and not below and self.too_large:
            raise SchellingError(self.too_large.format(value=value))
        if below or above:
            raise SchellingError(f"{self.describe()} must {self.range_text()}; "
                                 f"got {self.name}={value:g}")

    def describe(self) -> str:
        """The name, with its meaning when the help gives one in brackets' worth of words."""
        return f"{self.name} ({self.help})" if self.help and len(self.help) <= 40 \
            else self.name

    def range_text(self) -> str:
        """The declared range in words ("lie strictly between 0 and 1", "be at least 1")."""
        lo, hi = self.minimum, self.maximum
        if lo is not None and hi is not None:
            if self.open_minimum and self.open_maximum:
                return f"lie strictly between {lo:g} and {hi:g}"
            if not self.open_minimum and not self.open_maximum:
                return f"lie between {lo:g} and {hi:g}"
            return (f"lie in {'(' if self.open_minimum else '['}{lo:g}, {hi:g}"
                    f"{')' if self.open_maximum else ']'}")
        if lo is not None:
            return f"be {'greater than' if self.open_minimum else 'at least'} {lo:g}"
        if hi is not None:
            return f"be {'less than' if self.open_maximum else 'at most'} {hi:g}"
        return "be finite"

    # ---- the command line ---------------------------------------------------------------
    @property
    def option(self) -> str:
        """The command-line option: ``--rho``, ``--t-max``, ``--T-A``."""
        return self.flag or "--" + self.name.replace("_", "-")

    def help_text(self) -> str:
        """The help of the option: what it is, its range, unit, equation and default."""
        parts = [self.help] if self.help else []
        if self.note:
            parts.append(self.note)
        if self.type in (int, float, Number) and not self.choices and \
                (self.minimum is not None or self.maximum is not None):
            parts.append(f"must {self.range_text()}")
        if self.unit:
            parts.append(f"in {self.unit}")
        if self.equation:
            parts.append(f"enters {self.equation}")
        text = "; ".join(parts)
        if self.default is not REQUIRED and self.default is not None:
            text += f" (default {self.default})"
        return text.replace("%", "%%")

    def _argparse_type(self) -> Any:
        if self.type is bool or self.choices:
            return None
        base = self.type

        def convert(text: str) -> Any:
            number: Any
            try:
                number = int(text) if base in (int, Number) else base(text)
            except ValueError:
                try:  # 1e6 for an integer; 0.5 for a number
                    number = float(text) if base in (int, Number) else None
                except ValueError:
                    number = None
                if number is None:
                    raise argparse.ArgumentTypeError(
                        f"must be {_TYPE_NAMES.get(base, base)}; got {text}") from None
            if base is int and isinstance(number, float):
                if not (math.isfinite(number) and number.is_integer()):
                    raise argparse.ArgumentTypeError(f"must be a whole number; got {text}")
                if abs(number) > 2**53:  # beyond it a float does not hold every integer
                    raise argparse.ArgumentTypeError(
                        f"written as a float, a whole number must be at most 2**53 in size "
                        f"(write the digits); got {text}")
                number = int(number)
            try:
                return self.check(number)
            except SchellingError as err:
                raise argparse.ArgumentTypeError(str(err)) from None

        convert.__name__ = self.name
        return convert

    def add_argument(self, parser: Any, *, default: Any = dataclasses.MISSING,
                     required: bool | None = None, help: str | None = None) -> argparse.Action:
        """Add this parameter's option to an argparse parser (or group).

        ``default`` and ``required`` override the declaration for one command (e.g. a
        command that needs a value the model leaves optional)."""
        value = self.default if default is dataclasses.MISSING else default
        needed = (value is REQUIRED) if required is None else required
        shown = self if value is self.default else self.replace(default=value)
        kwargs: dict[str, Any] = {"dest": self.name, "help": help or shown.help_text()}
        if self.type is bool:
            return parser.add_argument(self.option, action=argparse.BooleanOptionalAction,
                                       default=None if value is REQUIRED else value, **kwargs)
        kwargs["type"] = self._argparse_type()
        if self.choices:
            kwargs["choices"] = self.choices  # the declared tuple itself, not a copy
        if needed:
            kwargs["required"] = True
        else:
            kwargs["default"] = None if value is REQUIRED else value
        kwargs["metavar"] = self.name.upper() if not self.choices else None
        if kwargs["metavar"] is None:
            del kwargs["metavar"]
        return parser.add_argument(self.option, **kwargs)

    # ---- the explorer --------------------------------------------------------------------
    def to_json(self) -> dict[str, Any]:
        """The declaration as plain data (the explorer's controls are built from it)."""
        out: dict[str, Any] = {"name": self.name, "label": self.label or self.name,
                               "type": self.type.__name__, "help": self.help,
                               "unit": self.unit, "equation": self.equation, "log": self.log}
        if self.default is not REQUIRED:
            out["default"] = self.default
        for key in ("minimum", "maximum", "step"):
            if getattr(self, key) is not None:
                out[key] = getattr(self, key)
        if self.choices:
            out["choices"] = list(self.choices)
        return out

    def replace(self, **changes: Any) -> Parameter:
        """A copy with some fields changed (e.g. a tighter maximum for one interface)."""
        return dataclasses.replace(self, **changes)


class Parameters:
    """A model's declared parameters, in order, looked up by name."""

    def __init__(self, *params: Parameter) -> None:
        names = [p.name for p in params]
        duplicated = sorted({n for n in names if names.count(n) > 1})
        if duplicated:
            raise ValueError(f"parameters declared twice: {', '.join(duplicated)}")
        self._params: dict[str, Parameter] = {p.name: p for p in params}

    def __getitem__(self, name: str) -> Parameter:
        return self._params[name]

    def __contains__(self, name: object) -> bool:
        return name in self._params

    def __iter__(self) -> Iterator[Parameter]:
        return iter(self._params.values())

    def __len__(self) -> int:
        return len(self._params)

    def __repr__(self) -> str:
        return f"Parameters({', '.join(self._params)})"

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._params)

    def items(self) -> Iterable[tuple[str, Parameter]]:
        """``(name, declaration)`` pairs, in order (the set read as a mapping)."""
        return self._params.items()

    def without(self, *names: str) -> Parameters:
        """The set less the named parameters."""
        return Parameters(*(p for p in self if p.name not in names))

    def select(self, *names: str) -> Parameters:
        """The named parameters only, in the order given."""
        return Parameters(*(self._params[n] for n in names))

    def __add__(self, other: Parameters | Iterable[Parameter]) -> Parameters:
        return Parameters(*self, *other)

    def replace(self, name: str, **changes: Any) -> Parameters:
        """The set with one parameter's declaration changed."""
        return Parameters(*(p.replace(**changes) if p.name == name else p for p in self))

    def defaults(self) -> dict[str, Any]:
        """Every parameter that has a default, with it."""
        return {p.name: p.default for p in self if p.default is not REQUIRED}

    def check(self, values: Mapping[str, Any], *, partial: bool = False,
              what: str = "", strict: bool = False) -> dict[str, Any]:
        """Every value checked; defaults filled in; unknown names and missing required ones
        refused (``partial``: missing ones are left out instead)."""
        unknown = sorted(set(values) - set(self._params))
        if unknown:
            where = f" for {what}" if what else ""
            raise SchellingError(f"unknown parameter(s){where}: {', '.join(map(str, unknown))}"
                                 f" (known: {', '.join(self._params)})")
        out: dict[str, Any] = {}
        for p in self:
            if p.name in values:
                out[p.name] = p.check(values[p.name], strict=strict)
            elif p.default is not REQUIRED:
                if not partial:
                    out[p.name] = p.default
            elif not partial:
                raise SchellingError(f"{p.name} must be given ({p.help})" if p.help
                                     else f"{p.name} must be given")
        return out

    def add_arguments(self, parser: Any, *names: str, **overrides: Mapping[str, Any]) -> None:
        """Add the options of the named parameters (all when none are named) to a parser;
        ``overrides[name]`` holds keyword overrides for :meth:`Parameter.add_argument`."""
        for p in (self.select(*names) if names else self):
            p.add_argument(parser, **dict(overrides.get(p.name, {})))

    def values_from(self, args: argparse.Namespace, *names: str) -> dict[str, Any]:
        """The parsed values of the named parameters (all when none are named)."""
        chosen = names or self.names
        return {n: getattr(args, n) for n in chosen if hasattr(args, n)}

    def to_json(self) -> list[dict[str, Any]]:
        return [p.to_json() for p in self]


# ---- parameters every stochastic run shares ---------------------------------------------
#: The seed, the number of replicates and the first replicate's number (replicate ``i`` draws
#: from its own stream of the seed, so it can be rerun alone).
RUN = Parameters(
    Parameter("seed", int, None, minimum=0, label="seed",
              help="random seed (default: fresh, and reported)"),
    Parameter("replicates", int, 1, minimum=1, help="number of replicates"),
    Parameter("first_replicate", int, 0, minimum=0,
              help="index of the first replicate, to rerun replicate i alone"),
)

#: The vacancy density, a parameter of every model's city.
RHO = Parameter("rho", float, REQUIRED, "the vacancy density", minimum=0.0, maximum=1.0,
                open_minimum=True, open_maximum=True, label="rho (vacancy density)")
