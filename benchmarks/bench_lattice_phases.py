"""What a point of the lattice phase diagram costs, and where the time goes.

For one run of the gauvin rule (free edges, T = 1/2, rho = 0.1 and 0.3: a segregating city,
the expensive kind) on L x L lattices, side by side in one process:

1. the simulation alone (``Lattice.simulate`` recording only at t = 0 and t_max), per unit of
   time;
2. the same run recording every 20 units, as the diagram does (the engine computes s with its
   union-find kernel and x at each record): the recording overhead;
3. one evaluation of s by the engine's kernel (``_kernels.cluster_sum_squares``) and by the
   readable NumPy/scipy version (``observables.segregation_coefficient``: ``ndimage.label``
   plus the periodic merge), and one ``scipy.ndimage.label`` alone;
4. the whole task of the sweep (``phases.run_regime``: simulate, classify, unlike pairs of
   the final city).

Ratios: s per record against the simulation of the 20 time units between records. Timings are
process CPU time (medians of repeats), so a busy machine disturbs them less.

    python benchmarks/bench_lattice_phases.py [--quick]

Prints a table; writes benchmarks/results/bench_lattice_phases.json.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np
from scipy import ndimage

import _machine
from schelling.lattice import Lattice, segregation_coefficient
from schelling.lattice import _kernels as K
from schelling.studies import lattice_phases as phases

FOUR = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]])


def cpu(func, repeats: int) -> float:
    """Median CPU seconds of ``func()`` over ``repeats`` calls."""
    times = []
    for _ in range(repeats):
        start = time.process_time()
        func()
        times.append(time.process_time() - start)
    return statistics.median(times)


def measure(L: int, rho: float, t_max: float, repeats: int) -> dict:
    lat = Lattice(L, T=0.5, rule="gauvin", boundary="free")
    lat.simulate(rho, 1.0, seed=0, progress=False)  # compile / load the kernels
    bare = cpu(lambda: lat.simulate(rho, t_max, seed=1, record_every=t_max, progress=False),
               repeats)
    recorded = cpu(lambda: lat.simulate(rho, t_max, seed=1, record_every=20.0,
                                        progress=False), repeats)
    task = cpu(lambda: phases.run_regime(lat, rho, t_max, seed=1, record_every=20.0), repeats)
    ens = lat.simulate(rho, t_max, seed=1, record_every=t_max, progress=False)
    grid = ens.data["final"].values[0]
    flat = np.ascontiguousarray(grid.ravel())
    n_calls = max(20, 200_000 // (L * L))
    kernel_s = cpu(lambda: [K.cluster_sum_squares(flat, L, False) for _ in range(n_calls)],
                   repeats) / n_calls
    numpy_s = cpu(lambda: [segregation_coefficient(lat, grid) for _ in range(n_calls // 10)],
                  repeats) / (n_calls // 10)
    label = cpu(lambda: [ndimage.label(grid == 1, structure=FOUR) for _ in range(n_calls)],
                repeats) / n_calls
    per_unit = bare / t_max
    records = t_max / 20.0
    return {"L": L, "rho": rho, "t_max": t_max, "simulate_seconds": bare,
            "simulate_seconds_per_unit": per_unit, "recorded_seconds": recorded,
            "recording_overhead": recorded / bare - 1.0, "task_seconds": task,
            "task_overhead": task / bare - 1.0, "s_kernel_seconds": kernel_s,
            "s_numpy_scipy_seconds": numpy_s, "ndimage_label_seconds": label,
            "s_kernel_vs_20_units": kernel_s / (20.0 * per_unit),
            "s_numpy_vs_20_units": numpy_s / (20.0 * per_unit),
            "records": records}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="smaller and fewer runs")
    args = parser.parse_args()
    _machine.start()
    sizes = (30, 50) if args.quick else (30, 50, 100, 200)
    repeats = 3 if args.quick else 5
    t_max = 200.0 if args.quick else 1000.0
    rows = [measure(L, rho, t_max, repeats) for L in sizes for rho in (0.1, 0.3)]
    print(f"{'L':>4} {'rho':>5} {'sim s/unit':>11} {'rec. ovh':>9} {'task ovh':>9} "
          f"{'s kernel':>10} {'s numpy':>10} {'label':>10} {'s/20 units':>11}")
    for r in rows:
        print(f"{r['L']:4d} {r['rho']:5.2f} {r['simulate_seconds_per_unit']:11.2e} "
              f"{r['recording_overhead']:9.1%} {r['task_overhead']:9.1%} "
              f"{r['s_kernel_seconds']:10.2e} {r['s_numpy_scipy_seconds']:10.2e} "
              f"{r['ndimage_label_seconds']:10.2e} {r['s_kernel_vs_20_units']:11.2e}")
    out = Path(__file__).parent / "results" / "bench_lattice_phases.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"machine": _machine.describe(), "quick": args.quick, "rows": rows},
                              indent=2))
    print(f"written {out}")


if __name__ == "__main__":
    main()
