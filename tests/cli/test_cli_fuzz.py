"""Bad numbers on every numeric option of every command, tried systematically.

Every option whose value is a number is found by walking the parsers themselves (a new option
fails :func:`test_every_numeric_option_is_tried` until it is listed here). Each is given, in
turn, a negative number, zero, NaN, an infinity, a huge number and something that is not a
number (values drawn by hypothesis, derandomized so the run is the same every time), on top of
a cheap valid command. Each must give one line on stderr and exit status 2: no traceback, no
output, and nothing run (a huge size is refused up front, before anything is allocated).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import signal
import string
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from schelling.cli import build_parser, main

#: a numpy warning on the way to an error is a number that went wrong before it was checked
pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")

#: A cheap valid call of each command; ``{tmp}`` is a fresh folder.
BASE: dict[str, list[str]] = {
    "meanfield": ["--rho", "0.2", "--t-max", "10"],
    "jamming": ["--K", "4", "--T", "1", "--tol", "1e-3", "--no-eigen"],
    "relaxation": ["--K", "4", "--T", "1", "--points", "5", "--delta-min", "1e-3",
                   "--delta-max", "1e-2", "--tol", "1e-5"],
    "phase-diagram": ["--K-max", "4", "--tol", "1e-3", "--workers", "1",
                      "--store", "{tmp}/pd.jsonl"],
    "simulate wellmixed": ["--N", "20", "--rho", "0.2", "--t-max", "1"],
    "simulate lattice": ["--L", "10", "--rho", "0.2", "--t-max", "1"],
    "simulate ring": ["--N", "4", "--K", "100", "--rho", "0.1", "--tau", "0.45",
                      "--kappa", "0.1", "--t-max", "1"],
    "animate lattice": ["--L", "10", "--rho", "0.2", "--t-max", "1", "--frames", "2",
                        "--out", "{tmp}/a.gif"],
    "ring stability": ["--rho", "0.1", "--tau", "0.45", "--kappa", "0.1"],
    "ring meanfield": ["--rho", "0.1", "--tau", "0.45", "--kappa", "0.1", "--t-max", "1"],
    "sweep run": ["--kind", "test.random_walk", "--set", "n_steps=3", "--grid",
                  "sigma=[1.0]", "--seed", "1", "--workers", "1", "--no-progress",
                  "--out", "{tmp}/sweep"],
    "reproduce": ["--only", "stability", "--quick", "--out", "{tmp}/figs"],
    "figure": ["stability", "--quick", "--out", "{tmp}/figs"],
    "unjamming": ["--N", "20", "--rho", "0.2", "--t-max", "1", "--replicates", "2",
                  "--no-predict"],
    "lattice-phases": ["--rule", "gauvin", "--quick", "--L", "10", "--replicates", "1",
                       "--workers", "1", "--out", "{tmp}/lp"],
    "explore": ["--no-browser", "--port", "8765"],
    **{f"study {name}": ["--quick"] for name in ("finite-cities", "finite-size",
                                                 "lattice-phases-gauvin",
                                                 "lattice-jamming", "rule-variants",
                                                 "phase-diagram", "activation",
                                                 "patch-patterns")},
    "patches rates": ["--graph", "ring:4", "--rho", "0.1", "--tau", "0.45", "--kappa", "0.1"],
    "patches simulate": ["--graph", "ring:4", "--K", "100", "--rho", "0.1", "--tau", "0.45",
                         "--kappa", "0.1", "--t-max", "1"],
}

#: Commands that take the move-rule options (schelling.cli._rules).
RULE_COMMANDS = ("meanfield", "jamming", "relaxation", "phase-diagram", "simulate wellmixed",
                 "simulate lattice", "animate lattice", "unjamming")

CATEGORIES = ("negative", "zero", "nan", "inf", "huge", "not a number")
#: Values drawn per category and option (each a full call of the command).
EXAMPLES = 1

#: The categories that are valid for an option (everything else must be refused).
VALID: dict[tuple[str, str], set[str]] = {
    **{(cmd, "--seed"): {"zero", "huge"} for cmd in BASE},
    ("simulate wellmixed", "--first-replicate"): {"zero"},
    ("simulate lattice", "--first-replicate"): {"zero"},
    ("simulate ring", "--first-replicate"): {"zero"},
    ("animate lattice", "--replicate"): {"zero"},
    ("ring meanfield", "--epsilon"): {"negative"},  # the sign of the perturbation
    ("sweep run", "--limit"): {"huge"},  # at most that many tasks: all of them
    ("simulate lattice", "--snapshots"): {"zero"},  # a snapshot at t = 0
    ("explore", "--port"): {"zero"},  # port 0: any free port
    # a threshold of 0 (nobody accepts a move) and an unlike share of 0 (only destinations
    # without unlike agents) are rules; temperature 0 is the threshold rule itself, and a huge
    # temperature the limit of random moves (every move accepted with probability 1/2)
    **{(cmd, opt): {"zero"} for cmd in RULE_COMMANDS
       for opt in ("--T-A", "--T-B", "--share", "--share-B")},
    **{(cmd, "--temperature"): {"zero", "huge"} for cmd in RULE_COMMANDS},
}

VALUES = {
    "negative": st.one_of(st.integers(-10**6, -1).map(str),
                          st.floats(-1e6, -1e-6).map(repr), st.just("-1")),
    "zero": st.sampled_from(["0", "0.0", "-0", "0e0", "000"]),
    "nan": st.sampled_from(["nan", "NaN", "-nan", "NAN"]),
    "inf": st.sampled_from(["inf", "-inf", "Infinity", "1e999"]),
    "huge": st.sampled_from(["1e300", "1" + "0" * 30, "9" * 40]),
    "not a number": st.one_of(st.text(string.ascii_letters + ",;#", min_size=1, max_size=5),
                              st.sampled_from(["1,5", "0x10", "1e", "--", "1/2", "½"])),
}


def numeric_options() -> list[tuple[str, str]]:
    """(command, option) for every option that takes a number, from the parsers."""
    out = []

    def walk(parser: argparse.ArgumentParser, path: list[str]) -> None:
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    walk(sub, [*path, name])
            elif action.option_strings and action.type is not None and not action.choices:
                out.append((" ".join(path), action.option_strings[0]))

    walk(build_parser().top, [])
    return out


OPTIONS = numeric_options()


def test_every_numeric_option_is_tried():
    commands = {cmd for cmd, _ in OPTIONS}
    assert commands == set(BASE), commands ^ set(BASE)
    assert len(OPTIONS) > 60


class _Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise _Timeout


def _call(argv: list[str], seconds: int = 10) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(seconds)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(argv)
    except _Timeout:
        code = -1
        err.write(f"TIMEOUT after {seconds} s\n")
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    return code, out.getvalue(), err.getvalue()


def _argv(command: str, option: str, value: str, tmp: Path) -> list[str]:
    base = [a.replace("{tmp}", str(tmp)) for a in BASE[command]]
    if option in base:  # replace the baseline's own value
        i = base.index(option)
        base = base[:i] + base[i + 2:]
    return [*command.split(), *base, f"{option}={value}"]


@pytest.mark.parametrize(("command", "option"), OPTIONS, ids=[" ".join(o) for o in OPTIONS])
def test_bad_numbers_give_one_line_and_status_2(command, option, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fuzz")
    bad = [c for c in CATEGORIES if c not in VALID.get((command, option), set())]

    @settings(max_examples=EXAMPLES, derandomize=True, deadline=None, database=None,
              suppress_health_check=[HealthCheck.too_slow])
    @given(st.data())
    def check(data):
        for category in bad:  # every category, each example
            value = data.draw(VALUES[category], label=category)
            argv = _argv(command, option, value, tmp)
            code, out, err = _call(argv)
            lines = err.splitlines()
            assert code == 2, (category, argv, code, out, err)
            assert out == "", (argv, out)
            assert len(lines) == 1 and lines[0].startswith("schelling"), (argv, err)
            assert "Traceback" not in err

    check()


@pytest.mark.parametrize("command", ["meanfield", "simulate wellmixed", "simulate lattice",
                                     "simulate ring", "ring stability", "ring meanfield",
                                     "sweep run", "patches rates", "patches simulate"])
def test_the_baselines_are_valid(command, tmp_path):
    """The cheap calls the bad values are put into run as they are (so a refusal above is
    the bad value's doing; the slower commands' baselines are run by their own tests)."""
    argv = [*command.split(), *[a.replace("{tmp}", str(tmp_path)) for a in BASE[command]]]
    code, _out, err = _call(argv, seconds=60)
    assert code == 0, (argv, err)
