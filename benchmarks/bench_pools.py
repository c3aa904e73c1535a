"""The figures' parallel work on the sweep runner's pool against the pool they had before.

Fig. 4's tasks (and Fig. 1's) used to run on a ``ProcessPoolExecutor`` of their own (the
platform's default start method, ``fork`` on Linux); they now run through
:func:`schelling.sweep.runners.map_calls`: by default the platform's start method too, or, as
for sweeps, ``forkserver`` workers that start from a server with the modules imported. The pools
run the same calls here, side by side in one run: Model B simulations (one per seed), and the
same results come back from each (checked).

    python benchmarks/bench_pools.py [--tasks 8] [--workers 2]

Prints a table and writes ``benchmarks/results/bench_pools.json`` (machine described).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import _machine
from schelling.sweep.runners import map_calls


def ring_run(seed: int) -> float:
    """One Model B run (N = 50 patches of K = 100, t = 100): its final <|zeta|>."""
    from schelling import Ring

    ens = Ring(50, 0.45, 0.1).simulate(100, 0.1, 100.0, replicates=1, seed=seed)
    return float(ens.zeta_abs_mean.values[0, -1])


def own_pool(seeds: list[int], workers: int) -> dict[int, float]:
    """The pool the figures had: a ProcessPoolExecutor with the default start method."""
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return dict(zip(seeds, pool.map(ring_run, seeds), strict=True))


def runner_pool(seeds: list[int], workers: int) -> dict[int, float]:
    """The sweep runner's pool for plain calls (the platform's start method, as the figures)."""
    calls = [{"seed": s} for s in seeds]
    return {seeds[i]: r for i, r in map_calls(ring_run, calls, workers=workers)}


def runner_forkserver(seeds: list[int], workers: int) -> dict[int, float]:
    """The sweep runner's pool with the sweeps' start method (forkserver)."""
    calls = [{"seed": s} for s in seeds]
    return {seeds[i]: r for i, r in map_calls(ring_run, calls, workers=workers,
                                               start_method="forkserver")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tasks", type=int, default=8)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    _machine.start()
    seeds = list(range(1, args.tasks + 1))
    ring_run(0)  # compile (cache) the kernel once, outside the timings

    t0 = time.perf_counter()
    serial = {s: ring_run(s) for s in seeds}
    t_serial = time.perf_counter() - t0
    rows = [{"pool": "in this process, one by one", "seconds": t_serial}]
    for label, fn in (("own ProcessPoolExecutor (default: fork)", own_pool),
                      ("sweep runner map_calls (default: fork)", runner_pool),
                      ("sweep runner map_calls, forkserver", runner_forkserver)):
        t0 = time.perf_counter()
        got = fn(seeds, args.workers)
        seconds = time.perf_counter() - t0
        if got != serial:
            raise SystemExit(f"{label}: results differ from the serial run")
        rows.append({"pool": label, "seconds": seconds})
    for row in rows:
        row["speedup_vs_serial"] = t_serial / row["seconds"]
    own, runner, server = rows[1]["seconds"], rows[2]["seconds"], rows[3]["seconds"]

    print(f"{args.tasks} Model B runs, {args.workers} workers (results identical: checked)")
    print(f"{'pool':40s} {'seconds':>8s} {'vs serial':>10s}")
    for row in rows:
        print(f"{row['pool']:40s} {row['seconds']:8.2f} {row['speedup_vs_serial']:10.2f}")
    print(f"sweep runner / own pool: {runner / own:.2f}; with forkserver: {server / own:.2f}")
    out = Path(__file__).parent / "results" / "bench_pools.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps({
        "machine": _machine.describe(),
        "tasks": args.tasks, "workers": args.workers, "rows": rows,
        "runner_over_own_pool": runner / own, "forkserver_over_own_pool": server / own,
    }, indent=2))
    print(f"load average (1 min) at the end: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"written {out}")


if __name__ == "__main__":
    main()
