"""Dask is an extra: without it, ``--scheduler`` says in one line what to install, and a local
run needs none of it."""

from __future__ import annotations

import subprocess
import sys

import pytest

from schelling.errors import SchellingError
from schelling.sweep import runners

NO_DASK = "import sys; sys.modules['distributed'] = None; sys.modules['dask'] = None\n"


def test_check_backend_names_the_extra(monkeypatch):
    monkeypatch.setattr(runners.importlib.util, "find_spec", lambda name: None)
    with pytest.raises(SchellingError, match=r"pip install 'schelling\[dask\]'"):
        runners.check_backend(None, "local")
    runners.check_backend(2, None)  # local processes need no Dask


def _cli(args: list[str], tmp_path) -> subprocess.CompletedProcess:
    code = NO_DASK + f"from schelling.cli import main; sys.exit(main({args!r}))"
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=tmp_path, timeout=120)


def test_scheduler_without_dask_is_one_line(tmp_path):
    out = str(tmp_path / "rw")
    proc = _cli(["sweep", "run", "--kind", "test.random_walk", "--set", "n_steps=5",
                 "--out", out, "--scheduler", "local"], tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0
    assert "pip install 'schelling[dask]'" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_local_processes_without_dask(tmp_path):
    out = tmp_path / "rw"
    proc = _cli(["sweep", "run", "--kind", "test.random_walk", "--set", "n_steps=5",
                 "--grid", "drift=[0, 1]", "--replicates", "2", "--seed", "1", "--workers", "2",
                 "--out", str(out), "--json"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert '"done": 4' in proc.stdout


def test_reproduce_and_the_explorer_need_no_dask(tmp_path):
    proc = _cli(["reproduce", "--only", "stability", "--quick", "--out", str(tmp_path / "r"),
                 "--json"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "r" / "stability.nc").exists()
    code = NO_DASK + ("import schelling.explore.server, schelling.explore.session; "
                      "from schelling.cli import build_parser; "
                      "build_parser().top.parse_args(['explore', '--no-browser']); print('ok')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr
