"""One declaration per parameter: the command line, the sweep checks and the explorer's
controls all follow a changed range or default, and the shared constants (the engines' names,
the jamming threshold) have one definition that the interfaces use, not copies."""

from __future__ import annotations

import argparse
import ast
import re
from pathlib import Path

import pytest

from schelling import rule_options
from schelling.cli import build_parser, main
from schelling.errors import SchellingError
from schelling.explore import schema
from schelling.studies import register_kinds
from schelling.sweep import get_kind
from schelling.sweep.spec import SweepSpec
from schelling.wellmixed import params as wellmixed_params

register_kinds()  # the study kinds (wellmixed.unjamming) are declared from the models too

SRC = Path(__file__).resolve().parents[1] / "src" / "schelling"


def _subparser(*path: str) -> argparse.ArgumentParser:
    parser = build_parser().top
    for name in path:
        action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        parser = action.choices[name]
    return parser


def _option(parser: argparse.ArgumentParser, flag: str) -> argparse.Action:
    return next(a for a in parser._actions if flag in a.option_strings)


def _help(*path: str) -> str:
    return " ".join(_subparser(*path).format_help().split())


def _sweep(**fixed) -> SweepSpec:
    return SweepSpec.from_dict({"sweep": {"kind": "wellmixed.meanfield"}, "fixed": fixed})


# ---- a changed declaration shows in every interface ----------------------------------------
def test_as_declared_K_is_at_least_2_and_the_explorer_caps_it_at_36():
    # the baseline the changes below move away from (so those tests can fail)
    assert "--K K residences per patch; must be at least 2" in _help("meanfield")
    assert _sweep(K=30, rho=0.1).fixed["K"] == 30
    assert schema.build_schemas()["wellmixed"].param("K").maximum == 36


def test_a_changed_range_shows_in_the_cli_the_sweep_and_the_explorer(monkeypatch, capsys):
    narrowed = wellmixed_params.PARAMS.replace("K", maximum=20)
    monkeypatch.setattr(wellmixed_params, "PARAMS", narrowed)
    # the command line: its help, and its check
    for command in (("meanfield",), ("jamming",), ("simulate", "wellmixed")):
        assert "must lie between 2 and 20" in _help(*command), command
    assert main(["meanfield", "--K", "30", "--rho", "0.1"]) == 2
    assert "K (residences per patch) must lie between 2 and 20; got K=30" in \
        capsys.readouterr().err
    # the sweep: its declared parameters and the check of every point
    for kind in ("wellmixed.meanfield", "wellmixed.simulate", "wellmixed.unjamming"):
        assert get_kind(kind).params["K"].maximum == 20
    with pytest.raises(SchellingError, match="must lie between 2 and 20; got K=30"):
        _sweep(K=30, rho=0.1)
    assert _sweep(K=12, rho=0.1).fixed["K"] == 12
    # the model itself, at construction
    from schelling.wellmixed import WellMixed

    assert WellMixed(K=12, T=3).K == 12
    with pytest.raises(SchellingError, match="must lie between 2 and 20; got K=30"):
        WellMixed(K=30, T=3)
    # the explorer: the declared bound is narrower than its own slider end (36)
    K = schema.build_schemas()["wellmixed"].param("K")
    assert K.maximum == 20
    with pytest.raises(SchellingError, match="at most 20"):
        K.parse(30)


def test_a_changed_default_shows_in_the_cli_the_sweep_and_the_explorer(monkeypatch):
    monkeypatch.setattr(wellmixed_params, "PARAMS",
                        wellmixed_params.PARAMS.replace("K", default=7))
    parser = _subparser("meanfield")
    assert parser.parse_args(["--rho", "0.1"]).K == 7
    assert "(default 7)" in _help("meanfield")
    kind = get_kind("wellmixed.meanfield")
    assert kind.resolve({"rho": 0.1})["K"] == 7
    assert schema.build_schemas()["wellmixed"].param("K").default == 7


def test_a_changed_simulation_range_shows_in_simulate_and_its_command(monkeypatch, capsys):
    from schelling.wellmixed import WellMixed

    narrowed = wellmixed_params.PARAMS.replace("jam_threshold", maximum=0.5)
    monkeypatch.setattr(wellmixed_params, "PARAMS", narrowed)
    model = WellMixed(9, 3)
    with pytest.raises(SchellingError, match=r"must lie in \(0, 0.5\]; got jam_threshold=0.6"):
        model.simulate(N=20, rho=0.2, t_max=1, seed=1, jam_threshold=0.6)
    assert model.simulate(N=20, rho=0.2, t_max=1, seed=1, jam_threshold=0.4).jam_threshold == 0.4
    argv = ["simulate", "wellmixed", "--N", "20", "--rho", "0.2", "--t-max", "1",
            "--jam-threshold", "0.6"]
    assert main(argv) == 2 and "(0, 0.5]" in capsys.readouterr().err


def test_a_changed_rule_option_shows_everywhere(monkeypatch):
    narrowed = rule_options.RULE_OPTIONS.replace("phi", minimum=0.2, open_minimum=False)
    monkeypatch.setattr(rule_options, "RULE_OPTIONS", narrowed)
    assert "must lie in [0.2, 1)" in _help("simulate", "lattice")
    with pytest.raises(SchellingError, match=r"must lie in \[0.2, 1\); got phi=0.1"):
        _sweep(rho=0.1, phi=0.1)
    assert _sweep(rho=0.1, phi=0.3).fixed["phi"] == 0.3


# ---- the shared constants --------------------------------------------------------------------
def test_the_engine_choices_are_the_engines_list_itself():
    from schelling.wellmixed import stochastic

    engine = _option(_subparser("simulate", "wellmixed"), "--engine")
    assert engine.choices is wellmixed_params.ENGINES
    assert stochastic.ENGINES is wellmixed_params.ENGINES
    assert wellmixed_params.PARAMS["engine"].choices is wellmixed_params.ENGINES
    # a copy, the plausible mistake, is equal but not the same list: the check tells them apart
    copy = ["auto", "rejection-free", "pairs", "micro"]
    assert tuple(copy) == wellmixed_params.ENGINES and copy is not wellmixed_params.ENGINES


def test_the_method_choices_are_the_integrators_list_itself():
    method = _option(_subparser("jamming"), "--method")
    assert method.choices is wellmixed_params.METHODS


#: A name a 0.25 is bound to that says it is the jamming threshold.
JAM_NAME = re.compile(r"jam|transition_level|^-*lower$", re.IGNORECASE)


def _bound_name(node: ast.AST, parents: dict[ast.AST, ast.AST]) -> str | None:
    """The name a constant is bound to: an assignment's target, a keyword's name (for
    ``default=`` of a call, the option's ``dest`` or first string), a dict key, a function
    argument's name, or a declaration's name (``Parameter("name", ...)``)."""
    parent = parents.get(node)
    if isinstance(parent, ast.Assign) and isinstance(parent.targets[0], ast.Name):
        return parent.targets[0].id
    if isinstance(parent, ast.AnnAssign) and isinstance(parent.target, ast.Name):
        return parent.target.id
    if isinstance(parent, ast.keyword):
        call = parents.get(parent)
        if parent.arg == "default" and isinstance(call, ast.Call):
            dest = [k.value for k in call.keywords if k.arg == "dest"]
            strings = [a for a in call.args if isinstance(a, ast.Constant)
                       and isinstance(a.value, str)]
            for named in (*dest, *strings):
                if isinstance(named, ast.Constant):
                    return str(named.value)
        return parent.arg
    if isinstance(parent, ast.Dict):
        for key, value in zip(parent.keys, parent.values):
            if value is node and isinstance(key, ast.Constant):
                return str(key.value)
    if isinstance(parent, ast.Call):  # Param(float, 0.25) as a dict value; Parameter("x", ...)
        first = parent.args[0] if parent.args else None
        if isinstance(first, ast.Constant) and isinstance(first.value, str):
            return first.value
        return _bound_name(parent, parents)
    if isinstance(parent, ast.arguments):
        defaults = parent.defaults
        names = parent.args[len(parent.args) - len(defaults):]
        for arg, default in (*zip(names, defaults), *zip(parent.kwonlyargs, parent.kw_defaults)):
            if default is node:
                return arg.arg
    return None


def jam_threshold_literals(source: str) -> list[tuple[int, str]]:
    """(line, name) of every literal 0.25 the code binds to a jamming-threshold name."""
    tree = ast.parse(source)
    parents = {child: node for node in ast.walk(tree) for child in ast.iter_child_nodes(node)}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and type(node.value) is float and node.value == 0.25:
            name = _bound_name(node, parents)
            if name and JAM_NAME.search(name):
                found.append((node.lineno, name))
    return found


@pytest.mark.parametrize("planted", [
    'p.add_argument("--jam-threshold", dest="jam_threshold", type=float, default=0.25)\n',
    'p.add_argument("--lower", type=float, default=0.25, help="a city unjams below this")\n',
    'KIND = {"record_every": Param(float, None), "jam_threshold": Param(float, 0.25)}\n',
    "class C:\n    lower: float = 0.25\n",
    "def simulate(model, *, jam_threshold: float = 0.25): ...\n",
    "UNJAMMED_LEVEL = 0.25\n",
])
def test_the_literal_check_finds_a_second_definition(planted):
    # the copies this package once had, each found by the check below
    assert len(jam_threshold_literals(planted)) == 1


def test_the_literal_check_leaves_other_quarters_alone():
    others = ('WINDOW = 0.25\nregime = {"x_segregated": Param(float, 0.25)}\n'
              'marks = [t * f for f in (0.1, 0.25, 0.5)]\nMIXED_X = 0.25\n')
    assert jam_threshold_literals(others) == []


def test_the_jamming_threshold_is_written_once():
    found = {(str(path.relative_to(SRC)), line, name)
             for path in SRC.rglob("*.py")
             for line, name in jam_threshold_literals(path.read_text())}
    assert [(f, n) for f, _, n in found] == [("wellmixed/params.py", "JAM_THRESHOLD")]
    # and every interface takes it from there
    jam = _option(_subparser("simulate", "wellmixed"), "--jam-threshold")
    lower = _option(_subparser("unjamming"), "--lower")
    assert jam.default is lower.default is wellmixed_params.JAM_THRESHOLD
    assert get_kind("wellmixed.simulate").params["jam_threshold"].default == 0.25


# ---- the colours ------------------------------------------------------------------------------
def test_the_agents_colours_are_defined_once():
    from schelling import colours
    from schelling.figures import _style
    from schelling.lattice import plotting

    assert plotting.COLOURS[1:] == (colours.A, colours.B)
    assert (_style.A_COLOUR, _style.B_COLOUR) == (colours.A, colours.B)
    for model in schema.schema_json().values():  # what the page colours and styles itself with
        assert model["colours"] == colours.to_json()
    # nowhere else is either colour written: not in Python, not in the page's script or style
    written = [(str(path.relative_to(SRC)), hexcode)
               for path in SRC.rglob("*") if path.suffix in (".py", ".js", ".css", ".html")
               for hexcode in (colours.A, colours.B)
               if hexcode.lower() in path.read_text().lower()]
    assert written == [("colours.py", colours.A), ("colours.py", colours.B)]
