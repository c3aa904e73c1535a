"""Speed of the explorer (schelling explore) in a real headless Chromium: before and now.

Two servers, each ``schelling explore`` in a process of its own: "before" runs the package as it
was at commit ``--before`` (by default the one before the frames were packed: a picture went as
a byte a pixel, or as the positions and codes of the pixels that changed; its page drew it),
exported with ``git archive`` and put first on its ``PYTHONPATH`` (and its stats stamped with the
server's clock, :data:`LAUNCH`); "now" runs this checkout
(pictures packed at two bits a pixel, or the pixels that changed when that is smaller:
``schelling.explore.frames``). For the lattice (twin rule, rho = 0.2) at L = 200, 500 and 1000,
played as fast as it goes, each repeat measures, for both servers in turn (the order swapped
every repeat, so that both see the same load):

1. *viewed*: the page plays; it counts the frames it draws (frames per second), the server the
   attempts it simulates and the frames it sends;
2. *unwatched*: the same run with a websocket client that never acknowledges a frame (the
   server sends none after the first).

The ratio viewed / unwatched is taken pair by pair (a viewed run and the unwatched run right
after it) and the median reported: on a shared machine the absolute rates follow its load, the
ratios much less. Rates are timed on the server's clock (``stats.clock``) from the state that
answers "play" to the state that answers "pause", so the time the messages take to travel is
not counted as time played (the ratio on the client's clock, which counts it, is recorded too,
``ratio_client_wall``). "sim share" is the fraction of that time the server spends in the engine.
While the page watches, the CPU of the browser's processes (Chromium and Playwright's driver,
which gets every websocket frame through the DevTools protocol: a browser nobody drives spends
less) is recorded in cores, and over the whole run the CPU the machine's other processes used
(``other_cores``, the load the measurements shared the machine with; needs psutil).

At the largest L the page of now is also timed drawing fewer frames (``--paced``: its
acknowledgements held back, :data:`PACE`), which shows what the ratio owes to the frames drawn.

For scale, the bare engine in this process: :class:`LatticeStepper` advanced in chunks, with no
observation and no server.

    python benchmarks/bench_explore.py [--quick] [--seconds 4] [--repeats 3] [--L 1000]
                                       [--paced 15 10] [--before COMMIT]
                                       [--load-note "what else ran"]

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
import tempfile
import time
from pathlib import Path
from typing import Any

from websockets.sync.client import connect

import _machine
from schelling.explore import browser
from schelling.lattice import Lattice
from schelling.lattice.stepper import LatticeStepper

RHO = 0.2
#: the code of before: the commit before the frames were packed (its server and its page)
BEFORE = "3ce166a"

try:
    import psutil
except ImportError:  # pragma: no cover - the CPU columns are left out
    psutil = None


def setup_message(L: int) -> str:
    return json.dumps({"type": "setup", "model": "lattice",
                       "params": {"L": L, "rho": RHO, "seed": 1}})


def _cpu(pids: list[int]) -> float:
    """CPU seconds used so far by the processes ``pids`` (those still there)."""
    total = 0.0
    for pid in pids:
        try:
            t = psutil.Process(pid).cpu_times()
        except psutil.Error:
            continue
        total += t.user + t.system
    return total


def browser_pids(servers: list[int]) -> list[int]:
    """This process's descendants but the servers (and theirs): Chromium and its driver."""
    if psutil is None:
        return []
    skip = set(servers)
    for pid in servers:
        skip |= {c.pid for c in psutil.Process(pid).children(recursive=True)}
    return [c.pid for c in psutil.Process().children(recursive=True) if c.pid not in skip]


def _rates(s0: dict, s1: dict, wall: float) -> dict:
    clock = s1["clock"] - s0["clock"]
    return {"attempts_per_s": (s1["steps_run"] - s0["steps_run"]) / clock,
            "compute_share": (s1["compute_seconds"] - s0["compute_seconds"]) / clock,
            "frames_sent_per_s": (s1["frame"] - s0["frame"]) / clock,
            "seconds": clock, "client_attempts_per_s": (s1["steps_run"] - s0["steps_run"]) / wall}


def viewed(page, seconds: float, pids: list[int]) -> dict:
    """Play flat out with the page watching, after a second's warm-up."""
    def turn(kind: str) -> tuple[dict, int, float]:
        """Send play or pause; the stats of the state that answers it, the frames drawn."""
        page.evaluate(f'explorer.send({{type: "{kind}"}})')
        page.wait_for_function(("" if kind == "play" else "!") + "explorer.state.playing",
                               polling=10)
        return page.evaluate("[explorer.state.stats, explorer.framesDrawn, performance.now()]")

    turn("play")
    time.sleep(1.0)
    turn("pause")
    c0, w0 = _cpu(pids) if pids else 0.0, time.perf_counter()
    s0, f0, p0 = turn("play")
    time.sleep(seconds)
    s1, f1, p1 = turn("pause")
    w1 = time.perf_counter()
    out = _rates(s0, s1, w1 - w0)
    out["fps"] = (f1 - f0) / ((p1 - p0) / 1e3)
    out["browser_cores"] = (_cpu(pids) - c0) / (w1 - w0) if pids else None
    return out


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
        state(False, type="pause")
        w0 = time.perf_counter()
        s0 = state(True, type="play")["stats"]
        time.sleep(seconds)
        s1 = state(False, type="pause")["stats"]
        w1 = time.perf_counter()
    return _rates(s0, s1, w1 - w0)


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


#: ``schelling explore``, its sessions' stats stamped with the server's clock (``clock``) if
#: they are not already (the code of before was not): the rates are timed on that clock
LAUNCH = ("import sys, time\n"
          "from schelling.explore import session\n"
          "stats = session.Session.stats\n"
          "session.Session.stats = lambda self: {'clock': time.perf_counter(), **stats(self)}\n"
          "from schelling.cli import main\n"
          "sys.exit(main(sys.argv[1:]))\n")


def code_of(rev: str) -> tuple[Path, str]:
    """The package as it was at commit ``rev`` (``git archive``, into a folder of the temporary
    directory kept for the next run: its numba cache with it); (its src folder, the commit)."""
    root = Path(__file__).resolve().parent.parent
    commit = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", rev],
                            capture_output=True, text=True, check=True).stdout.strip()
    where = Path(tempfile.gettempdir()) / f"schelling-explore-{commit}"
    if not (where / "src" / "schelling").is_dir():
        where.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(["git", "-C", str(root), "archive", commit, "src"],
                                 capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", str(where)], input=archive, check=True)
    return where / "src", commit


def start_server(src: Path | None = None) -> tuple[subprocess.Popen, str]:
    """``schelling explore`` in a process of its own (the package at ``src``, if given)."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    if src is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(src), env.get("PYTHONPATH", "")]).rstrip(
            os.pathsep)
    proc = subprocess.Popen([sys.executable, "-c", LAUNCH, "explore", "--no-browser",
                             "--port", "0"], stdout=subprocess.PIPE, text=True, env=env)
    line = proc.stdout.readline()
    if not line.startswith("schelling explore: http"):
        proc.kill()
        raise SystemExit(f"the explorer did not start: {line!r}")
    return proc, line.split()[2]


def open_page(chromium, url: str, L: int):
    page = chromium.new_page(viewport={"width": 1400, "height": 1000})
    page.goto(url)
    page.wait_for_function("window.explorer && window.explorer.framesDrawn > 0", timeout=120e3)
    set_L(page, L)
    return page


#: the page's acknowledgements held back so that it draws at most ``window.benchPace`` frames a
#: second (0: as many as it can): what fewer frames would give (the page's ``send`` replaced)
PACE = """(() => { const sendNow = send; let last = 0; window.benchPace = 0;
  send = (m) => {
    if (m.type !== "ack" || !window.benchPace) return sendNow(m);
    const wait = Math.max(0, last + 1000 / window.benchPace - performance.now());
    setTimeout(() => { last = performance.now(); sendNow(m); }, wait);
  };
  return 0; })()"""


def set_L(page, L: int) -> None:
    page.evaluate(f"explorer.send({setup_message(L)})")
    page.wait_for_function(f"explorer.lastFrame && explorer.lastFrame.width === {L}",
                           timeout=120e3)  # the first set-up of a server compiles the kernels
    page.evaluate('explorer.send({type: "speed", value: 0})')


def summary(pairs: list[tuple[dict, dict]]) -> dict[str, Any]:
    """Medians over the viewed / unwatched pairs of one path."""
    med = statistics.median
    ratios = sorted(v["attempts_per_s"] / u["attempts_per_s"] for v, u in pairs)
    cores = [v["browser_cores"] for v, _ in pairs if v["browser_cores"] is not None]
    return {
        "fps": med([v["fps"] for v, _ in pairs]), "fps_all": [v["fps"] for v, _ in pairs],
        "frames_sent_per_s": med([v["frames_sent_per_s"] for v, _ in pairs]),
        "viewed_attempts_per_s": med([v["attempts_per_s"] for v, _ in pairs]),
        "unwatched_attempts_per_s": med([u["attempts_per_s"] for _, u in pairs]),
        "viewed_over_unwatched": med(ratios), "ratios": ratios,
        "ratio_client_wall": med([v["client_attempts_per_s"] / u["client_attempts_per_s"]
                                  for v, u in pairs]),
        "viewed_compute_share": med([v["compute_share"] for v, _ in pairs]),
        "unwatched_compute_share": med([u["compute_share"] for _, u in pairs]),
        "browser_cores": med(cores) if cores else None,
        "pairs": [{"viewed": v, "unwatched": u} for v, u in pairs]}


def measure(servers: dict[str, str], pages: dict, L: int, seconds: float, repeats: int,
            pids: list[int], paces: tuple[float, ...] = ()) -> dict:
    bits = {}
    for name, page in pages.items():
        set_L(page, L)
        bits[name] = page.evaluate("explorer.lastFrame.bits || 8")  # which code serves it
    pairs: dict[str, list] = {name: [] for name in servers}
    for r in range(repeats):
        order = list(servers) if r % 2 == 0 else list(servers)[::-1]
        for name in order:
            pairs[name].append((viewed(pages[name], seconds, pids),
                                unwatched(servers[name], L, seconds)))
    paced: dict[float, list] = {fps: [] for fps in paces}
    for _ in range(repeats if paces else 0):  # the page of now, drawing fewer frames
        for fps in paces:
            pages["now"].evaluate(f"window.benchPace = {fps}")
            paced[fps].append((viewed(pages["now"], seconds, pids),
                               unwatched(servers["now"], L, seconds)))
    pages["now"].evaluate("window.benchPace = 0")
    return {"L": L, "repeats": repeats, "bare_attempts_per_s": bare(L, seconds),
            "paths": {name: {"first_frame_bits": bits[name], **summary(p)}
                      for name, p in pairs.items()},
            "paced": [{"at_most_fps": fps, **summary(p)} for fps, p in paced.items()]}


class MachineLoad:
    """The CPU the machine's other processes use while the benchmark runs (psutil)."""

    def __init__(self) -> None:
        self.ok = psutil is not None
        if self.ok:
            self.t0, self.busy0, self.ours0 = time.perf_counter(), self._busy(), self._ours()

    @staticmethod
    def _busy() -> float:
        t = psutil.cpu_times()
        return sum(t) - t.idle - getattr(t, "iowait", 0.0)

    @staticmethod
    def _ours() -> float:
        me = psutil.Process()
        procs = [me, *me.children(recursive=True)]
        return sum(p.cpu_times().user + p.cpu_times().system for p in procs
                   if p.is_running())

    def other_cores(self, ours_end: float) -> float | None:
        """Cores used by the other processes on average (``ours_end``: our CPU at the end,
        read before our children went)."""
        if not self.ok:
            return None
        wall = time.perf_counter() - self.t0
        return (self._busy() - self.busy0 - (ours_end - self.ours0)) / wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="2 s per measurement, one repeat")
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--repeats", type=int, default=3,
                    help="viewed / unwatched pairs per L and path, alternated (default 3)")
    ap.add_argument("--L", type=int, nargs="+", default=[200, 500, 1000])
    ap.add_argument("--load-note", default="", help="what else ran on the machine meanwhile")
    ap.add_argument("--paced", type=float, nargs="*", default=[15, 10],
                    help="at the largest L, also the page of now drawing at most these frames "
                         "a second (default 15 10; none: leave out)")
    ap.add_argument("--before", default=BEFORE,
                    help=f"the commit whose explorer is timed as 'before' (default {BEFORE})")
    args = ap.parse_args()
    _machine.start()
    seconds, repeats = (2.0, 1) if args.quick else (args.seconds, args.repeats)
    if not browser.available():
        raise SystemExit(f"needs Playwright and Chromium at {browser.CHROMIUM}")
    from playwright.sync_api import sync_playwright

    load_before = os.getloadavg()
    machine = MachineLoad()
    before_src, before_commit = code_of(args.before)
    procs, urls = {}, {}
    try:
        for name, src in (("before", before_src), ("now", None)):
            procs[name], urls[name] = start_server(src)
        with sync_playwright() as pw:
            chromium = browser.launch(pw)
            pages = {name: open_page(chromium, url, args.L[0]) for name, url in urls.items()}
            pages["now"].evaluate(PACE)
            pids = browser_pids([p.pid for p in procs.values()])
            rows = [measure(urls, pages, L, seconds, repeats, pids,
                            tuple(args.paced) if L == max(args.L) else ()) for L in args.L]
            ours = MachineLoad._ours() if machine.ok else 0.0
            chromium.close()
    finally:
        for proc in procs.values():
            proc.send_signal(signal.SIGINT)
        for proc in procs.values():
            proc.wait(15)
    load = (load_before, os.getloadavg())
    other = machine.other_cores(ours)
    print("medians of the viewed / unwatched pairs (ratio range in brackets); before -> now")
    print(f"{'L':>5} {'path':>7} {'fps':>6} {'sent/s':>7} {'viewed/s':>10} {'unwatched/s':>12} "
          f"{'ratio':>17} {'browser':>8} {'sim share viewed/unwatched':>27}")
    for r in rows:
        for name, p in r["paths"].items():
            rng = f"[{p['ratios'][0]:.2f}-{p['ratios'][-1]:.2f}]"
            cores = "" if p["browser_cores"] is None else f"{p['browser_cores']:.2f}"
            print(f"{r['L']:5d} {name:>7} {p['fps']:6.1f} {p['frames_sent_per_s']:7.1f} "
                  f"{p['viewed_attempts_per_s']:10.3g} {p['unwatched_attempts_per_s']:12.3g} "
                  f"{p['viewed_over_unwatched']:5.2f} {rng:>11} {cores:>8} "
                  f"{p['viewed_compute_share']:13.2f} / {p['unwatched_compute_share']:.2f}")
        for p in r["paced"]:
            rng = f"[{p['ratios'][0]:.2f}-{p['ratios'][-1]:.2f}]"
            print(f"{'':5} {'now <=' + format(p['at_most_fps'], 'g'):>7} {p['fps']:6.1f} "
                  f"{p['frames_sent_per_s']:7.1f} {p['viewed_attempts_per_s']:10.3g} "
                  f"{p['unwatched_attempts_per_s']:12.3g} {p['viewed_over_unwatched']:5.2f} "
                  f"{rng:>11} {p['browser_cores'] or 0:8.2f} "
                  f"{p['viewed_compute_share']:13.2f} / {p['unwatched_compute_share']:.2f}")
        print(f"{'':5} engine alone {r['bare_attempts_per_s']:.3g} attempts/s")
    print(f"load average (1, 5, 15 min) before {load[0]}, after {load[1]} on {os.cpu_count()} "
          "cores" + ("" if other is None else f"; other processes used {other:.2f} cores"))
    out = Path(__file__).parent / "results" / "bench_explore.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps({"machine": _machine.describe(), "load_average": load,
                               "other_cores": other, "load_note": args.load_note,
                               "seconds": seconds, "rho": RHO,
                               "paths": {"before": f"the explorer at commit {before_commit}",
                                         "now": "this checkout's explorer"},
                               "rows": rows}, indent=2))
    print(f"written to {out}")


if __name__ == "__main__":
    main()
