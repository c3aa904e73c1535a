"""The lattice commands, in process."""

import json

import pytest

from schelling.cli import main
from schelling.lattice import Lattice, LatticeEnsemble


def run_json(capsys, argv):
    code = main([*argv, "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    return json.loads(captured.out)


def test_simulate_lattice_json(capsys, tmp_path):
    out = tmp_path / "run.nc"
    argv = ["simulate", "lattice", "--L", "20", "--rho", "0.1", "--T", "3", "--rule", "twin",
            "--t-max", "60", "--replicates", "3", "--seed", "1", "--snapshots", "0,10",
            "--out", str(out)]
    payload = run_json(capsys, argv)
    for key in ("x_final_mean", "x_final_sem", "frozen_fraction", "seed", "s_final_mean"):
        assert key in payload
    assert payload["seed"] == 1 and payload["replicates"] == 3 and payload["T"] == 3
    ens = Lattice(20).simulate(0.1, 60, replicates=3, seed=1)
    assert payload["x_final_mean"] == pytest.approx(ens.x_final_mean)
    assert payload["x_final_sem"] == pytest.approx(ens.x_final_sem)
    assert payload["frozen_fraction"] == ens.frozen_fraction
    assert payload["snapshot_times"] == [0.0, 10.0]
    back = LatticeEnsemble.load(out)
    assert back.data["snapshot"].shape == (3, 2, 20, 20)


def test_simulate_lattice_classic_and_summary(capsys):
    payload = run_json(capsys, ["simulate", "lattice", "--L", "20", "--rho", "0.3", "--rule",
                                "classic", "--wanted-count", "3", "--radius", "1",
                                "--boundary", "free", "--t-max", "10", "--seed", "2"])
    assert payload["rule"] == "classic" and payload["wanted_count"] == 3
    assert payload["time_unit"] == "sweeps over all agents" and payload["boundary"] == "free"
    assert main(["simulate", "lattice", "--L", "20", "--rho", "0.3", "--t-max", "5",
                 "--seed", "2"]) == 0
    text = capsys.readouterr().out
    assert "x(t_max=5)" in text and "seed 2" in text


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--L", "2", "--rho", "0.2"], "L must be at least 3"),
        (["--L", "10", "--rho", "1.2"], "rho"),
        (["--L", "10", "--rho", "0.2", "--rule", "classic", "--wanted-share", "2"],
         "wanted_share"),
        (["--L", "10", "--rho", "0.2", "--rule", "gauvin", "--T", "3"], "fraction"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, extra, message):
    code = main(["simulate", "lattice", *extra, "--t-max", "5"])
    err = capsys.readouterr().err
    assert code == 2 and message in err and "Traceback" not in err
    assert err.count("\n") == 1


def test_unknown_rule_is_refused(capsys):
    code = main(["simulate", "lattice", "--L", "10", "--rho", "0.2", "--t-max", "5",
                 "--rule", "netlogo"])
    assert code == 2
    err = capsys.readouterr().err
    assert "invalid choice" in err and err.count("\n") == 1


def test_animate_lattice_writes_a_gif(capsys, tmp_path):
    out = tmp_path / "run.gif"
    payload = run_json(capsys, ["animate", "lattice", "--L", "12", "--rho", "0.2",
                                "--t-max", "4", "--frames", "3", "--seed", "1",
                                "--out", str(out)])
    assert out.exists() and out.read_bytes()[:3] == b"GIF"
    assert payload["frames"] == 3 and payload["out"] == str(out)
    assert main(["animate", "lattice", "--L", "12", "--rho", "0.2", "--t-max", "4",
                 "--out", str(tmp_path / "run.avi")]) == 2
