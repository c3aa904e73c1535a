"""The parameter declarations: one declaration drives validation and the command line."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from schelling.errors import SchellingError
from schelling.params import REQUIRED, Parameter, Parameters

RHO = Parameter("rho", float, REQUIRED, "the vacancy density", minimum=0.0, maximum=1.0,
                open_minimum=True, open_maximum=True, equation="eq. (2)")
K = Parameter("K", int, 9, "residences per patch", minimum=2)
ENGINE = Parameter("engine", str, "auto", "the engine", choices=("auto", "micro"))
PUSH = Parameter("push", bool, False, "only unhappy agents leave")


def test_open_bounds_exclude_the_end_points():
    assert RHO.check(0.5) == 0.5
    for bad in (0.0, 1.0, -0.1, float("nan"), float("inf")):
        with pytest.raises(SchellingError, match=r"rho \(the vacancy density\) must lie "
                                                 r"strictly between 0 and 1"):
            RHO.check(bad)


def test_a_closed_bound_would_let_the_end_point_through():
    closed = RHO.replace(open_minimum=False)  # the plausible mistake: <= for <
    assert closed.check(0.0) == 0.0
    with pytest.raises(SchellingError):
        RHO.check(0.0)


def test_types_are_coerced_and_refused():
    assert K.check(9.0) == 9 and isinstance(K.check(np.int64(9)), int)
    assert isinstance(RHO.check(np.float32(0.25)), float)
    with pytest.raises(SchellingError, match="whole number"):
        K.check(9.5)
    with pytest.raises(SchellingError, match="whole number"):
        K.check(True)
    with pytest.raises(SchellingError, match="one of auto, micro"):
        ENGINE.check("fast")
    with pytest.raises(SchellingError, match="true or false"):
        PUSH.check(1)


def test_the_set_fills_defaults_and_refuses_unknown_and_missing():
    params = Parameters(K, RHO, ENGINE)
    assert params.check({"rho": 0.1}) == {"K": 9, "rho": 0.1, "engine": "auto"}
    with pytest.raises(SchellingError, match="unknown parameter"):
        params.check({"rho": 0.1, "rh0": 2})
    with pytest.raises(SchellingError, match="rho must be given"):
        params.check({})
    assert params.check({"K": 3}, partial=True) == {"K": 3}
    with pytest.raises(ValueError, match="declared twice"):
        Parameters(K, K)


def _parser(params: Parameters) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(exit_on_error=False)
    params.add_arguments(parser)
    return parser


def test_the_command_line_follows_the_declaration():
    params = Parameters(K, RHO, ENGINE, PUSH)
    parser = _parser(params)
    args = parser.parse_args(["--rho", "0.2", "--K", "1e1", "--push"])
    assert params.values_from(args) == {"K": 10, "rho": 0.2, "engine": "auto", "push": True}
    help_text = " ".join(parser.format_help().split())
    assert "strictly between 0 and 1" in help_text and "eq. (2)" in help_text
    # a changed range or default shows in the help and in the checks
    changed = params.replace("K", minimum=5, default=12)
    text = " ".join(_parser(changed).format_help().split())
    assert "at least 5" in text and "(default 12)" in text
    assert changed.check({"rho": 0.1})["K"] == 12
    with pytest.raises(SchellingError, match="at least 5"):
        changed.check({"rho": 0.1, "K": 4})


def test_a_bad_value_on_the_command_line_is_an_argparse_error(capsys):
    parser = argparse.ArgumentParser(prog="p")
    Parameters(RHO).add_arguments(parser)
    with pytest.raises(SystemExit) as exc:
        parser.parse_args(["--rho", "1.5"])
    assert exc.value.code == 2
    assert "strictly between 0 and 1" in capsys.readouterr().err


def test_to_json_carries_the_declaration():
    data = RHO.to_json()
    assert data["minimum"] == 0.0 and data["maximum"] == 1.0 and "default" not in data
    assert data["equation"] == "eq. (2)"
    assert ENGINE.to_json()["choices"] == ["auto", "micro"]
