"""The patches commands, run in-process: JSON keys, seeds, files, one-line errors."""

import json
import subprocess
import sys

import numpy as np
import pytest

from schelling.cli import main
from schelling.results import load

BASE = ["--rho", "0.1", "--tau", "0.45", "--kappa", "0.1"]


def _json(capsys, argv):
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_rates(capsys):
    out = _json(capsys, ["patches", "rates", "--graph", "hexagonal:6x6", *BASE])
    assert out["fastest_rate"] == pytest.approx(0.8) and out["stable"] is False
    assert len(out["fastest_mode"]) == 36 and out["graph"]["bipartite"] is True
    assert out["base_state"]["min"] == out["base_state"]["max"] == pytest.approx(0.45)
    assert out["laplacian_fastest_rate"] == pytest.approx(0.8)
    tri = _json(capsys, ["patches", "rates", "--graph", "triangular:6x6", *BASE])
    assert tri["fastest_rate"] == pytest.approx(0.6) and tri["alternating_pattern"] is False
    stable = _json(capsys, ["patches", "rates", "--graph", "square:4x4", "--rho", "0.5",
                            "--tau", "0.45", "--kappa", "0.1"])
    assert stable["stable"] is True and stable["fastest_rate"] < 0


def test_rates_with_capacities_from_a_file(capsys, tmp_path):
    caps = tmp_path / "c.txt"
    caps.write_text("1\n2\n1\n3\n")
    out = _json(capsys, ["patches", "rates", "--graph", "ring:4", "--capacity", str(caps),
                         *BASE])
    assert out["base_state"]["max"] > out["base_state"]["min"]
    assert out["base_state"]["residual"] < 1e-14
    assert main(["patches", "rates", "--graph", "ring:4", *BASE]) == 0  # readable summary
    assert "fastest mode" in capsys.readouterr().out


def test_simulate(capsys, tmp_path):
    path = tmp_path / "run.nc"
    argv = ["patches", "simulate", "--graph", "square:4x4", "--K", "1e5", *BASE,
            "--t-max", "6", "--replicates", "3", "--seed", "9"]
    out = _json(capsys, [*argv, "--out", str(path)])
    for key in ("growth_rate", "growth_rate_sem", "linear_rate", "seed", "linear_fit"):
        assert key in out
    assert out["seed"] == 9 and out["linear_rate"] == pytest.approx(0.8)
    assert out["growth_rate"] > 0.3 and out["growth_rate_sem"] > 0
    ds = load(path)
    assert ds.attrs["seed"] == "9" and ds.sizes["replicate"] == 3
    again = _json(capsys, argv)
    assert again["growth_rate_fits"] == out["growth_rate_fits"]
    assert np.array_equal(again["events"], out["events"])


@pytest.mark.parametrize(("argv", "message"), [
    (["--graph", "foo:9"], "unknown graph spec"),
    (["--graph", "ring:5", "--capacity", "0"], "neither a file"),
    (["--graph", "ring:5", "--rho", "2"], "strictly between 0 and 1")])
def test_bad_input_is_one_line_and_status_2(capsys, argv, message):
    full = ["patches", "rates", *BASE, *argv] if "--rho" not in argv else \
        ["patches", "rates", "--tau", "0.45", "--kappa", "0.1", *argv]
    assert main(full) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_bad_graph_files(capsys, tmp_path):
    isolated = tmp_path / "iso.graphml"
    import networkx as nx

    G = nx.path_graph(3)
    G.add_node(9)
    nx.write_graphml(G, isolated)
    zero = tmp_path / "zero.txt"
    zero.write_text("1\n0\n1\n1\n")
    notgraph = tmp_path / "x.edges"
    notgraph.write_bytes(b"\x00\x01\x02\xff" * 50)
    cases = [([f"file:{isolated}"], "isolated patch"),
             (["ring:4", "--capacity", str(zero)], "positive"),
             ([f"file:{notgraph}"], "is not a graph")]
    for graph_args, message in cases:
        assert main(["patches", "rates", *BASE, "--graph", *graph_args]) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1


@pytest.mark.integration
def test_the_parser_imports_nothing_numerical():
    code = ("import sys; from schelling.cli import build_parser; build_parser(); "
            "print(any(m in sys.modules for m in ('numba', 'scipy', 'networkx', 'libpysal')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "False"
