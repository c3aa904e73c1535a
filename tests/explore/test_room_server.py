"""The explorer for a room on a real server: a refused websocket is an HTTP 403, SIGTERM closes
every tab and ends the process, and a newcomer is served while other tabs play."""

from __future__ import annotations

import asyncio
import json
import os
import signal
import subprocess
import sys
import time
import urllib.error
import urllib.request
from contextlib import ExitStack

import pytest
from websockets.asyncio.client import connect as aconnect
from websockets.exceptions import ConnectionClosed, InvalidStatus
from websockets.sync.client import connect

from schelling.explore import create_app
from schelling.explore.protocol import FRAME
from schelling.explore.server import running

pytestmark = [pytest.mark.integration,
              pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")]

TOKEN = "s3cret-room"


def test_on_a_real_server_a_refused_websocket_is_a_403():
    with running(create_app(token=TOKEN)) as url:
        ws_url = url.replace("http", "ws") + "ws"
        for query in ("", "?token=nope"):
            with pytest.raises(InvalidStatus) as info:
                connect(ws_url + query, open_timeout=10).close()
            assert info.value.response.status_code == 403
            with pytest.raises(urllib.error.HTTPError) as err:
                urllib.request.urlopen(url + "static/app.js" + query, timeout=10)
            assert err.value.code == 403
        with connect(ws_url + f"?token={TOKEN}", open_timeout=10) as ws:
            assert json.loads(ws.recv(timeout=10))["type"] == "schema"


def start(*args: str) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "schelling.cli", "explore", "--no-browser", "--port", "0", *args],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"})
    line = proc.stdout.readline()
    assert line.startswith("schelling explore: http://"), (line, proc.stderr.read())
    return proc, line.split()[2]


def playing_client(stack: ExitStack, url: str, L: int):
    ws = stack.enter_context(connect(url.replace("http", "ws").replace("/?", "/ws?"),
                                     max_size=2**24, open_timeout=20))
    ws.send(json.dumps({"type": "setup", "model": "lattice", "params": {"L": L, "seed": 1}}))
    ws.send('{"type": "speed", "value": 0}')
    ws.send('{"type": "play"}')
    while not (isinstance(m := ws.recv(timeout=20), str) and '"playing":true' in m):
        pass
    return ws


def test_sigterm_closes_every_tab_and_the_server_within_two_seconds():
    proc, url = start("--token", TOKEN)
    try:
        with ExitStack() as stack:
            assert url.endswith(f"/?token={TOKEN}")
            tabs = [playing_client(stack, url, L) for L in (200, 200, 1000)]
            proc.send_signal(signal.SIGTERM)
            sent = time.perf_counter()
            codes = []
            for ws in tabs:
                with pytest.raises(ConnectionClosed) as info:
                    while True:  # frames until the close; never acknowledged, so few
                        ws.recv(timeout=5)
                codes.append(info.value.rcvd.code if info.value.rcvd else None)
            closed = time.perf_counter() - sent
        out, err = proc.communicate(timeout=10)
        exited = time.perf_counter() - sent
    finally:
        proc.kill()
    assert codes == [1012] * 3  # "service restart": the server went away, on purpose
    assert closed < 2 and exited < 2, (closed, exited)
    assert proc.returncode == 0 and "stopped" in out and "Traceback" not in err


def test_away_from_loopback_a_token_is_made_and_required():
    proc, url = start("--host", "0.0.0.0")  # all addresses: reached here through loopback
    try:
        assert url.startswith("http://127.0.0.1:") and "/?token=" in url
        token = url.split("?token=")[1]
        assert len(token) >= 32
        bare = url.split("?")[0]
        with pytest.raises(urllib.error.HTTPError) as err:
            urllib.request.urlopen(bare, timeout=10)
        assert err.value.code == 403
        with urllib.request.urlopen(url, timeout=10) as resp:
            assert resp.status == 200
        proc.send_signal(signal.SIGINT)
        err_text = proc.communicate(timeout=10)[1]
    finally:
        proc.kill()
    assert "no TLS, so serve it on a trusted network only" in err_text
    assert proc.returncode == 0


async def _room(ws_url: str, players: int, L: int) -> tuple[list[int], list[int], list[int]]:
    """``players`` tabs play flat out, acknowledging every frame; a newcomer opens. The frames
    each player got while the newcomer waited for its first, and in the second after it."""
    times: list[list[float]] = [[] for _ in range(players)]
    stop = asyncio.Event()

    async def player(k: int) -> None:
        async with aconnect(ws_url, max_size=2**24, open_timeout=30) as ws:
            await ws.send(json.dumps({"type": "setup", "model": "lattice",
                                      "params": {"L": L, "seed": k}}))
            await ws.send('{"type": "speed", "value": 0}')
            await ws.send('{"type": "play"}')
            while not stop.is_set():
                try:
                    msg = await asyncio.wait_for(ws.recv(), 0.5)
                except TimeoutError:
                    continue
                if isinstance(msg, bytes) and msg[0] == FRAME:
                    head = json.loads(msg[5:5 + int.from_bytes(msg[1:5], "little")])
                    if head["stats"]["playing"]:
                        times[k].append(time.perf_counter())
                    await ws.send(json.dumps({"type": "ack", "frame": head["frame"]}))

    tasks = [asyncio.create_task(player(k)) for k in range(players)]
    end = time.perf_counter() + 60
    while min(len(t) for t in times) < 5 and time.perf_counter() < end:
        await asyncio.sleep(0.05)
    t0 = time.perf_counter()
    async with aconnect(ws_url, max_size=2**24, open_timeout=30) as ws:
        while not isinstance(await asyncio.wait_for(ws.recv(), 30), bytes):
            pass
    t1 = time.perf_counter()
    await asyncio.sleep(1.0)
    t2 = time.perf_counter()
    stop.set()
    await asyncio.gather(*tasks)
    waited = [sum(t0 <= x < t1 for x in t) for t in times]
    after = [sum(t1 <= x < t2 for x in t) for t in times]
    return waited, after, [len(t) for t in times]


def test_a_newcomer_is_served_while_the_others_play():
    with running(create_app()) as url:
        waited, after, _ = asyncio.run(_room(url.replace("http", "ws") + "ws", 6, 200))
    # served within a round or two of the others' frames (on the loop, one frame of each
    # player is a round); and the players all go on
    assert sorted(waited)[len(waited) // 2] <= 3, waited
    assert min(after) >= 2, after
