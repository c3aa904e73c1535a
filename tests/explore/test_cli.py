"""``schelling explore`` on the command line: it serves, warns, refuses, and stops on Ctrl-C."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request

import pytest
from websockets.sync.client import connect

from schelling.cli import main
from schelling.explore.runs import Run, WellMixedRun, shortest_time


def test_a_port_in_use_is_a_one_line_error(capsys):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen(1)
        port = busy.getsockname()[1]
        assert main(["explore", "--no-browser", "--port", str(port)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"cannot listen on 127.0.0.1:{port}" in err
    assert "--port" in err


def test_a_bad_port_is_refused(capsys):
    assert main(["explore", "--no-browser", "--port", "70000"]) == 2
    assert "between 0 and 65535" in capsys.readouterr().err


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a child process")
def test_it_serves_with_a_token_and_stops_cleanly_on_ctrl_c():
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "schelling.cli", "explore", "--no-browser", "--port", "0",
         "--host", "127.0.0.2", "--model", "ring", "--token", "s3cret"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        line = proc.stdout.readline()
        assert line.startswith("schelling explore: http://127.0.0.2:"), line
        url = line.split()[2]
        assert url.endswith("/?token=s3cret")
        url = url.removesuffix("?token=s3cret")
        with urllib.request.urlopen(url + "?token=s3cret", timeout=10) as resp:
            page = resp.read().decode()
        assert resp.status == 200 and "<title>schelling explore</title>" in page
        with urllib.request.urlopen(url + "static/app.js?token=s3cret", timeout=10) as resp:
            assert b"ack" in resp.read()
        # a tab that plays flat out while the server is stopped
        with connect(url.replace("http", "ws") + "ws?token=s3cret", max_size=2**24) as ws:
            assert json.loads(ws.recv())["type"] == "schema"
            ws.send(json.dumps({"type": "setup", "model": "lattice", "params": {"L": 200}}))
            ws.send('{"type": "speed", "value": 0}')
            ws.send('{"type": "play"}')
            while not (isinstance(m := ws.recv(), str) and '"playing":true' in m):
                pass
            start = time.perf_counter()
            proc.send_signal(signal.SIGINT)
            out, err = proc.communicate(timeout=15)
            assert time.perf_counter() - start < 8
    finally:
        proc.kill()
    assert proc.returncode == 0
    assert "stopped" in out
    assert "Traceback" not in err


def test_the_commands_time_is_short_and_means_the_same_steps():
    rng = __import__("numpy").random.default_rng(0)
    for _ in range(2000):
        unit = int(rng.integers(1, 10**6))
        steps = int(rng.integers(1, 10**9))
        for kind in (Run, WellMixedRun):
            text = shortest_time(steps, unit, kind.steps_of)
            assert kind.steps_of(float(text), unit) == steps
            assert len(text) <= len(repr(steps / unit))
    assert shortest_time(12935, 3600, Run.steps_of) == "3.593"
    # Model A counts floor(t N) steps: the nearest short decimal can fall a step short
    assert shortest_time(2, 3, WellMixedRun.steps_of) == "0.7"
    assert WellMixedRun.steps_of(0.6, 3) == 1
