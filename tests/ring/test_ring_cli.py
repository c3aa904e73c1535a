"""The ring commands, run in-process."""

import json

import pytest

from schelling.cli import main
from schelling.results import load


def _json(capsys, argv):
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_ring_stability(capsys):
    out = _json(capsys, ["ring", "stability", "--rho", "0.1", "--tau", "0.45", "--kappa", "0.1"])
    assert out["max_rate"] == pytest.approx(0.8)
    assert len(out["modes"]) == 10
    assert {"q", "rate"} <= set(out["modes"][0])
    assert max(m["rate"] for m in out["modes"]) == pytest.approx(0.8)
    assert out["fastest_q"] == pytest.approx(3.141592653589793)
    assert out["unstable"] is True
    assert main(["ring", "stability", "--rho", "0.5", "--tau", "0.45", "--kappa", "0.1",
                 "--N", "7"]) == 0
    assert "stable" in capsys.readouterr().out


def test_ring_meanfield(capsys, tmp_path):
    path = tmp_path / "mf.nc"
    out = _json(capsys, ["ring", "meanfield", "--N", "10", "--rho", "0.1", "--tau", "0.45",
                         "--kappa", "0.1", "--t-max", "16", "--init", "alternating",
                         "--epsilon", "1e-6", "--out", str(path)])
    assert out["max_rate"] == pytest.approx(0.8)
    assert out["growth_rate_fit"] == pytest.approx(0.8, abs=0.01)
    assert out["zeta_final"] > 0.2  # from 2e-6: the pattern has formed
    assert load(path)["alpha"].shape == (201, 10)
    out = _json(capsys, ["ring", "meanfield", "--N", "6", "--rho", "0.1", "--tau", "0.45",
                         "--kappa", "0.1", "--t-max", "2", "--init", "random", "--K", "1e4",
                         "--seed", "2"])
    assert out["seed"] == 2 and out["zeta_initial"] > 0


def test_simulate_ring(capsys, tmp_path):
    path = tmp_path / "sim.nc"
    argv = ["simulate", "ring", "--N", "10", "--K", "1e5", "--rho", "0.1", "--tau", "0.45",
            "--kappa", "0.1", "--t-max", "10", "--replicates", "2", "--seed", "1",
            "--out", str(path)]
    out = _json(capsys, argv)
    assert out["seed"] == 1 and out["replicates"] == [0, 1]
    assert 0.01 < out["zeta_final_mean"] < 0.9
    assert 0.4 < out["growth_rate_fit"] < 0.85
    assert load(path)["a"].shape == (2, 161, 10)
    assert main(argv[:-2]) == 0
    assert "growth-rate fit" in capsys.readouterr().out


@pytest.mark.parametrize("argv", [
    ["ring", "stability", "--rho", "0.1", "--tau", "0.45", "--kappa", "0"],
    ["ring", "stability", "--rho", "0.1", "--tau", "1.5", "--kappa", "0.1"],
    ["ring", "stability", "--rho", "0.1", "--tau", "0.45", "--kappa", "0.1", "--N", "2"],
    ["simulate", "ring", "--N", "10", "--K", "2", "--rho", "0.1", "--tau", "0.45",
     "--kappa", "0.1"],
    ["ring", "meanfield", "--rho", "2", "--tau", "0.45", "--kappa", "0.1"],
])
def test_bad_input_exits_2(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("schelling: error:") and "Traceback" not in err
