"""The mean-field commands: JSON, summaries, errors, the resumable phase diagram."""

import json

import pytest

from schelling.cli import main


def run_json(capsys, *argv):
    code = main([*argv, "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    lines = out.strip().splitlines()
    assert len(lines) == 1
    return json.loads(lines[0])


def test_meanfield_json(capsys, tmp_path):
    out = tmp_path / "t.nc"
    d = run_json(capsys, "meanfield", "--K", "9", "--T", "3", "--rho", "0.1", "--out", str(out))
    assert d["outcome"] == "segregated"
    assert d["x_inf"] < 1e-3
    assert d["t_settle"] > 0
    assert d["conservation_error"] < 1e-12
    assert out.exists()


def test_meanfield_euler_to_a_time(capsys):
    d = run_json(capsys, "meanfield", "--rho", "0.05", "--method", "euler", "--dt", "0.05",
                 "--t-max", "100")
    assert d["method"] == "euler" and d["dt"] == 0.05
    assert d["t_end"] == pytest.approx(100)
    assert 0.45 < d["x_inf"] < 0.5


def test_meanfield_summary_is_readable(capsys):
    assert main(["meanfield", "--rho", "0.05"]) == 0
    out = capsys.readouterr().out
    assert "outcome" in out and "jammed" in out and "x_inf" in out


def test_jamming_json(capsys):
    d = run_json(capsys, "jamming", "--K", "9", "--T", "3", "--tol", "1e-6")
    assert abs(d["rho_c"] - 0.0796145) < 1e-6
    lo, hi = d["bracket"]
    assert hi - lo <= 1e-6 and lo < d["rho_c"] < hi
    assert abs(d["eigenvalue_estimate"] - d["rho_c"]) < 2e-6


def test_relaxation_json(capsys):
    d = run_json(capsys, "relaxation", "--delta-min", "1e-5", "--delta-max", "1e-3",
                 "--points", "4", "--tol", "1e-8")
    assert len(d["points"]) == 4
    assert all(p["R"] > 0 for p in d["points"])
    assert d["exponent"] == pytest.approx(-0.5, abs=0.05)


def test_phase_diagram_keeps_and_reuses_results(capsys, tmp_path):
    store = tmp_path / "pd.jsonl"
    d = run_json(capsys, "phase-diagram", "--K-max", "4", "--tol", "1e-5", "--workers", "1",
                 "--store", str(store))
    pts = {(p["K"], p["T"]): p for p in d["points"]}
    assert set(pts) == {(3, 1), (4, 1), (4, 2)}
    assert pts[(3, 1)]["rho_c"] == pytest.approx(0.0740741, abs=2e-5)
    assert pts[(4, 2)]["rho_c"] is None  # T = K/2: no jammed phase
    assert len(store.read_text().splitlines()) == 3
    # a rerun computes nothing new
    d2 = run_json(capsys, "phase-diagram", "--K-max", "4", "--tol", "1e-5", "--workers", "1",
                  "--store", str(store))
    assert d2["points"] == d["points"]
    assert len(store.read_text().splitlines()) == 3


@pytest.mark.parametrize("argv", [
    ["meanfield", "--rho", "1.5"],
    ["meanfield", "--K", "1", "--rho", "0.1"],
    ["meanfield", "--T", "12", "--rho", "0.1"],
    ["meanfield", "--rho", "0.1", "--method", "euler", "--dt", "4"],
    ["jamming", "--tol", "1e-15"],
    ["relaxation", "--delta-min", "1e-2", "--delta-max", "1e-3"],
    ["meanfield", "--rho", "abc"],
])
def test_bad_input_one_line_exit_2(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2
    assert out == ""
    assert len(err.strip().splitlines()) == 1
    assert "Traceback" not in err
