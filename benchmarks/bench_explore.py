"""Speed of the explorer (schelling explore), measured in a real headless Chromium.

The server is ``schelling explore`` itself, in a process of its own. For the lattice (twin
rule, rho = 0.2) at L = 200, 500 and 1000, played as fast as it goes:

1. frames per second the page draws while the simulation runs (counted by the page itself).
   Targets: >= 30 at L = 500, >= 15 at L = 1000.
2. the simulation's attempts per second while viewed, against the same run with nobody
   watching (a websocket client that never acknowledges a frame, so the server sends none
   after the first). Target: viewed >= 70% of unwatched.
3. for scale, the bare engine in this process: :class:`LatticeStepper` advanced in chunks,
   with no observation and no server.

Viewed and unwatched runs are measured in alternation (``--repeats`` pairs of ``--seconds``
each, after a second's warm-up) and the medians reported, so that both see the same load on a
shared machine; the absolute numbers depend on that load, the ratios less so. The page runs
in Playwright's Chromium, whose driver also spends CPU on every frame: a real browser spends
less. "sim share" is the fraction of the wall time the server spends inside the engine.

    python benchmarks/bench_explore.py [--quick] [--seconds 4] [--repeats 3]

Prints a table; writes benchmarks/results/bench_explore.json.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

from websockets.sync.client import connect

import _machine
from schelling.explore import browser
from schelling.lattice import Lattice
from schelling.lattice.stepper import LatticeStepper

RHO = 0.2


def setup_message(L: int) -> str:
    return json.dumps({"type": "setup", "model": "lattice",
                       "params": {"L": L, "rho": RHO, "seed": 1}})


def viewed(page, seconds: float) -> dict:
    """Play flat out with the page watching; measure after a second's warm-up."""
    def pause() -> dict:
        page.evaluate('explorer.send({type: "pause"})')
        page.wait_for_function("!explorer.state.playing")
        return page.evaluate("[explorer.state.stats, explorer.framesDrawn]")

    page.evaluate('explorer.send({type: "play"})')
    time.sleep(1.0)
    (s0, f0), w0 = pause(), time.perf_counter()
    page.evaluate('explorer.send({type: "play"})')
    time.sleep(seconds)
    (s1, f1), w1 = pause(), time.perf_counter()
    wall = w1 - w0
    return {"fps": (f1 - f0) / wall, "attempts_per_s": (s1["steps_run"] - s0["steps_run"]) / wall,
            "compute_share": (s1["compute_seconds"] - s0["compute_seconds"]) / wall}


def unwatched(url: str, L: int, seconds: float) -> dict:
    """The same run with nobody watching: a client that never acknowledges a frame."""
    with connect(url.replace("http", "ws") + "ws", max_size=2**24) as ws:
        def state(playing: bool, **msg) -> dict:
            """Send ``msg``; the state that answers it (the first with ``playing``)."""
            ws.send(json.dumps(msg))
            while True:
                m = ws.recv()
                if isinstance(m, str):
                    obj = json.loads(m)
                    if obj["type"] == "state" and obj["playing"] == playing:
                        return obj

        ws.send(setup_message(L))
        ws.send('{"type": "speed", "value": 0}')
        state(True, type="play")
        time.sleep(1.0)
        s0, w0 = state(False, type="pause")["stats"], time.perf_counter()
        state(True, type="play")
        time.sleep(seconds)
        s1, w1 = state(False, type="pause")["stats"], time.perf_counter()
    wall = w1 - w0
    return {"attempts_per_s": (s1["steps_run"] - s0["steps_run"]) / wall,
            "compute_share": (s1["compute_seconds"] - s0["compute_seconds"]) / wall}


def bare(L: int, seconds: float) -> float:
    st = LatticeStepper(Lattice(L), RHO, seed=1)
    chunk = L * L // 4
    st.advance(chunk)
    start = time.perf_counter()
    n = 0
    while time.perf_counter() - start < seconds:
        st.advance(chunk)
        n += chunk
    return n / (time.perf_counter() - start)


def start_server() -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen([sys.executable, "-m", "schelling.cli", "explore", "--no-browser",
                             "--port", "0"], stdout=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    line = proc.stdout.readline()
    if not line.startswith("schelling explore: http"):
        proc.kill()
        raise SystemExit(f"the explorer did not start: {line!r}")
    return proc, line.split()[2]


def measure(url: str, L: int, seconds: float, repeats: int, chromium) -> dict:
    page = chromium.new_page(viewport={"width": 1400, "height": 1000})
    page.goto(url)
    page.wait_for_function("window.explorer && window.explorer.framesDrawn > 0")
    page.evaluate(f"explorer.send({setup_message(L)})")
    page.wait_for_function(f"explorer.lastFrame && explorer.lastFrame.width === {L}")
    page.evaluate('explorer.send({type: "speed", value: 0})')
    pairs = []
    for _ in range(repeats):  # alternate, so that both see the same load
        pairs.append((viewed(page, seconds), unwatched(url, L, seconds)))
    page.close()
    med = statistics.median
    ratios = sorted(v["attempts_per_s"] / u["attempts_per_s"] for v, u in pairs)
    return {
        "L": L, "repeats": repeats,
        "fps": med([v["fps"] for v, _ in pairs]), "fps_all": [v["fps"] for v, _ in pairs],
        "viewed_attempts_per_s": med([v["attempts_per_s"] for v, _ in pairs]),
        "unwatched_attempts_per_s": med([u["attempts_per_s"] for _, u in pairs]),
        "bare_attempts_per_s": bare(L, seconds),
        "viewed_over_unwatched": med(ratios), "ratios": ratios,
        "viewed_compute_share": med([v["compute_share"] for v, _ in pairs]),
        "unwatched_compute_share": med([u["compute_share"] for _, u in pairs])}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="2 s per measurement, one pair")
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--repeats", type=int, default=3,
                    help="viewed / unwatched pairs per L, alternated (default 3)")
    args = ap.parse_args()
    _machine.start()
    seconds, repeats = (2.0, 1) if args.quick else (args.seconds, args.repeats)
    if not browser.available():
        raise SystemExit(f"needs Playwright and Chromium at {browser.CHROMIUM}")
    from playwright.sync_api import sync_playwright

    load_before = os.getloadavg()
    proc, url = start_server()
    try:
        with sync_playwright() as pw:
            chromium = browser.launch(pw)
            rows = [measure(url, L, seconds, repeats, chromium) for L in (200, 500, 1000)]
            chromium.close()
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(15)
    load = (load_before, os.getloadavg())
    print("medians of the viewed / unwatched pairs (ratio range in brackets)")
    print(f"{'L':>5} {'fps':>6} {'viewed/s':>10} {'unwatched/s':>12} {'ratio':>18} "
          f"{'bare/s':>10} {'sim share viewed/unwatched':>28}")
    for r in rows:
        rng = f"[{r['ratios'][0]:.2f}-{r['ratios'][-1]:.2f}]"
        print(f"{r['L']:5d} {r['fps']:6.1f} {r['viewed_attempts_per_s']:10.3g} "
              f"{r['unwatched_attempts_per_s']:12.3g} {r['viewed_over_unwatched']:6.2f} "
              f"{rng:>11} {r['bare_attempts_per_s']:10.3g} "
              f"{r['viewed_compute_share']:13.2f} / {r['unwatched_compute_share']:.2f}")
    print(f"load average (1, 5, 15 min) before {load[0]}, after {load[1]} on {os.cpu_count()} "
          "cores")
    out = Path(__file__).parent / "results" / "bench_explore.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps({"machine": _machine.describe(), "load_average": load,
                               "seconds": seconds, "rho": RHO, "rows": rows}, indent=2))
    print(f"written to {out}")


if __name__ == "__main__":
    main()
