"""Sweep overhead per task, and the speed-up with 2 workers.

Overhead: a sweep of tiny tasks (``test.random_walk`` with 10 steps, microseconds of
work) against calling the same adapter directly in a loop. The difference per task
is what the sweep machinery costs: deriving the task's seed, running it through the
backend, writing its file atomically, the progress accounting. Measured in-process
(``--workers 1``), on 2 local worker processes and on a dask LocalCluster with 2
workers (both including their start-up, amortised over the tasks).

Speed-up: CPU-bound tasks (random walks of a few million steps, ~0.1 s each) on 1
and on 2 local workers, and on a dask LocalCluster with 2 workers; with and without
the backend's start-up (a sweep of one tiny task on it).

    python benchmarks/bench_sweep.py [--tasks 2000] [--heavy 96]

Prints a table and writes benchmarks/results/bench_sweep.json.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

# the test kinds live with the tests; every process of a sweep finds them the same way
PLUGINS = str(Path(__file__).resolve().parents[1] / "tests" / "plugins")
sys.path.insert(0, PLUGINS)
os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (PLUGINS, os.environ.get("PYTHONPATH"))
                                           if p)
os.environ["SCHELLING_SWEEP_PLUGINS"] = "schelling_test_kinds"

import _machine  # noqa: E402
from schelling.seeds import task_seed  # noqa: E402
from schelling.sweep import SweepSpec, get_kind, run  # noqa: E402


def spec(n_tasks: int, n_steps: int, seed: int = 1) -> SweepSpec:
    return SweepSpec.from_dict({
        "sweep": {"kind": "test.random_walk", "seed": seed, "replicates": n_tasks},
        "fixed": {"n_steps": n_steps},
    })


def direct(n_tasks: int, n_steps: int, seed: int = 1) -> float:
    """Call the adapter directly n_tasks times, with the same seeds: seconds."""
    kind = get_kind("test.random_walk")
    params = {"n_steps": n_steps}
    seeds = [task_seed(seed, params, r) for r in range(n_tasks)]
    full = kind.resolve(params)
    t0 = time.perf_counter()
    for s in seeds:
        kind.adapter(full, s)
    return time.perf_counter() - t0


def through_sweep(n_tasks: int, n_steps: int, **backend) -> float:
    root = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    try:
        t0 = time.perf_counter()
        result = run(spec(n_tasks, n_steps), root / "out", progress=False, **backend)
        elapsed = time.perf_counter() - t0
        assert result.done == n_tasks, result.summary()
        return elapsed
    finally:
        shutil.rmtree(root, ignore_errors=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--tasks", type=int, default=2000, help="tiny tasks for the overhead")
    parser.add_argument("--heavy", type=int, default=96, help="CPU-bound tasks for the speed-up")
    parser.add_argument("--heavy-steps", type=int, default=3_000_000)
    args = parser.parse_args()
    _machine.start()

    n, steps = args.tasks, 10
    t_direct = direct(n, steps)
    through_sweep(2, steps, workers=2)  # launch the forkserver once, outside the timings
    rows = []
    for label, backend in [("in-process (--workers 1)", {"workers": 1}),
                           ("2 local processes", {"workers": 2}),
                           ("dask LocalCluster, 2 workers", {"scheduler": "local", "workers": 2})]:
        t = through_sweep(n, steps, **backend)
        # start-up and shut-down: a sweep of one task (after the main run, so that both
        # find the forkserver running; its one-time launch, ~0.5 s, is in neither)
        startup = through_sweep(1, steps, **backend)
        rows.append({"backend": label, "tasks": n, "seconds": t, "startup_seconds": startup,
                     "per_task_ms": 1e3 * t / n,
                     "overhead_per_task_ms": 1e3 * (t - t_direct) / n,
                     "overhead_per_task_without_startup_ms":
                         1e3 * (t - startup - t_direct) / (n - 1)})

    h, hs = args.heavy, args.heavy_steps
    direct(1, hs)  # the first call compiles the task's kernel: not counted
    t_one = direct(3, hs) / 3
    speed = []
    for label, backend in [("1 worker (in-process)", {"workers": 1}),
                           ("2 local processes", {"workers": 2}),
                           ("dask LocalCluster, 2 workers", {"scheduler": "local", "workers": 2})]:
        t = through_sweep(h, hs, **backend)
        startup = through_sweep(1, 10, **backend)  # start-up and shut-down of the backend
        speed.append({"backend": label, "tasks": h, "seconds": t, "startup_seconds": startup})
    base = speed[0]
    for row in speed:
        row["speedup"] = base["seconds"] / row["seconds"]
        row["speedup_without_startup"] = ((base["seconds"] - base["startup_seconds"])
                                          / (row["seconds"] - row["startup_seconds"]))

    print(f"direct call of the adapter: {1e3 * t_direct / n:.3f} ms per tiny task ({n} tasks)")
    print(f"{'backend':32s} {'tasks':>6s} {'total s':>8s} {'start-up s':>11s} {'ms/task':>8s} "
          f"{'overhead ms':>12s} {'w/o start-up':>13s}")
    for r in rows:
        print(f"{r['backend']:32s} {r['tasks']:6d} {r['seconds']:8.2f} "
              f"{r['startup_seconds']:11.2f} {r['per_task_ms']:8.3f} "
              f"{r['overhead_per_task_ms']:12.3f} "
              f"{r['overhead_per_task_without_startup_ms']:13.3f}")
    print(f"\nspeed-up, {h} CPU-bound tasks of {t_one:.3f} s each (called directly):")
    print(f"{'backend':32s} {'total s':>8s} {'start-up s':>11s} {'speed-up':>9s} "
          f"{'without start-up':>17s}")
    for r in speed:
        print(f"{r['backend']:32s} {r['seconds']:8.2f} {r['startup_seconds']:11.2f} "
              f"{r['speedup']:9.2f} {r['speedup_without_startup']:17.2f}")

    out = Path(__file__).parent / "results" / "bench_sweep.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps({
        "machine": _machine.describe(),
        "direct_per_task_ms": 1e3 * t_direct / n,
        "overhead": rows,
        "heavy_task_seconds": t_one,
        "speedup": speed,
    }, indent=2))
    print(f"\nload average (1 min) at the end: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"written {out}")


if __name__ == "__main__":
    main()
