"""The explorer's controls as data: every parameter of every model, its range and its help.

The server sends :func:`schema_json` to the page, which builds its controls from it, and
checks every setup request with :meth:`ModelSchema.validate` before a model sees it (the
models then check what only they know, e.g. T against the number of neighbours). A new rule
option is one more :class:`Param` here: the page needs no change.

Each control is generated from its parameter's declaration (:func:`control`: the models'
``params`` modules): its type, choices, default, range and help, narrowed by what is the
explorer's own (a slider's ends, the caps L <= 1000 and N <= 20000, labels). Change a range or
a default in a declaration and the controls follow (:func:`build_schemas`). The colours are
those of :mod:`schelling.colours`, sent with every model's schema.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

from .. import colours as _colours
from .. import rule_options as _rule_options
from ..errors import SchellingError
from ..lattice import params as _lattice_params
from ..params import REQUIRED, Parameter
from ..ring import params as _ring_params
from ..wellmixed import params as _wellmixed_params

Kind = Literal["int", "float", "choice", "seed"]

#: the largest lattice side the explorer runs (a million sites)
L_MAX = 1000
#: the largest seed a page may ask for (JavaScript integers are exact below 2**53)
SEED_MAX = 2**53 - 1


@dataclass(frozen=True)
class Param:
    """One control. ``when`` shows it (and uses it) only while another parameter takes one of
    the given values, e.g. ``{"rule": ("twin",)}``. ``cap`` is the message given for a value
    above ``maximum`` (for limits of the explorer rather than of the model)."""

    name: str
    label: str
    kind: Kind
    default: Any
    minimum: float | None = None
    maximum: float | None = None
    step: float | None = None
    choices: tuple[tuple[str, str], ...] = ()
    choice_help: Mapping[str, str] = field(default_factory=dict)
    log: bool = False
    help: str = ""
    when: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    cap: str | None = None

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"name": self.name, "label": self.label, "kind": self.kind,
                               "default": self.default, "help": self.help, "log": self.log}
        for key in ("minimum", "maximum", "step"):
            if getattr(self, key) is not None:
                out[key] = getattr(self, key)
        if self.choices:
            out["choices"] = [{"value": v, "label": lab, "help": self.choice_help.get(v, "")}
                              for v, lab in self.choices]
        if self.when:
            out["when"] = {k: list(v) for k, v in self.when.items()}
        return out

    def applies(self, values: Mapping[str, Any]) -> bool:
        return all(values.get(k) in v for k, v in self.when.items())

    def parse(self, value: Any) -> Any:
        """The value, checked and converted; a :class:`SchellingError` naming the control."""
        name = self.label
        if self.kind == "choice":
            allowed = [v for v, _ in self.choices]
            if value not in allowed:
                raise SchellingError(f"{name} must be one of {', '.join(allowed)}; got {value!r}")
            return value
        if self.kind == "seed":
            if value is None or value == "":
                return None  # draw a fresh seed
            if isinstance(value, str) and value.strip().isdigit():
                value = int(value.strip())
            if isinstance(value, bool) or not isinstance(value, int) or not \
                    0 <= value <= SEED_MAX:
                raise SchellingError(f"the seed must be a whole number from 0 to {SEED_MAX} "
                                     f"(or empty for a new one); got {value!r}")
            return value
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise SchellingError(f"{name} must be a number; got {value!r}")
        if not math.isfinite(value):
            raise SchellingError(f"{name} must be a finite number; got {value!r}")
        if self.kind == "int":
            if float(value) != round(value):
                raise SchellingError(f"{name} must be a whole number; got {value!r}")
            value = round(value)
        else:
            value = float(value)
        if self.minimum is not None and value < self.minimum:
            raise SchellingError(f"{name} must be at least {self.minimum:g}; got {value:g}")
        if self.maximum is not None and value > self.maximum:
            raise SchellingError(self.cap.format(value=value) if self.cap else
                                 f"{name} must be at most {self.maximum:g}; got {value:g}")
        return value


@dataclass(frozen=True)
class Curve:
    """One line of a plot: a simulated series or a theory curve (``dash`` draws it dashed)."""

    key: str
    label: str
    colour: str
    dash: bool = False

    def to_json(self) -> dict[str, Any]:
        return {"key": self.key, "label": self.label, "colour": self.colour, "dash": self.dash}


@dataclass(frozen=True)
class Plot:
    """A live plot against t: simulated ``series`` and ``theory`` curves on the same axes."""

    id: str
    title: str
    ylabel: str
    series: tuple[Curve, ...]
    theory: tuple[Curve, ...] = ()
    logy: bool = False
    ymin: float | None = 0.0
    ymax: float | None = None
    height: int = 180

    def to_json(self) -> dict[str, Any]:
        return {"id": self.id, "title": self.title, "ylabel": self.ylabel,
                "series": [c.to_json() for c in self.series],
                "theory": [c.to_json() for c in self.theory],
                "logy": self.logy, "ymin": self.ymin, "ymax": self.ymax,
                "height": self.height}


@dataclass(frozen=True)
class ModelSchema:
    """A model's controls, presets, plots and time unit."""

    name: str
    title: str
    params: tuple[Param, ...]
    plots: tuple[Plot, ...]
    time_unit: str
    speeds: tuple[float, ...]
    default_speed: float
    presets: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    legend: tuple[tuple[str, str], ...] = ()

    def param(self, name: str) -> Param:
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)

    def defaults(self) -> dict[str, Any]:
        return {p.name: p.default for p in self.params}

    def validate(self, raw: Any) -> dict[str, Any]:
        """Every parameter of a setup request, checked; defaults for the missing ones.

        Parameters that do not apply (``when``) are dropped from the result, unknown ones are
        an error (a typo must not pass unnoticed).
        """
        if not isinstance(raw, Mapping):
            raise SchellingError("params must be an object of parameter values")
        known = {p.name for p in self.params}
        unknown = sorted(set(raw) - known)
        if unknown:
            raise SchellingError(f"unknown parameter(s) for the {self.title}: "
                                 f"{', '.join(map(str, unknown))}")
        values: dict[str, Any] = {}
        for p in self.params:  # choices first: they decide which others apply
            if p.kind == "choice":
                values[p.name] = p.parse(raw.get(p.name, p.default))
        for p in self.params:
            if p.kind != "choice" and p.applies(values):
                values[p.name] = p.parse(raw.get(p.name, p.default))
        return {p.name: values[p.name] for p in self.params if p.name in values
                and p.applies(values)}

    def to_json(self) -> dict[str, Any]:
        return {"name": self.name, "title": self.title,
                "params": [p.to_json() for p in self.params],
                "plots": [p.to_json() for p in self.plots],
                "time_unit": self.time_unit, "speeds": list(self.speeds),
                "default_speed": self.default_speed,
                "presets": {k: dict(v) for k, v in self.presets.items()},
                "legend": [{"colour": c, "label": lab} for c, lab in self.legend],
                "colours": _colours.to_json()}


_UNSET: Any = object()


def _narrower(declared: float | None, own: float | None, pick: Any) -> float | None:
    if declared is None or own is None:
        return own if declared is None else declared
    return pick(declared, own)


def control(decl: Parameter, *, name: str | None = None, label: str | None = None,
            kind: Kind | None = None, default: Any = _UNSET, minimum: float | None = None,
            maximum: float | None = None, step: float | None = None,
            choices: Mapping[str, str] | None = None,
            choice_help: Mapping[str, str] | None = None, log: bool | None = None,
            help: str | None = None, when: Mapping[str, tuple[str, ...]] | None = None,
            cap: str | None = None) -> Param:
    """The control of a declared parameter: the declaration's type, choices, default, range
    and help; ``minimum`` / ``maximum`` narrow the declared range to a slider's ends (never
    widen it: the narrower bound wins), the other keywords are the explorer's own.

    ``choices`` labels the declared choices (its keys must be exactly those, in the order
    shown)."""
    if decl.choices:
        labels = dict(choices) if choices is not None else {c: c for c in decl.choices}
        if set(labels) != set(decl.choices):
            raise ValueError(f"{decl.name}: the explorer labels {sorted(labels)}, the "
                             f"declaration allows {sorted(decl.choices)}")
        pairs = tuple(labels.items())
        chosen: Kind = "choice"
    else:
        pairs = ()
        chosen = kind or ("int" if decl.type is int else "float")
    value = decl.default if default is _UNSET else default
    if value is REQUIRED or value is None:
        raise ValueError(f"{decl.name}: the explorer needs a default")
    lo, hi = (None, None) if pairs else (_narrower(decl.minimum, minimum, max),
                                         _narrower(decl.maximum, maximum, min))
    if chosen == "float":
        lo, hi = (None if v is None else float(v) for v in (lo, hi))
    return Param(name or decl.name, label or decl.label or decl.name, chosen, value,
                 minimum=lo, maximum=hi,
                 step=step, choices=pairs, choice_help=dict(choice_help or {}),
                 log=decl.log if log is None else log,
                 help=decl.help if help is None else help, when=dict(when or {}), cap=cap)


# ---- the colours (the package's own: schelling.colours) --------------------------------
VACANT, COLOUR_A, COLOUR_B = _colours.VACANT, _colours.A, _colours.B
UNHAPPY_A, UNHAPPY_B = _colours.UNHAPPY_A, _colours.UNHAPPY_B
THEORY = _colours.THEORY
SERIES = (_colours.A, "#1f618d", "#7d3c98", "#117a65")  # the first: as the A agents

_SEED_HELP = ("the run is a function of the seed and the parameters: the same seed gives the "
              "same run here, in Python and on the command line")


def _seed() -> Param:
    return Param("seed", "seed", "seed", 1, help=_SEED_HELP)

# ---- lattice ----------------------------------------------------------------------------
def _lattice_controls() -> tuple[Param, ...]:
    P = _lattice_params.PARAMS
    return (
        control(P["rule"],
                choices={"twin": "twin of Model A (Rogers & McKane)",
                         "gauvin": "Gauvin, Vannimenus & Nadal (2009)",
                         "classic": "classic (NetLogo, Mesa)"},
                choice_help={
                    "twin": "a random agent tries a random vacancy and moves there if fewer "
                            "than T of the neighbours there are of the other type (Model A's "
                            "rule on the lattice)",
                    "gauvin": "a random agent tries a random vacancy and moves there if the "
                              "unlike share of its neighbours there is at most T",
                    "classic": "sweep by sweep, every unhappy agent (like share below the "
                               "wanted share) moves to a random vacancy"}, help=""),
        control(P["T"], label="T (unlike neighbours)", kind="int",
                default=_lattice_params.DEFAULT_T["twin"], minimum=1, maximum=24, step=1,
                when={"rule": ("twin",)},
                help="moves only into a site with fewer than T neighbours of the other type"),
        control(P["T"], name="T_share", label="T (tolerated unlike share)", kind="float",
                default=_lattice_params.DEFAULT_T["gauvin"], minimum=0.0, maximum=1.0,
                step=0.01, when={"rule": ("gauvin",)},
                help="moves only where the unlike share of its occupied neighbours is at "
                     "most T"),
        control(P["wanted_share"], default=_lattice_params.DEFAULT_WANTED_SHARE, step=0.01,
                when={"rule": ("classic",)},
                help="an agent is happy when at least this share of its occupied neighbours "
                     "is of its own type (NetLogo's %-similar-wanted / 100)"),
        control(P["rho"], default=0.2, minimum=0.01, maximum=0.95, step=0.01,
                help="fraction of sites left empty; each type gets half the agents"),
        control(P["L"], default=100, minimum=20, maximum=L_MAX, step=10,
                cap=f"L is capped at {L_MAX} in the explorer (a million sites); got "
                    "L={value:g}. Run larger cities with `schelling simulate lattice`.",
                help=f"the city is L x L sites, 20 to {L_MAX}"),
        control(P["boundary"], choices={"periodic": "periodic (a torus)",
                                        "free": "free (walls)"}, help=""),
        control(P["neighbourhood"], choices={"moore": "Moore (8 around)",
                                             "von_neumann": "von Neumann (4 around)"}, help=""),
        control(P["radius"], maximum=3, step=1),
        _seed(),
    )


def _lattice() -> ModelSchema:
    return ModelSchema(
        name="lattice",
        title="lattice model",
        params=_lattice_controls(),
        plots=(
            Plot("x", "interface density x(t)", "x",
                 (Curve("x", "simulation", SERIES[0]),),
                 (Curve("x_mf", "Model A mean field, eq. (2)", THEORY, dash=True),), ymax=0.6),
            Plot("s", "segregation coefficient s(t)", "s",
                 (Curve("s", "simulation", SERIES[1]),), ymax=1.0),
            Plot("unhappy", "fraction unhappy", "unhappy",
                 (Curve("unhappy", "simulation", SERIES[2]),)),
            Plot("accepted", "fraction of attempts accepted", "accepted",
                 (Curve("accepted", "simulation", SERIES[3]),)),
        ),
        time_unit="L\u00b2 attempted moves (classic: sweeps)",
        speeds=(0.01, 0.03, 0.1, 0.3, 1, 3, 10, 30, 100, 0),
        default_speed=10,
        presets={
            "twin": {"rule": "twin", "T": 3, "rho": 0.2, "neighbourhood": "moore", "radius": 1},
            "gauvin": {"rule": "gauvin", "T_share": 0.5, "rho": 0.1, "neighbourhood": "moore",
                       "radius": 1},
            "classic": {"rule": "classic", "wanted_share": 0.3, "rho": 0.05,
                        "neighbourhood": "moore", "radius": 1},
        },
        legend=((COLOUR_A, "A agent"), (COLOUR_B, "B agent"), (VACANT, "vacancy"),
                (UNHAPPY_A, "unhappy A"), (UNHAPPY_B, "unhappy B")),
    )


# ---- Model A ----------------------------------------------------------------------------
#: The largest city the explorer runs.
N_MAX = 20000


def _wellmixed() -> ModelSchema:
    P = _wellmixed_params.PARAMS
    T = _rule_options.RULE_OPTIONS["T"]
    return ModelSchema(
        name="wellmixed",
        title="Model A (well-mixed patches)",
        params=(
            control(P["K"], maximum=36, step=1, help=""),
            control(T, label="T (threshold)", default=_rule_options.DEFAULT_T, minimum=1,
                    maximum=36, step=1,
                    help="an agent moves into a patch only if it holds fewer than T agents of "
                         "the other type"),
            control(P["N"], minimum=10, maximum=N_MAX, step=10, help="",
                    cap=f"N is capped at {N_MAX} patches in the explorer; got N={{value:g}}. "
                        "Run larger cities with `schelling simulate wellmixed`."),
            control(P["rho"], default=0.08, minimum=0.01, maximum=0.95, step=0.001,
                    help="rho_c = 0.0796 for K = 9, T = 3: just above it a city unjams at a "
                         "random time"),
            _seed(),
        ),
        plots=(
            Plot("x", "interface density x(t)", "x", (Curve("x", "simulation", SERIES[0]),),
                 (Curve("x_mf", "mean field, eq. (2)", THEORY, dash=True),), ymax=0.6),
            Plot("W", "acceptable vacancies W_A + W_B", "W",
                 (Curve("W", "simulation", SERIES[1]),),
                 (Curve("W_mf", "mean field, eq. (2)", THEORY, dash=True),)),
            Plot("accepted", "fraction of attempts accepted", "accepted",
                 (Curve("accepted", "simulation", SERIES[3]),)),
        ),
        time_unit="N steps",
        speeds=(0.1, 0.3, 1, 3, 10, 30, 100, 300, 1000, 0),
        default_speed=100,
        legend=((COLOUR_A, "A agent"), (COLOUR_B, "B agent"), (VACANT, "vacancy")),
    )


# ---- Model B ----------------------------------------------------------------------------
def _ring() -> ModelSchema:
    P = _ring_params.PARAMS
    return ModelSchema(
        name="ring",
        title="Model B (ring of patches)",
        params=(
            control(P["N"], maximum=200, step=1, help=""),
            control(P["K"], default=1_000_000, minimum=100, maximum=10_000_000, log=True,
                    help=""),
            control(P["rho"], default=0.1, minimum=0.01, maximum=0.95, step=0.01, help=""),
            control(P["tau"], default=0.45, minimum=0.01, maximum=0.99, step=0.01, help=""),
            control(P["kappa"], default=0.1, minimum=0.001, maximum=1.0, step=0.001, help=""),
            control(P["init"], name="start", label="start", default="random",
                    choices={"random": "random city (the paper's Fig. 4)",
                             "alternating": "alternating perturbation (eq. 6)"}, help=""),
            control(P["epsilon"], minimum=1e-6, maximum=0.1, when={"start": ("alternating",)},
                    log=True, help=""),
            control(P["t_max"], minimum=0.1, maximum=200.0, step=0.1,
                    help="the run is computed to t_max at set-up, then played"),
            _seed(),
        ),
        plots=(
            Plot("zeta", "<|zeta|>(t) = mean |alpha - beta|", "<|zeta|>",
                 (Curve("zeta", "simulation", SERIES[0]),),
                 (Curve("zeta_lin", "linear theory, eq. (6)", THEORY, dash=True),
                  Curve("zeta_mf", "mean field, eq. (5)", "#7f8c8d")),
                 logy=True, ymin=None, height=320),
        ),
        time_unit="N K steps",
        speeds=(0.1, 0.3, 1, 3, 10, 0),
        default_speed=1,
        legend=((COLOUR_A, "alpha (A)"), (COLOUR_B, "beta (B)"),
                (_colours.RING_VACANT, "gamma (vacant)"), (THEORY, "mean field, eq. (5)")),
    )


def build_schemas() -> dict[str, ModelSchema]:
    """Every model's controls, generated from the declarations as they are now."""
    return {s.name: s for s in (_lattice(), _wellmixed(), _ring())}


SCHEMAS: dict[str, ModelSchema] = build_schemas()
LATTICE, WELLMIXED, RING = SCHEMAS["lattice"], SCHEMAS["wellmixed"], SCHEMAS["ring"]
MODELS: tuple[str, ...] = tuple(SCHEMAS)


def schema_json() -> dict[str, Any]:
    """What the page gets on connecting: every model's controls."""
    return {name: s.to_json() for name, s in SCHEMAS.items()}
