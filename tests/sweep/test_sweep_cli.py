"""`schelling sweep run|status|collect|kinds`, in-process, checking the JSON."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from schelling.cli import main


def run_cli(capsys, *argv):
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_run_status_collect(capsys, write, tmp_path, RANDOM_WALK):
    path, out = write(RANDOM_WALK), tmp_path / "out"
    code, stdout, _ = run_cli(capsys, "sweep", "run", str(path), "--out", str(out),
                              "--workers", "1", "--limit", "10", "--json")
    assert code == 0
    payload = json.loads(stdout)
    assert (payload["ran"], payload["done"], payload["left"], payload["seed"]) == (10, 10, 8, 2012)

    code, stdout, _ = run_cli(capsys, "sweep", "status", str(out))
    assert code == 0 and "10 of 18 tasks done, 0 failed, 8 left" in stdout

    code, stdout, _ = run_cli(capsys, "sweep", "run", str(path), "--out", str(out),
                              "--workers", "1", "--json")
    assert json.loads(stdout)["ran"] == 8

    code, stdout, _ = run_cli(capsys, "sweep", "collect", str(out), "--format", "csv",
                              "--json")
    payload = json.loads(stdout)
    assert code == 0 and payload["rows"] == 18
    table = pd.read_csv(payload["table"])
    assert table.shape[0] == 18 and {"drift", "sigma", "replicate", "x_final"} <= set(table)
    assert payload["dims"] == {"drift": 2, "sigma": 3, "replicate": 3, "t": 7}


def test_sweep_as_options_equals_sweep_as_file(capsys, write, tmp_path, RANDOM_WALK):
    run_cli(capsys, "sweep", "run", str(write(RANDOM_WALK)), "--out", str(tmp_path / "a"),
            "--workers", "1")
    code, stdout, _ = run_cli(
        capsys, "sweep", "run", "--kind", "test.random_walk", "--set", "n_steps=30",
        "--grid", "drift=[0, 0.25]", "--grid", "sigma=0.5:1.5:3", "--replicates", "3",
        "--seed", "2012", "--record", "series", "--times", "0:30:7",
        "--out", str(tmp_path / "b"), "--workers", "1", "--json")
    assert code == 0, stdout
    from schelling.sweep import collect

    a, b = collect(tmp_path / "a").table, collect(tmp_path / "b").table
    pd.testing.assert_frame_equal(a.drop(columns="elapsed"), b.drop(columns="elapsed"))


def test_options_override_the_file(capsys, write, tmp_path, FAILING):
    code, stdout, _ = run_cli(capsys, "sweep", "run", str(write(FAILING)), "--grid",
                              "x=[5, 6]", "--out", str(tmp_path / "o"), "--workers", "1",
                              "--json")
    payload = json.loads(stdout)
    assert (code, payload["total"], payload["failed"]) == (0, 4, 0)


def test_failures_show_in_status(capsys, write, tmp_path, FAILING):
    out = tmp_path / "out"
    run_cli(capsys, "sweep", "run", str(write(FAILING)), "--out", str(out), "--workers", "1")
    code, stdout, _ = run_cli(capsys, "sweep", "status", str(out), "--json")
    assert code == 0
    payload = json.loads(stdout)
    assert (payload["done"], payload["failed"], payload["left"]) == (6, 2, 0)
    assert payload["failures"][0]["point"] == {"x": 3.0}
    assert "told to fail" in payload["failures"][0]["error"]
    _, stdout, _ = run_cli(capsys, "sweep", "status", str(out))
    assert "failed: x=3.0 replicate 0: RuntimeError" in stdout
    assert "--retry-failed" in stdout


@pytest.mark.parametrize(("argv", "named"), [
    (["sweep", "run", "--kind", "test.random_walk", "--grid", "sigmo=[1,2]"], "'sigmo'"),
    (["sweep", "run", "--kind", "test.random_walk", "--set", "n_steps=ten"], "n_steps"),
    (["sweep", "run", "--kind", "test.random_walk", "--set", "n_steps"], "NAME=VALUE"),
    (["sweep", "run"], "give a sweep FILE"),
    (["sweep", "run", "/no/such.toml"], "no such sweep file"),
    (["sweep", "run", "--kind", "test.random_walk", "--scheduler", "nowhere"],
     "--scheduler must be"),
    (["sweep", "status", "/no/such/dir"], "not a sweep folder"),
])
def test_errors_are_one_line_exit_2(capsys, tmp_path, argv, named):
    code, stdout, stderr = run_cli(capsys, *argv, "--out", str(tmp_path / "o")) \
        if argv[1] == "run" else run_cli(capsys, *argv)
    assert code == 2 and stdout == ""
    assert stderr.count("\n") == 1 and named in stderr
    assert "Traceback" not in stderr


def test_changed_file_is_refused_on_the_command_line(capsys, write, tmp_path, FAILING):
    out = tmp_path / "out"
    run_cli(capsys, "sweep", "run", str(write(FAILING)), "--out", str(out), "--workers", "1")
    changed = write(FAILING.replace("fail_at = 3", "fail_at = 4"), "changed.toml")
    code, _, stderr = run_cli(capsys, "sweep", "run", str(changed), "--out", str(out))
    assert code == 2 and "holds a different sweep (fixed.fail_at 3.0 -> 4.0)" in stderr


def test_kinds_lists_the_registry(capsys):
    _, stdout, _ = run_cli(capsys, "sweep", "kinds", "--json")
    kinds = json.loads(stdout)["kinds"]
    assert kinds["test.random_walk"]["params"]["n_steps"] == {
        "type": "int", "required": False, "default": 100}
    assert kinds["test.fail"]["params"]["x"]["required"] is True
