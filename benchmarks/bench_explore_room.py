"""The explorer serving a room: many tabs playing at once, before and after its room limits.

A classroom opens ``schelling explore --host 0.0.0.0`` on thirty laptops. Here N websocket
clients (the ``websockets`` library, on loopback) each set up the lattice (twin rule,
rho = 0.2) at L = 200 or L = 1000, play it as fast as it goes and acknowledge every frame at
once, as a page that draws instantly would. Measured, for the server as it was (commit
``--baseline``, extracted with ``git archive`` into a temporary directory) and as it is now,
one after the other for each L so that both see the same machine:

* frames per tab per second over ``--seconds`` (the slowest tab, the median tab) and the
  longest wait between two frames of any tab;
* a newcomer's first frame: a new tab opens while the others play; the time from its connect
  to its first frame (median and worst of ``--newcomers``), and how many frames the others got
  meanwhile;
* the server's memory (the peak RSS of its process) and, where the server reports it, the
  bytes all the films hold at the end, against the budget (``--memory`` passed to the server
  now, so that it binds within the run);
* the cap (now only): with ``--max-sessions N + 1``, one more tab fits, the next is told the
  explorer is full, and the N playing tabs keep getting frames meanwhile.

Every loop is bounded by a deadline; the clients stop by themselves. The server runs in a
process of its own; the clients share the machine with it, as they would not in a room (there,
thirty laptops draw), so the absolute rates are low and the comparison is what counts.

    python benchmarks/bench_explore_room.py [--quick] [--clients 30] [--seconds 5]

Prints a table; writes benchmarks/results/explore_room.json.
"""

from __future__ import annotations

import argparse
import asyncio
import itertools
import json
import os
import platform
import statistics
import subprocess
import sys
import tarfile
import tempfile
import threading
import time
from pathlib import Path

from websockets.asyncio.client import connect

import _machine

ROOT = Path(__file__).resolve().parent.parent
RHO = 0.2
FRAME = 1


def machine() -> dict:
    cpu = ""
    try:
        cpu = next(ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo")
                   if ln.startswith("model name"))
    except (OSError, StopIteration):
        pass
    import numba

    import schelling
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                            capture_output=True, text=True).stdout.strip()
    return {"platform": platform.platform(), "processor": cpu or platform.processor(),
            "cores": os.cpu_count(), "python": platform.python_version(),
            "numba": numba.__version__, "schelling": schelling.__version__, "commit": commit,
            "memory_total_mb": os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") / 2**20}


def baseline_tree(rev: str) -> Path:
    """The package at ``rev``, extracted once into the temporary directory (kept, so that its
    numba cache is kept too)."""
    full = subprocess.run(["git", "rev-parse", rev], cwd=ROOT, capture_output=True, text=True,
                          check=True).stdout.strip()
    where = Path(tempfile.gettempdir()) / f"schelling-explore-baseline-{full[:12]}"
    if not (where / "src" / "schelling").is_dir():
        where.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(["git", "archive", "--format=tar", full, "src"], cwd=ROOT,
                                 capture_output=True, check=True).stdout
        tar_path = where / "src.tar"
        tar_path.write_bytes(archive)
        with tarfile.open(tar_path) as tar:
            tar.extractall(where, filter="data")
        tar_path.unlink()
    return where / "src"


class Server:
    """``schelling explore`` in a process of its own, its peak RSS sampled."""

    def __init__(self, src: Path | None, extra: list[str]) -> None:
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        if src is not None:
            env["PYTHONPATH"] = str(src)
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "schelling.cli", "explore", "--no-browser", "--port", "0",
             *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        line = self.proc.stdout.readline()
        if not line.startswith("schelling explore: http"):
            self.proc.kill()
            raise SystemExit(f"the explorer did not start: {line!r} {self.proc.stderr.read()}")
        self.url = line.split()[2].replace("http://", "ws://").split("?")[0] + "ws"
        self.peak_rss = 0
        self._stop = False
        self._sampler = threading.Thread(target=self._sample, daemon=True)
        self._sampler.start()

    def rss(self) -> int:
        try:
            with open(f"/proc/{self.proc.pid}/status") as f:
                return next(int(ln.split()[1]) * 1024 for ln in f if ln.startswith("VmRSS"))
        except (OSError, StopIteration):
            return 0

    def _sample(self) -> None:
        while not self._stop:
            self.peak_rss = max(self.peak_rss, self.rss())
            time.sleep(0.2)

    def stop(self) -> float:
        """SIGTERM; the seconds it took to exit."""
        self._stop = True
        start = time.perf_counter()
        self.proc.terminate()
        try:
            self.proc.wait(15)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        return time.perf_counter() - start


class Tab:
    """One client: sets up L, plays flat out, acknowledges every frame at once."""

    def __init__(self, url: str, L: int | None) -> None:
        self.url, self.L = url, L
        self.times: list[float] = []  # arrival of each frame of its own run, while playing
        self.connected = self.first_frame = None
        self.full: str | None = None
        self.closed_code: int | None = None
        self.last_stats: dict | None = None
        self.run = None
        self.stop = asyncio.Event()
        self.paused = asyncio.Event()  # it has paused, at the end
        self.report = asyncio.Event()  # every tab has paused: ask for the film's size now

    async def play(self, deadline: float) -> None:
        try:
            async with connect(self.url, max_size=2**24, compression=None,
                               open_timeout=30, close_timeout=2) as ws:
                self.connected = time.perf_counter()
                await self._talk(ws, deadline)
        except Exception as err:  # a closed or refused connection ends this tab
            self.closed_code = getattr(getattr(err, "rcvd", None), "code", -1)

    async def _talk(self, ws, deadline: float) -> None:
        if self.L is not None:
            await ws.send(json.dumps({"type": "setup", "model": "lattice",
                                      "params": {"L": self.L, "rho": RHO, "seed": 1}}))
            await ws.send('{"type": "speed", "value": 0}')
        while not self.stop.is_set() and time.perf_counter() < deadline:
            try:
                msg = await asyncio.wait_for(ws.recv(), 0.2)
            except TimeoutError:
                continue  # look at the stop and the deadline again
            now = time.perf_counter()
            if isinstance(msg, str):
                obj = json.loads(msg)
                if obj["type"] == "full":
                    self.full = obj["message"]
                elif obj["type"] == "state":
                    self.last_stats = obj.get("stats")
                    if self.L is not None and obj["params"].get("L") == self.L \
                            and self.run is None:
                        self.run = obj["run"]
                        await ws.send('{"type": "play"}')
                continue
            n = int.from_bytes(msg[1:5], "little")
            head = json.loads(msg[5:5 + n])
            if msg[0] != FRAME:
                continue
            if self.first_frame is None:
                self.first_frame = now
            if head["run"] == self.run and head["stats"]["playing"]:
                self.times.append(now)
            self.last_stats = head["stats"]
            await ws.send(json.dumps({"type": "ack", "frame": head["frame"]}))
        if self.L is not None:  # pause; once every tab has, the film's size
            await self._state(ws, '{"type": "pause"}')
            self.paused.set()
            try:
                await asyncio.wait_for(self.report.wait(), 30)
            except TimeoutError:
                return
            self.last_stats = await self._state(ws, '{"type": "speed", "value": 0}')

    async def _state(self, ws, message: str) -> dict | None:
        """Send ``message``; the stats of the state that answers it (frames acknowledged)."""
        await ws.send(message)
        end = time.perf_counter() + 10
        while time.perf_counter() < end:
            try:
                msg = await asyncio.wait_for(ws.recv(), 10)
            except TimeoutError:
                break
            if isinstance(msg, str) and json.loads(msg)["type"] == "state":
                return json.loads(msg)["stats"]
            if not isinstance(msg, str):
                head = json.loads(msg[5:5 + int.from_bytes(msg[1:5], "little")])
                await ws.send(json.dumps({"type": "ack", "frame": head["frame"]}))
        return None


def frames_between(tabs: list[Tab], t0: float, t1: float) -> list[int]:
    return [sum(t0 <= x < t1 for x in tab.times) for tab in tabs]


async def newcomer(url: str, budget_s: float) -> tuple[float | None, float, float]:
    """Open a tab that only greets; the seconds to its first frame, and its window."""
    tab = Tab(url, None)
    t0 = time.perf_counter()
    task = asyncio.create_task(tab.play(t0 + budget_s))
    while tab.first_frame is None and time.perf_counter() < t0 + budget_s and not task.done():
        await asyncio.sleep(0.005)
    t1 = time.perf_counter()
    tab.stop.set()
    await asyncio.wait_for(task, 10)
    return (tab.first_frame - t0 if tab.first_frame else None), t0, t1


async def room(url: str, L: int, clients: int, seconds: float, newcomers: int,
               cap_check: bool) -> dict:
    deadline = time.perf_counter() + 60 + 3 * seconds + 15 * newcomers
    tabs = [Tab(url, L) for _ in range(clients)]
    tasks = [asyncio.create_task(t.play(deadline)) for t in tabs]
    # warm-up: every tab has played at least two frames of its run (bounded)
    warm_end = time.perf_counter() + 60
    while time.perf_counter() < warm_end and min(len(t.times) for t in tabs) < 2:
        await asyncio.sleep(0.1)
    await asyncio.sleep(1.0)
    t0 = time.perf_counter()
    await asyncio.sleep(seconds)
    t1 = time.perf_counter()
    counts = frames_between(tabs, t0, t1)
    gaps = []
    for t in tabs:
        inside = [x for x in t.times if t0 <= x < t1]
        marks = [t0, *inside, t1]
        gaps.append(max(b - a for a, b in itertools.pairwise(marks)))
    firsts, during = [], []
    for _ in range(newcomers):
        wait, n0, n1 = await newcomer(url, 20.0)
        firsts.append(wait)
        during.append(statistics.median(frames_between(tabs, n0, n1)))
        await asyncio.sleep(0.5)
    cap = None
    if cap_check:
        fits, extra = Tab(url, None), Tab(url, None)
        c0 = time.perf_counter()
        fit_task = asyncio.create_task(fits.play(c0 + 10))
        while fits.first_frame is None and time.perf_counter() < c0 + 10:
            await asyncio.sleep(0.01)
        await extra.play(time.perf_counter() + 10)
        c1 = time.perf_counter()
        fits.stop.set()
        await asyncio.wait_for(fit_task, 10)
        cap = {"one_more_fits": fits.first_frame is not None,
               "next_told_full": extra.full is not None and extra.first_frame is None,
               "full_message": extra.full,
               "playing_tabs_got_frames_meanwhile": min(frames_between(tabs, c0, c1 + 0.5))}
        cap["holds"] = cap["one_more_fits"] and cap["next_told_full"]
    for t in tabs:
        t.stop.set()
    end = time.perf_counter() + 30
    while time.perf_counter() < end and not all(t.paused.is_set() or task.done()
                                                for t, task in zip(tabs, tasks, strict=True)):
        await asyncio.sleep(0.05)
    for t in tabs:
        t.report.set()
    await asyncio.wait_for(asyncio.gather(*tasks), 60)
    films = [t.last_stats.get("film_bytes") for t in tabs if t.last_stats]
    if len(films) < len(tabs):
        films.append(None)  # a tab did not report
    fps = [c / (t1 - t0) for c in counts]
    ok = [f for f in firsts if f is not None]
    return {"L": L, "clients": clients, "seconds": t1 - t0,
            "fps_min": min(fps), "fps_median": statistics.median(fps), "fps_all": fps,
            "longest_gap_s": max(gaps), "starved_tabs": sum(c == 0 for c in counts),
            "newcomer_first_frame_s": firsts,
            "newcomer_median_s": statistics.median(ok) if ok else None,
            "newcomer_worst_s": max(ok) if len(ok) == len(firsts) else None,
            "others_frames_while_newcomer_waited": during,
            "films_bytes": sum(films) if films and None not in films else None,
            "cap": cap}


async def model_b_setup(url: str, L: int, clients: int) -> dict:
    """``clients`` tabs play; one more sets Model B up (its default run, computed whole). The
    longest wait for a frame of any player while it does, and the set-up's own time."""
    tabs = [Tab(url, L) for _ in range(clients)]
    tasks = [asyncio.create_task(t.play(time.perf_counter() + 120)) for t in tabs]
    end = time.perf_counter() + 60
    while time.perf_counter() < end and min(len(t.times) for t in tabs) < 3:
        await asyncio.sleep(0.1)
    async with connect(url, max_size=2**24, compression=None, open_timeout=30) as ws:
        while not isinstance(await asyncio.wait_for(ws.recv(), 30), bytes):
            pass
        await ws.send(json.dumps({"type": "setup", "model": "ring", "params": {}}))
        t0 = time.perf_counter()
        while True:
            msg = await asyncio.wait_for(ws.recv(), 60)
            if isinstance(msg, str) and json.loads(msg)["type"] == "state":
                break
        t1 = time.perf_counter()
    for t in tabs:
        t.stop.set()
        t.report.set()
    await asyncio.wait_for(asyncio.gather(*tasks), 60)
    gaps = []
    for t in tabs:
        marks = [t0, *[x for x in t.times if t0 <= x < t1], t1]
        gaps.append(max(b - a for a, b in itertools.pairwise(marks)))
    return {"L": L, "clients": clients, "setup_s": t1 - t0, "players_longest_gap_s": max(gaps)}


def measure_model_b(variant: str, src: Path | None, args: argparse.Namespace) -> dict:
    server = Server(src, [])
    try:
        row = asyncio.run(model_b_setup(server.url, 200, args.model_b_clients))
    finally:
        server.stop()
    row["variant"] = variant
    return row


def measure(variant: str, src: Path | None, L: int, args: argparse.Namespace) -> dict:
    extra = []
    if variant == "now":
        extra = ["--max-sessions", str(args.clients + 1), "--memory", args.memory]
    server = Server(src, extra)
    time.sleep(0.5)
    idle_rss = server.rss()
    try:
        row = asyncio.run(room(server.url, L, args.clients, args.seconds, args.newcomers,
                               cap_check=variant == "now"))
    finally:
        peak = server.peak_rss
        stop_s = server.stop()
    row.update(variant=variant, server_args=extra, sigterm_exit_s=stop_s,
               exit_code=server.proc.returncode, peak_rss_mb=peak / 2**20,
               idle_rss_mb=idle_rss / 2**20)
    if variant == "now":
        from schelling.explore.limits import parse_size

        budget = parse_size(args.memory)
        row["budget_bytes"] = budget
        row["budget_holds"] = row["films_bytes"] is not None and row["films_bytes"] <= budget
    return row


def show(rows: list[dict]) -> None:
    def f(v, fmt):
        return "-" if v is None else format(v, fmt)

    print(f"{'L':>5} {'server':>8} {'fps/tab min':>11} {'median':>7} {'longest gap':>11} "
          f"{'newcomer med':>12} {'worst':>6} {'others meanwhile':>16} {'RSS MB':>11} "
          f"{'films MB':>8} {'budget':>7} {'cap':>5} {'SIGTERM s':>9}")
    for r in rows:
        cap = "-" if r["cap"] is None else ("holds" if r["cap"]["holds"] else "FAILS")
        budget = "-" if "budget_holds" not in r else ("holds" if r["budget_holds"] else "FAILS")
        films = None if r["films_bytes"] is None else r["films_bytes"] / 2**20
        print(f"{r['L']:5d} {r['variant']:>8} {r['fps_min']:11.2f} {r['fps_median']:7.2f} "
              f"{r['longest_gap_s']:10.2f}s {f(r['newcomer_median_s'], '11.2f')}s "
              f"{f(r['newcomer_worst_s'], '5.2f')}s "
              f"{statistics.median(r['others_frames_while_newcomer_waited']):16.1f} "
              f"{r['idle_rss_mb']:4.0f}->{r['peak_rss_mb']:5.0f} {f(films, '8.1f')} "
              f"{budget:>7} {cap:>5} {r['sigterm_exit_s']:9.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--clients", type=int, default=30)
    ap.add_argument("--sizes", type=int, nargs="+", default=[200, 1000])
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--newcomers", type=int, default=3)
    ap.add_argument("--memory", default="64MB",
                    help="the films' budget given to the server now (default 64MB, so that it "
                    "binds within the run)")
    ap.add_argument("--baseline", default="0816dc3",
                    help="the commit of the server before (default 0816dc3)")
    ap.add_argument("--only-now", action="store_true", help="skip the server before")
    ap.add_argument("--quick", action="store_true", help="8 clients, 3 s, one newcomer")
    ap.add_argument("--model-b-clients", type=int, default=10,
                    help="players while a tab sets Model B up (0: skip that part)")
    args = ap.parse_args()
    _machine.start()
    if args.quick:
        args.clients, args.seconds, args.newcomers = 8, 3.0, 1
    variants = [("now", None)]
    if not args.only_now:
        variants.insert(0, ("before", baseline_tree(args.baseline)))
    load_before = os.getloadavg()
    rows = []
    for L in args.sizes:
        for variant, src in variants:
            print(f"L = {L}, {args.clients} tabs, server {variant} ...", flush=True)
            rows.append(measure(variant, src, L, args))
    model_b = [measure_model_b(variant, src, args) for variant, src in variants] \
        if args.model_b_clients else []
    load = (load_before, os.getloadavg())
    print(f"{args.clients} tabs playing flat out (lattice, twin, rho = {RHO}); "
          f"fps over {args.seconds:g} s; films' budget now {args.memory}")
    show(rows)
    for r in model_b:
        print(f"a tab sets Model B up while {r['clients']} play at L = 200, server "
              f"{r['variant']}: set-up {r['setup_s']:.2f} s, the players' longest wait for a "
              f"frame {r['players_longest_gap_s']:.2f} s")
    print(f"load average (1, 5, 15 min) before {load[0]}, after {load[1]} on {os.cpu_count()} "
          "cores")
    out = ROOT / "benchmarks" / "results" / "explore_room.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps({"machine": {**machine(), **_machine.describe()},
                               "load_average": load,
                               "baseline": args.baseline, "rho": RHO, "args": vars(args),
                               "rows": rows, "model_b_setup": model_b}, indent=2))
    print(f"written to {out}")


if __name__ == "__main__":
    main()
